#version 330
// A label, text and drop shadow composed beforehand (gl/passes.py): per pixel its opacity and
// the share of it that is the text's colour (the rest is the shadow's black). The scissor
// keeps every pixel inside the image.
uniform sampler2D u_label;   // row 0 at the top
flat in ivec2 v_origin;
flat in vec3 v_color;
out vec4 f_color;

void main() {
    vec2 t = texelFetch(u_label, ivec2(gl_FragCoord.xy) - v_origin, 0).rg;
    f_color = vec4(v_color * t.g, t.r);
}
