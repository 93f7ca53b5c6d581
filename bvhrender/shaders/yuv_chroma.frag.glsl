#version 330
// The U and V planes of the frame's yuv420p bytes, below the Y plane (yuv_luma.frag.glsl):
// each W-byte row there holds two chroma rows of W/2 samples, four to a texel. A chroma sample
// is the mean of its 2x2 block, read as one bilinear sample at the block's centre. No integer
// division anywhere: a CPU rasteriser cannot vectorise it.
uniform sampler2D u_frame;   // RGBA, row 0 at the top, linear filtering
flat in ivec2 v_size;        // W, H
flat in vec2 v_texel;        // 1 / (W, H)
out vec4 f_bytes;

void main() {
    int h = v_size.y, eighth = v_size.x / 8;
    ivec2 t = ivec2(gl_FragCoord.xy);
    int right = t.x >= eighth ? 1 : 0;
    int row = 2 * (t.y - h) + right;            // chroma row from the top of the U plane
    bool is_v = row >= h / 2;
    row -= is_v ? h / 2 : 0;
    vec3 m = is_v ? YUV_V : YUV_U;
    float offset = is_v ? YUV_OFFSET.z : YUV_OFFSET.y;
    vec2 b = vec2(float((t.x - right * eighth) * 4), float(row)) * 2.0 + 1.0;
    vec2 step = vec2(2.0, 0.0);
    f_bytes = offset + vec4(dot(texture(u_frame, b * v_texel).rgb, m),
                            dot(texture(u_frame, (b + step) * v_texel).rgb, m),
                            dot(texture(u_frame, (b + 2.0 * step) * v_texel).rgb, m),
                            dot(texture(u_frame, (b + 3.0 * step) * v_texel).rgb, m));
}
