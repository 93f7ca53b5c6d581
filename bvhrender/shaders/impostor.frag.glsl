#version 330
// Ray-cast capsule: exact surface and depth; the soft edge is the coverage of a one-pixel
// footprint, from the ray's closest approach to the axis (distance to the silhouette).
// What is the same for the whole capsule comes worked out from the vertex shader (a CPU
// rasteriser would repeat it for every pixel): its end a, the axis ba = b - a, and in v_k and
// v_bb the terms of the ray's intersections with it that do not depend on the ray.
flat in vec3 v_a;
flat in vec3 v_ba;
flat in vec4 v_k;            // dot(ba, ba), dot(a, ba), the cylinder's constant term, |a|^2 - r^2
flat in float v_bb;          // |b|^2 - r^2
flat in float v_r;
flat in float v_bias;
flat in vec3 v_color;
flat in float v_alpha;         // under 1: a translucent link of a chain (a trail); the figure is 1
noperspective in vec3 v_ray;
flat in float v_pixel;
flat in vec2 v_depth;
flat in vec3 v_up_cam;
flat in vec2 v_fog;
flat in vec3 v_bg;
out vec4 f_color;

#include "shading.glsl"

// Nearest hit of the ray t * rd (from the eye at the origin) with the capsule, or -1, given
// ard = dot(a, rd), bard = dot(ba, rd) and den = |ba|^2 - bard^2.
float hit_capsule(float ard, float bard, float den) {
    if (v_k.x > 1e-12) {
        // the infinite cylinder, kept where the hit lies between the ends
        float k1 = v_k.y * bard - v_k.x * ard;
        float h = k1 * k1 - den * v_k.z;
        if (h < 0.0) return -1.0;
        float t = (-k1 - sqrt(h)) / den;
        float y = t * bard - v_k.y;
        if (y > 0.0 && y < v_k.x) return t;
        // else one of the end caps
        if (y > 0.0) {
            float k = ard + bard;
            float hb = k * k - v_bb;
            return hb < 0.0 ? -1.0 : k - sqrt(hb);
        }
    }
    float ha = ard * ard - v_k.w;
    return ha < 0.0 ? -1.0 : ard - sqrt(ha);
}

void main() {
    vec3 rd = normalize(v_ray);

    // closest approach of the ray to the segment a + s (b - a), s in [0, 1]
    float baba = v_k.x, bard = dot(v_ba, rd), ard = dot(v_a, rd);
    float den = baba - bard * bard;
    float s_line = den > 1e-9 * baba ? (ard * bard - v_k.y) / den : 0.0;
    // A translucent capsule is one link of a chain (a trail): its ends are cut flat, so where
    // two links meet each pixel blends once, not twice.
    if (v_alpha < 1.0 && baba > 1e-12 && (s_line < 0.0 || s_line >= 1.0)) discard;
    float s = clamp(s_line, 0.0, 1.0);
    vec3 c = v_a + s * v_ba;
    float tc = ard + s * bard;
    float miss = length(tc * rd - c) - v_r;                  // < 0 inside the silhouette
    float pixel = tc * v_pixel;                              // world size of a pixel there
    float coverage = clamp(0.5 - miss / pixel, 0.0, 1.0);
    if (coverage <= 0.0) discard;

    float t = hit_capsule(ard, bard, den);
    vec3 p, n;
    if (t > 0.0) {
        p = t * rd;
        float k = baba > 1e-12 ? clamp((t * bard - v_k.y) / baba, 0.0, 1.0) : 0.0;
        n = normalize(p - (v_a + k * v_ba));
    } else {                                                 // the soft rim just outside
        p = tc * rd;
        n = normalize(p - c);
    }

    f_color = vec4(lit(v_color, lighting(n, rd, p, v_up_cam, v_fog), v_bg), coverage * v_alpha);

    float z = p.z + v_bias;
    float ndc_z = (v_depth.x * z + v_depth.y) / -z;
    gl_FragDepth = ndc_z * 0.5 + 0.5;
}
