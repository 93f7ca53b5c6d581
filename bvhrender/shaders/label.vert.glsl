#version 330
// The full-tile triangle of a label (label.frag.glsl), with the label's place and colour as
// flat inputs: a uniform read in the fragment shader costs every pixel on a CPU rasteriser.
uniform ivec2 u_origin;      // the label's top-left pixel in the frame
uniform vec3 u_color;
flat out ivec2 v_origin;
flat out vec3 v_color;

#include "fullscreen.glsl"

void main() {
    v_origin = u_origin;
    v_color = u_color;
    gl_Position = vec4(fullscreen_corner(), 1.0, 1.0);
}
