#version 330
// The floor darkened under a capsule, blended with MIN against what is there: the darkest
// shadow wins, so overlapping shapes never darken twice (the floor comes from the cached
// background, which the frame held before any shadow).
uniform sampler2D u_background;
in vec3 v_p;
in float v_s;
flat in vec3 v_a;
flat in vec3 v_ab;
flat in vec2 v_h;
flat in float v_r;
flat in float v_size;
out vec4 f_color;

#include "shadow_reach.glsl"

void main() {
    float s = clamp(v_s, 0.0, 1.0);
    float d = length(v_p - (v_a + s * v_ab));
    float h = mix(v_h.x, v_h.y, s);
    float x = clamp(1.0 - d / reach(v_r, h, v_size), 0.0, 1.0);
    float fall = clamp(1.0 - h / (SHADOW_HEIGHT * v_size), 0.0, 1.0);
    float shade = SHADOW_STRENGTH * fall * fall * x * x * (3.0 - 2.0 * x);
    vec3 floor_color = texelFetch(u_background, ivec2(gl_FragCoord.xy), 0).rgb;
    f_color = vec4(floor_color * (1.0 - shade), 1.0);
}
