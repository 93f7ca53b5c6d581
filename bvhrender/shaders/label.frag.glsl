#version 330
// A text mask (coverage, row 0 at the top) composited with a drop shadow down and right.
uniform sampler2D u_mask;
uniform ivec2 u_origin;      // the mask's top-left pixel in the frame
uniform vec3 u_color;
uniform int u_shadow;        // drop-shadow offset in pixels
out vec4 f_color;

float cover(ivec2 p) {
    ivec2 size = textureSize(u_mask, 0);
    if (any(lessThan(p, ivec2(0))) || any(greaterThanEqual(p, size))) return 0.0;
    return texelFetch(u_mask, p, 0).r;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
    float text = cover(p);
    float shade = cover(p - ivec2(u_shadow)) * 0.8;
    float alpha = text + shade * (1.0 - text);
    if (alpha <= 0.0) discard;
    f_color = vec4(u_color * (text / alpha), alpha);
}
