#version 330
// Dual-quaternion skinning, once a frame into a buffer (transform feedback; nothing is drawn):
// each vertex of the bind-pose mesh moves by the blend of its (up to) four joints' rigid
// transforms, read for this frame from a float texture that holds a whole chunk of frames
// (row u_row: texel 2j the rotation of joint j, 2j+1 its dual part). Blending dual
// quaternions keeps a limb's volume through a deep bend, where blending matrices would pinch
// it. The light is worked out here too, per vertex (the fragments only put it on their colour),
// and, in the build with TINTED defined, the overlays' colours (highlights, planted feet): joint
// j's in texel j of row u_row of u_tints, alpha 1 where it has one, blended by the same weights
// so a tint fades across a joint as the skin bends there. The body's faces and its silhouette
// fins then both read the result (body.vert.glsl).
uniform sampler2D u_bones;
#ifdef TINTED
uniform sampler2D u_tints;
#endif
uniform int u_row;
uniform mat4 u_view;
uniform vec3 u_up_cam;       // shading.glsl's: world up in camera space,
uniform vec2 u_fog;          // and the haze distances
in vec3 in_position;
in vec3 in_normal;
in vec4 in_joints;
in vec4 in_weights;
// Four components each, as the fins' RGBA texture reads them (the .w of the first two unused)
out vec4 out_position;       // camera space
out vec4 out_light;          // shading.glsl's lighting()
out vec4 out_tint;           // premultiplied: colour = base * tint.a + tint.rgb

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
    vec3 pos = (u_view * vec4(p, 1.0)).xyz;
    out_position = vec4(pos, 1.0);
    out_light = vec4(lighting(normalize(mat3(u_view) * n), normalize(pos), pos, u_up_cam, u_fog), 0.0);
    out_tint = vec4(0.0, 0.0, 0.0, 1.0);
#ifdef TINTED
    for (int k = 0; k < 4; ++k) {
        vec4 tint = texelFetch(u_tints, ivec2(j[k], u_row), 0);
        out_tint += in_weights[k] * tint.a * vec4(tint.rgb, -1.0);
    }
#endif
}
