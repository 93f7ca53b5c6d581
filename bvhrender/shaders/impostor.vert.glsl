#version 330
// A capsule (a sphere when a == b) as one screen-space quad that covers its silhouette plus a
// pixel of soft edge; the fragment shader ray-casts the exact surface. Everything is in camera
// space; the quad is built in pixels from each end's projected radius.
uniform mat4 u_view;
uniform vec2 u_proj;         // P[0][0], P[1][1]
uniform vec4 u_viewport;
uniform float u_near;
uniform float u_min_px;      // no capsule is drawn thinner than this radius in pixels
uniform vec2 u_depth;        // P[2][2], P[2][3]: camera z to clip z
uniform vec3 u_up_cam;       // shading.glsl's: world up in camera space,
uniform vec2 u_fog;          // the haze distances
uniform vec3 u_bg;           // and the background
in vec4 in_a;                // a.xyz, radius
in vec4 in_b;                // b.xyz, depth bias
in vec4 in_color;             // rgb, alpha (0: not drawn)
flat out vec3 v_a;
flat out vec3 v_ba;          // impostor.frag.glsl's: what is the same for the whole capsule
flat out vec4 v_k;
flat out float v_bb;
flat out float v_r;
flat out float v_bias;
flat out vec3 v_color;
flat out float v_alpha;
// What the fragment shader needs of the camera, which it would pay for every pixel as uniforms
noperspective out vec3 v_ray;  // the ray through this corner, camera space (linear across the quad)
flat out float v_pixel;      // a pixel's size at unit distance
flat out vec2 v_depth;
flat out vec3 v_up_cam;
flat out vec2 v_fog;
flat out vec3 v_bg;

vec2 to_pixels(vec3 p) {
    vec2 ndc = vec2(u_proj.x * p.x, u_proj.y * p.y) / -p.z;
    return (ndc * 0.5 + 0.5) * u_viewport.zw;
}

void main() {
    vec3 a = (u_view * vec4(in_a.xyz, 1.0)).xyz;
    vec3 b = (u_view * vec4(in_b.xyz, 1.0)).xyz;
    float px_per_unit = abs(u_proj.y) * u_viewport.w * 0.5;   // at depth 1
    float r = max(in_a.w, u_min_px * max(-a.z, -b.z) / px_per_unit);
    v_a = a;
    v_r = r;
    vec3 ba = b - a;
    float baba = dot(ba, ba), aba = dot(a, ba);
    v_ba = ba;
    v_k = vec4(baba, aba, baba * dot(a, a) - aba * aba - r * r * baba, dot(a, a) - r * r);
    v_bb = dot(b, b) - r * r;
    v_bias = in_b.w;
    v_color = in_color.rgb;
    v_alpha = in_color.a;
    v_pixel = 1.0 / px_per_unit;
    v_depth = u_depth;
    v_up_cam = u_up_cam;
    v_fog = u_fog;
    v_bg = u_bg;
    float za = -a.z - r, zb = -b.z - r;                      // nearest depth of each end
    if (min(za, zb) < u_near || in_color.a <= 0.0) {         // crosses the near plane, or hidden: skip
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    // Radius in pixels at the near side, 12% for off-axis stretch, 1.5 px for the soft edge.
    float ra = r * px_per_unit / za * 1.12 + 1.5;
    float rb = r * px_per_unit / zb * 1.12 + 1.5;
    vec2 pa = to_pixels(a), pb = to_pixels(b);
    vec2 d = pb - pa;
    float len = length(d);
    vec2 u = len > 1e-3 ? d / len : vec2(1.0, 0.0);
    vec2 v = vec2(-u.y, u.x);
    float side = (gl_VertexID & 1) == 0 ? -1.0 : 1.0;
    float wide = max(ra, rb);
    vec2 p = ((gl_VertexID & 2) == 0 ? pa - u * ra : pb + u * rb) + v * side * wide;
    vec2 ndc = p / u_viewport.zw * 2.0 - 1.0;
    v_ray = vec3(ndc / u_proj, -1.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
}
