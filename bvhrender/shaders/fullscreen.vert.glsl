#version 330
// One triangle covering the viewport; scissor limits it to a rectangle. Depth 1: the far plane.
#include "fullscreen.glsl"

void main() {
    gl_Position = vec4(fullscreen_corner(), 1.0, 1.0);
}
