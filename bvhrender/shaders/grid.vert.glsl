#version 330
// Grid lines as thin quads on the floor, instanced: the first u_count instances are the lines
// of constant floor coordinate u, the rest those of constant v, all in coordinates relative to
// the fog centre. Each line is clipped to the fogged disk and to the depths worth drawing,
// then widened on screen to the pixels its filter reaches; every corner is put back on the floor (the ray through
// it), so the floor coordinate interpolates exactly and grid.frag.glsl filters the line as a
// full-screen floor shader would, on a fraction of the pixels.
uniform vec4 u_viewport;     // x, y, w, h of this tile in pixels
uniform mat4 u_view_proj;
uniform vec2 u_proj;         // P[0][0], P[1][1]
uniform mat3 u_cam_rot;      // camera-to-world rotation
uniform vec3 u_eye;
uniform vec3 u_up;
uniform vec3 u_axis_u;
uniform vec3 u_axis_v;
uniform float u_ground;
uniform vec3 u_centre;
uniform float u_spacing;
uniform vec2 u_phase;        // the centre's floor coordinates modulo the spacing
uniform int u_count;         // lines per family
uniform float u_reach;       // lines end where the fog has hidden them
uniform vec3 u_depth;        // depth of the centre, and its change along u and v
uniform vec2 u_depth_range;  // depths worth drawing: in front of the near plane, before the lines fade
flat out int v_family;
out vec2 v_q;                // floor coordinates relative to the centre

vec3 on_floor(vec2 q) {
    return u_centre + q.x * u_axis_u + q.y * u_axis_v;
}

vec2 to_pixels(vec3 p) {
    vec4 c = u_view_proj * vec4(p, 1.0);
    return (c.xy / c.w * 0.5 + 0.5) * u_viewport.zw;
}

void main() {
    int family = gl_InstanceID >= u_count ? 1 : 0;
    float across = float(gl_InstanceID - family * u_count - u_count / 2) * u_spacing - u_phase[family];
    vec2 a = family == 0 ? vec2(1.0, 0.0) : vec2(0.0, 1.0);  // across the line
    vec2 b = a.yx;                                            // along it
    float half_len = sqrt(max(u_reach * u_reach - across * across, 0.0));
    float lo = -half_len, hi = half_len;
    // depth along the line: d0 + slope * s, kept inside u_depth_range
    float d0 = u_depth.x + dot(u_depth.yz, a) * across;
    float slope = dot(u_depth.yz, b);
    if (abs(slope) > 1e-9) {
        float s0 = (u_depth_range.x - d0) / slope, s1 = (u_depth_range.y - d0) / slope;
        lo = max(lo, min(s0, s1));
        hi = min(hi, max(s0, s1));
    } else if (d0 < u_depth_range.x || d0 > u_depth_range.y) {
        hi = lo;
    }
    if (hi <= lo) {                                           // nothing of this line is visible
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec2 pa = to_pixels(on_floor(a * across + b * lo));
    vec2 pb = to_pixels(on_floor(a * across + b * hi));
    vec2 dir = pb - pa;
    dir = length(dir) > 1e-6 ? normalize(dir) : vec2(1.0, 0.0);
    // grid.frag.glsl covers pixels up to 1.25 fwidth-pixels away: 1.25 (|n.x| + |n.y|) pixels
    vec2 n = vec2(-dir.y, dir.x);
    float side = ((gl_VertexID & 1) == 0 ? -1.0 : 1.0) * (1.25 * (abs(n.x) + abs(n.y)) + 0.05);
    vec2 px = ((gl_VertexID & 2) == 0 ? pa : pb) + n * side;

    vec2 ndc = px / u_viewport.zw * 2.0 - 1.0;
    vec3 rd = u_cam_rot * vec3(ndc.x / u_proj.x, ndc.y / u_proj.y, -1.0);
    float down = max(-dot(rd, u_up), 1e-6);
    vec3 p = u_eye + rd * ((dot(u_eye, u_up) - u_ground) / down);
    vec3 rel = p - u_centre;
    v_q = vec2(dot(rel, u_axis_u), dot(rel, u_axis_v));
    v_family = family;
    vec4 c = u_view_proj * vec4(p, 1.0);
    gl_Position = vec4(c.xy, 0.0, c.w);  // no depth: the floor nearer than the near plane shows too
}
