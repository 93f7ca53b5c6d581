#version 330
// The frame as yuv420p bytes (the matrix and offsets of yuv.py), four bytes to a texel. The
// target is W/4 texels wide (W a multiple of 8) and 3H/2 tall, so its memory is exactly the
// encoder's frame: the Y plane, then U, then V. A chroma sample is the mean of its 2x2 block,
// read as one bilinear sample at the block's centre. No integer division anywhere: a CPU
// rasteriser cannot vectorise it.
uniform sampler2D u_frame;   // RGBA, row 0 at the top, linear filtering
uniform ivec2 u_size;        // W, H
uniform vec3 u_y, u_u, u_v;  // rows of yuv.MATRIX: each byte is offset + row . rgb (rgb in 0..1)
uniform vec3 u_offset;       // yuv.OFFSET / 255
out vec4 f_bytes;

float luma(ivec2 p) {
    return u_offset.x + dot(texelFetch(u_frame, p, 0).rgb, u_y);
}

float chroma(vec2 block, bool is_v) {
    vec3 rgb = texture(u_frame, (block * 2.0 + 1.0) / vec2(u_size)).rgb;
    return is_v ? u_offset.z + dot(rgb, u_v) : u_offset.y + dot(rgb, u_u);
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
