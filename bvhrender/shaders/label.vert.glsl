#version 330
// The full-tile triangle of a label (label.frag.glsl), with the label's place, colour and
// shadow as flat inputs: a uniform read in the fragment shader costs every pixel on a CPU
// rasteriser.
uniform sampler2D u_mask;
uniform ivec2 u_origin;      // the mask's top-left pixel in the frame
uniform vec3 u_color;
uniform int u_shadow;        // drop-shadow offset in pixels
flat out ivec2 v_origin;
flat out ivec2 v_size;       // the mask's
flat out vec3 v_color;
flat out int v_shadow;

#include "fullscreen.glsl"

void main() {
    v_origin = u_origin;
    v_size = textureSize(u_mask, 0);
    v_color = u_color;
    v_shadow = u_shadow;
    gl_Position = vec4(fullscreen_corner(), 1.0, 1.0);
}
