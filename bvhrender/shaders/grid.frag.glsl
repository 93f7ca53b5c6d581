#version 330
// The grid lines over the floor (ground.frag.glsl), each filtered by its screen-space footprint
// (fwidth) and dropped where lines would be closer than ~3 pixels, so there is no moire at
// grazing angles; where two cross, the stronger wins. The output is the colour step a line
// makes; blending scales it by the target's alpha, how much of the floor shows through the
// fog there (gl/passes.py), so the lines fade with the floor and above the horizon (alpha 0)
// vanish.
noperspective in vec3 v_grid;
flat in vec3 v_delta;        // between the line and floor colours
out vec4 f_color;

const float STRENGTH = 0.85;  // a line's share of the line colour at full coverage

void main() {
    vec2 g = v_grid.xy / max(v_grid.z, 1e-9);  // above the horizon: huge, and faded out below
    vec2 w = max(fwidth(g), vec2(1e-6));
    vec2 cover = 1.0 - clamp(abs(fract(g - 0.5) - 0.5) / w - 0.25, 0.0, 1.0);
    float line = max(cover.x, cover.y) * (1.0 - smoothstep(0.12, 0.45, max(w.x, w.y)));
    f_color = vec4(STRENGTH * line * v_delta, 0.0);
}
