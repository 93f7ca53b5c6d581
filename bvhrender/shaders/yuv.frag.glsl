#version 330
// The frame's yuv420p bytes (yuv.py's matrix: YUV_Y, YUV_U, YUV_V and YUV_OFFSET are defined
// when the program is built), one fragment per 4x2 block of pixels, each pixel read once: its
// eight luma bytes, four to a texel of the even rows' and of the odd rows' target, and of each
// chroma plane its two samples, the means of its two 2x2 blocks, two bytes to a texel of a
// target whose memory is exactly that plane. No integer division anywhere: a CPU rasteriser
// cannot vectorise it.
uniform sampler2D u_frame;   // RGBA, row 0 at the top
layout(location = 0) out vec4 f_even;
layout(location = 1) out vec4 f_odd;
layout(location = 2) out vec2 f_u;
layout(location = 3) out vec2 f_v;

vec3 rgb(ivec2 p) {
    return texelFetch(u_frame, p, 0).rgb;
}

vec4 luma(vec3 a, vec3 b, vec3 c, vec3 d) {
    return YUV_OFFSET.x + vec4(dot(a, YUV_Y), dot(b, YUV_Y), dot(c, YUV_Y), dot(d, YUV_Y));
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) * ivec2(4, 2);
    vec3 a0 = rgb(p), a1 = rgb(p + ivec2(1, 0)), a2 = rgb(p + ivec2(2, 0)), a3 = rgb(p + ivec2(3, 0));
    vec3 b0 = rgb(p + ivec2(0, 1)), b1 = rgb(p + ivec2(1, 1)), b2 = rgb(p + ivec2(2, 1)), b3 = rgb(p + ivec2(3, 1));
    f_even = luma(a0, a1, a2, a3);
    f_odd = luma(b0, b1, b2, b3);
    vec3 left = 0.25 * (a0 + a1 + b0 + b1), right = 0.25 * (a2 + a3 + b2 + b3);
    f_u = YUV_OFFSET.y + vec2(dot(left, YUV_U), dot(right, YUV_U));
    f_v = YUV_OFFSET.z + vec2(dot(left, YUV_V), dot(right, YUV_V));
}
