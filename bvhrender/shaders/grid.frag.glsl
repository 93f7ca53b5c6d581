#version 330
// One grid line over the floor (ground.frag.glsl), filtered by its screen-space footprint
// (fwidth) and dropped where lines would be closer than ~3 pixels, so there is no moire at
// grazing angles. The output is the whole background colour with this line's coverage; blended
// with MAX (lines lighter than the floor) or MIN (darker), crossings take the stronger line.
uniform vec4 u_viewport;
uniform vec2 u_proj;
uniform float u_spacing;
uniform vec2 u_phase;
uniform float u_fade;
uniform vec3 u_bg;
uniform vec3 u_floor;
uniform vec3 u_line;
flat in int v_family;
in vec2 v_q;
out vec4 f_color;

void main() {
    vec2 g = (v_q + u_phase) / u_spacing;
    vec2 w = max(fwidth(g), vec2(1e-6));
    float dist = abs(fract(g[v_family] - 0.5) - 0.5) / w[v_family];   // pixels to the line
    float line = 1.0 - clamp(dist - 0.25, 0.0, 1.0);
    line *= 1.0 - smoothstep(0.12, 0.45, max(w.x, w.y));
    if (line <= 0.0) discard;
    vec2 ndc = (gl_FragCoord.xy - u_viewport.xy) / u_viewport.zw * 2.0 - 1.0;
    vec3 sky = u_bg * (1.0 + 0.10 * clamp(-ndc.y * sign(-u_proj.y), -1.0, 1.0));  // as ground.frag.glsl
    float r = length(v_q) / u_fade;
    f_color = vec4(mix(sky, mix(u_floor, u_line, line * 0.85), exp(-r * r)), 0.0);
}
