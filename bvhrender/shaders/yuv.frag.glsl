#version 330
// The frame as yuv420p bytes, four bytes to a texel (YUV_Y, YUV_U, YUV_V and YUV_OFFSET are
// yuv.py's matrix rows and offsets, defined when the program is built: constants). The
// target is W/4 texels wide (W a multiple of 8) and 3H/2 tall, so its memory is exactly the
// encoder's frame: the Y plane, then U, then V. A chroma sample is the mean of its 2x2 block,
// read as one bilinear sample at the block's centre. No integer division anywhere: a CPU
// rasteriser cannot vectorise it.
uniform sampler2D u_frame;   // RGBA, row 0 at the top, linear filtering
uniform ivec2 u_size;        // W, H
out vec4 f_bytes;

float luma(ivec2 p) {
    return YUV_OFFSET.x + dot(texelFetch(u_frame, p, 0).rgb, YUV_Y);
}

float chroma(vec2 block, bool is_v) {
    vec3 rgb = texture(u_frame, (block * 2.0 + 1.0) / vec2(u_size)).rgb;
    return is_v ? YUV_OFFSET.z + dot(rgb, YUV_V) : YUV_OFFSET.y + dot(rgb, YUV_U);
}

void main() {
    int h = u_size.y, eighth = u_size.x / 8;
    ivec2 t = ivec2(gl_FragCoord.xy);
    if (t.y < h) {
        ivec2 p = ivec2(t.x * 4, t.y);
        f_bytes = vec4(luma(p), luma(p + ivec2(1, 0)), luma(p + ivec2(2, 0)), luma(p + ivec2(3, 0)));
        return;
    }
    // Each W-byte row below the Y plane holds two chroma rows of W/2 samples.
    int right = t.x >= eighth ? 1 : 0;
    int row = 2 * (t.y - h) + right;            // chroma row from the top of the U plane
    bool is_v = row >= h / 2;
    row -= is_v ? h / 2 : 0;
    vec2 b = vec2(float((t.x - right * eighth) * 4), float(row));
    f_bytes = vec4(chroma(b, is_v), chroma(b + vec2(1.0, 0.0), is_v),
                   chroma(b + vec2(2.0, 0.0), is_v), chroma(b + vec2(3.0, 0.0), is_v));
}
