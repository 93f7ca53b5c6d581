#version 330
// Rectangles, in texels of the yuv targets (a texel a 4x2 block of pixels), to convert this frame.
uniform vec2 u_target;       // the targets' size in texels
in vec2 in_pos;

void main() {
    gl_Position = vec4(in_pos / u_target * 2.0 - 1.0, 0.0, 1.0);
}
