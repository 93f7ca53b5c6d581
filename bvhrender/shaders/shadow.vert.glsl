#version 330
// A soft shadow under each capsule: a quad on the floor around the capsule's foot-print,
// widening with height. The fragment shader measures the distance to the projected axis; what
// is the same over the whole quad comes to it worked out, as flat inputs, and where along the
// axis a point lies as an interpolated one (it is affine in the point, so interpolation is exact).
uniform mat4 u_view_proj;
uniform vec3 u_up;
uniform float u_ground;
uniform int u_balls;         // 0: balls (a == b) cast none, the bones' shadows cover them
uniform float u_size;        // the figure's size
in vec4 in_a;                // a.xyz, radius
in vec4 in_b;                // b.xyz, depth bias (unused here)
in float in_alpha;           // under 1: a translucent overlay, which casts none; below 0: a body's
                             // capsule, drawn as its mesh, casting the shadow
out vec3 v_p;                // on the floor
out float v_s;               // along the axis, from a (0) to b (1), unclamped
flat out vec3 v_a;           // the axis's ends on the floor: a, and b - a
flat out vec3 v_ab;
flat out vec2 v_h;           // the ends' heights over it
flat out float v_r;
flat out float v_size;

#include "shadow_reach.glsl"

void main() {
    float ha = max(dot(in_a.xyz, u_up) - u_ground, 0.0);
    float hb = max(dot(in_b.xyz, u_up) - u_ground, 0.0);
    vec3 a = in_a.xyz - (dot(in_a.xyz, u_up) - u_ground) * u_up;
    vec3 b = in_b.xyz - (dot(in_b.xyz, u_up) - u_ground) * u_up;
    float r = in_a.w;
    bool ball = in_a.xyz == in_b.xyz;
    if (min(ha, hb) >= SHADOW_HEIGHT * u_size || (ball && u_balls == 0) || (in_alpha < 1.0 && in_alpha >= 0.0)) {  // casts none worth drawing
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    float w = reach(r, max(ha, hb), u_size);
    vec3 axis = b - a;
    float len = length(axis);
    vec3 any_dir = abs(u_up.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 dir = len > 1e-6 * u_size ? axis / len : normalize(cross(u_up, any_dir));
    vec3 side = cross(u_up, dir);
    float s = (gl_VertexID & 1) == 0 ? -1.0 : 1.0;
    vec3 p = ((gl_VertexID & 2) == 0 ? a - dir * w : b + dir * w) + side * s * w;
    v_p = p;
    v_s = dot(p - a, axis) / max(dot(axis, axis), 1e-12);
    v_a = a;
    v_ab = axis;
    v_h = vec2(ha, hb);
    v_r = r;
    v_size = u_size;
    gl_Position = u_view_proj * vec4(p, 1.0);
}
