#version 330
// The Y plane of the frame's yuv420p bytes, four luma bytes to a texel (YUV_Y and YUV_OFFSET
// are yuv.py's matrix row and offsets, defined when the program is built). The target is W/4
// texels wide and 3H/2 tall, so its memory is exactly the encoder's frame: this program
// draws its first H rows, yuv_chroma.frag.glsl the rest. They are two programs, not one with
// a branch, because a CPU rasteriser runs both sides of a branch for every pixel.
uniform sampler2D u_frame;   // RGBA, row 0 at the top
out vec4 f_bytes;

float luma(ivec2 p) {
    return YUV_OFFSET.x + dot(texelFetch(u_frame, p, 0).rgb, YUV_Y);
}

void main() {
    ivec2 p = ivec2(int(gl_FragCoord.x) * 4, int(gl_FragCoord.y));
    f_bytes = vec4(luma(p), luma(p + ivec2(1, 0)), luma(p + ivec2(2, 0)), luma(p + ivec2(3, 0)));
}
