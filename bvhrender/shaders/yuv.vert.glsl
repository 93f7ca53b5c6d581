#version 330
// Rectangles, in texels of the yuv target, that need converting this frame.
uniform vec2 u_target;       // the target's size in texels
in vec2 in_pos;

void main() {
    gl_Position = vec4(in_pos / u_target * 2.0 - 1.0, 0.0, 1.0);
}
