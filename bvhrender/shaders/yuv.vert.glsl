#version 330
// Rectangles, in texels of the yuv target, that need converting this frame.
uniform vec2 u_target;       // the target's size in texels
uniform ivec2 u_size;        // the frame's, W x H (the chroma plane's layout needs it)
in vec2 in_pos;
flat out ivec2 v_size;       // as flat inputs: a uniform read costs every pixel on a CPU rasteriser
flat out vec2 v_texel;       // 1 / (W, H)

void main() {
    v_size = u_size;
    v_texel = 1.0 / vec2(u_size);
    gl_Position = vec4(in_pos / u_target * 2.0 - 1.0, 0.0, 1.0);
}
