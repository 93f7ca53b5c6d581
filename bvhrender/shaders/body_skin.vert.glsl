#version 330
// Dual-quaternion skinning, once a frame into a buffer (transform feedback; nothing is drawn):
// each vertex of the bind-pose mesh moves by the blend of its (up to) four joints' rigid
// transforms, read for this frame from a float texture that holds a whole chunk of frames
// (row u_row: texel 2j the rotation of joint j, 2j+1 its dual part). Blending dual
// quaternions keeps a limb's volume through a deep bend, where blending matrices would pinch
// it. The light is worked out here too, per vertex (the fragments only put it on their colour).
// The body's faces and its silhouette fins then both read the result (body.vert.glsl).
uniform sampler2D u_bones;
uniform int u_row;
uniform mat4 u_view;
uniform vec3 u_up_cam;       // shading.glsl's: world up in camera space,
uniform vec2 u_fog;          // and the haze distances
in vec3 in_position;
in vec3 in_normal;
in vec4 in_joints;
in vec4 in_weights;
out vec3 out_position;       // camera space
out vec3 out_normal;
out vec3 out_light;          // shading.glsl's lighting()

#include "shading.glsl"

void main() {
    ivec4 j = ivec4(in_joints + 0.5);
    vec4 r0 = texelFetch(u_bones, ivec2(2 * j.x, u_row), 0);
    vec4 real = in_weights.x * r0;
    vec4 dual = in_weights.x * texelFetch(u_bones, ivec2(2 * j.x + 1, u_row), 0);
    for (int k = 1; k < 4; ++k) {
        if (in_weights[k] <= 0.0) continue;
        vec4 r = texelFetch(u_bones, ivec2(2 * j[k], u_row), 0);
        float w = dot(r, r0) < 0.0 ? -in_weights[k] : in_weights[k];   // the same hemisphere
        real += w * r;
        dual += w * texelFetch(u_bones, ivec2(2 * j[k] + 1, u_row), 0);
    }
    float len = length(real);
    real /= len;
    dual /= len;
    vec3 p = in_position;
    p += 2.0 * cross(real.xyz, cross(real.xyz, p) + real.w * p);
    p += 2.0 * (real.w * dual.xyz - dual.w * real.xyz + cross(real.xyz, dual.xyz));
    vec3 n = in_normal + 2.0 * cross(real.xyz, cross(real.xyz, in_normal) + real.w * in_normal);
    out_position = (u_view * vec4(p, 1.0)).xyz;
    out_normal = normalize(mat3(u_view) * n);
    out_light = lighting(out_normal, normalize(out_position), out_position, u_up_cam, u_fog);
}
