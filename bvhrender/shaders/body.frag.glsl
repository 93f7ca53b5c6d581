#version 330
// The body's surface, lit like the other styles (the light worked out per vertex); its colour
// from the vertices (the side tints) or from an image wrapped around each limb (u: the angle
// about the limb, v: along it), in the build with TEXTURED defined; either under the overlays'
// tints (body_skin.vert.glsl).
// Fragments of the edge pass's fins carry their coverage as alpha.
uniform vec3 u_bg;
#ifdef TEXTURED
uniform sampler2D u_texture;
#endif
in Surface {
    vec3 pos;
    vec3 light;
    vec3 uv;
    vec3 color;
    vec4 tint;
    float edge;
} fs;
out vec4 f_color;

#include "shading.glsl"

void main() {
    vec3 base = fs.color;
#ifdef TEXTURED
    float u = atan(fs.uv.y, fs.uv.x) * 0.15915494 + 0.5;   // the angle's seam costs nothing
    base = textureLod(u_texture, vec2(u, fs.uv.z), 0.0).rgb;
#endif
    base = base * fs.tint.a + fs.tint.rgb;
    f_color = vec4(lit(base, fs.light, u_bg), clamp(0.5 - fs.edge, 0.0, 1.0));
}
