#version 330
// Ray-cast capsule: exact surface and depth; the soft edge is the coverage of a one-pixel
// footprint, from the ray's closest approach to the axis (distance to the silhouette).
flat in vec3 v_a;
flat in vec3 v_b;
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

// Nearest hit of the ray t * rd with the capsule, or -1.
float hit_capsule(vec3 rd, vec3 a, vec3 b, float r) {
    vec3 ba = b - a;
    vec3 oa = -a;
    float baba = dot(ba, ba);
    float bard = dot(ba, rd);
    float baoa = dot(ba, oa);
    float rdoa = dot(rd, oa);
    float oaoa = dot(oa, oa);
    if (baba > 1e-12) {
        // the infinite cylinder, kept where the hit lies between the ends
        float k2 = baba - bard * bard;
        float k1 = baba * rdoa - baoa * bard;
        float k0 = baba * oaoa - baoa * baoa - r * r * baba;
        float h = k1 * k1 - k2 * k0;
        if (h < 0.0) return -1.0;
        float t = (-k1 - sqrt(h)) / k2;
        float y = baoa + t * bard;
        if (y > 0.0 && y < baba) return t;
        // else one of the end caps
        oa = y <= 0.0 ? oa : -b;
    }
    float k1 = dot(rd, oa);
    float h = k1 * k1 - dot(oa, oa) + r * r;
    return h < 0.0 ? -1.0 : -k1 - sqrt(h);
}

void main() {
    vec3 rd = normalize(v_ray);

    // closest approach of the ray to the segment a + s (b - a), s in [0, 1]
    vec3 ba = v_b - v_a;
    float baba = dot(ba, ba), bard = dot(ba, rd);
    float den = baba - bard * bard;
    float s_line = den > 1e-9 * baba ? (dot(v_a, rd) * bard - dot(v_a, ba)) / den : 0.0;
    // A translucent capsule is one link of a chain (a trail): its ends are cut flat, so where
    // two links meet each pixel blends once, not twice.
    if (v_alpha < 1.0 && baba > 1e-12 && (s_line < 0.0 || s_line >= 1.0)) discard;
    float s = clamp(s_line, 0.0, 1.0);
    vec3 c = v_a + s * ba;
    float tc = dot(c, rd);
    float miss = length(tc * rd - c) - v_r;                  // < 0 inside the silhouette
    float pixel = tc * v_pixel;                              // world size of a pixel there
    float coverage = clamp(0.5 - miss / pixel, 0.0, 1.0);
    if (coverage <= 0.0) discard;

    float t = hit_capsule(rd, v_a, v_b, v_r);
    vec3 p, n;
    if (t > 0.0) {
        p = t * rd;
        float k = baba > 1e-12 ? clamp(dot(p - v_a, ba) / baba, 0.0, 1.0) : 0.0;
        n = normalize(p - (v_a + k * ba));
    } else {                                                 // the soft rim just outside
        p = tc * rd;
        n = normalize(p - c);
    }

    f_color = vec4(lit(v_color, lighting(n, rd, p, v_up_cam, v_fog), v_bg), coverage * v_alpha);

    float z = p.z + v_bias;
    float ndc_z = (v_depth.x * z + v_depth.y) / -z;
    gl_FragDepth = ndc_z * 0.5 + 0.5;
}
