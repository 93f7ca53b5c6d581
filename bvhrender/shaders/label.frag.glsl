#version 330
// A text mask (coverage, row 0 at the top) composited with a drop shadow down and right.
uniform sampler2D u_mask;
flat in ivec2 v_origin;
flat in ivec2 v_size;
flat in vec3 v_color;
flat in int v_shadow;
out vec4 f_color;

float cover(ivec2 p) {
    if (any(lessThan(p, ivec2(0))) || any(greaterThanEqual(p, v_size))) return 0.0;
    return texelFetch(u_mask, p, 0).r;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - v_origin;
    float text = cover(p);
    float shade = cover(p - ivec2(v_shadow)) * 0.8;
    float alpha = text + shade * (1.0 - text);
    if (alpha <= 0.0) discard;
    f_color = vec4(v_color * (text / alpha), alpha);
}
