#version 330
// The background: a gentle gradient, and a floor plane with a grid that fades into it.
// The ray through each pixel meets the floor analytically; grid lines are filtered by their
// screen-space footprint (fwidth) and dropped where they would be thinner than a pixel apart,
// so there is no moire at grazing angles.
uniform vec4 u_viewport;     // x, y, w, h of this tile in pixels
uniform vec2 u_proj;         // P[0][0], P[1][1] of the projection (P[1][1] < 0: Y flipped)
uniform mat3 u_cam_rot;      // camera-to-world rotation
uniform vec3 u_eye;
uniform vec3 u_up;
uniform vec3 u_axis_u;       // two floor axes, orthonormal to up
uniform vec3 u_axis_v;
uniform float u_ground;      // floor height along up
uniform vec3 u_centre;       // the floor under the figure: where the fog is thinnest
uniform float u_fade;        // fog radius on the floor
uniform float u_spacing;     // grid step
uniform vec3 u_bg;
uniform vec3 u_floor;
uniform vec3 u_line;
out vec4 f_color;

void main() {
    vec2 ndc = (gl_FragCoord.xy - u_viewport.xy) / u_viewport.zw * 2.0 - 1.0;
    vec3 rd = normalize(u_cam_rot * vec3(ndc.x / u_proj.x, ndc.y / u_proj.y, -1.0));
    vec3 sky = u_bg * (1.0 + 0.10 * clamp(-ndc.y * sign(-u_proj.y), -1.0, 1.0));

    float height = dot(u_eye, u_up) - u_ground;
    float down = -dot(rd, u_up);
    if (height <= 0.0 || down <= 1e-6) {                  // above the horizon: only the sky
        f_color = vec4(sky, 0.0);
        return;
    }
    float t = height / down;
    vec3 p = u_eye + rd * t - u_centre;
    vec2 q = vec2(dot(p, u_axis_u), dot(p, u_axis_v));

    vec2 g = q / u_spacing;
    vec2 w = max(fwidth(g), vec2(1e-6));
    vec2 dist = abs(fract(g - 0.5) - 0.5) / w;      // pixels to the nearest line
    float line = 1.0 - clamp(min(dist.x, dist.y) - 0.25, 0.0, 1.0);
    line *= 1.0 - smoothstep(0.12, 0.45, max(w.x, w.y));  // lines closer than ~3 px: fade out
    vec3 floor_col = mix(u_floor, u_line, line * 0.85);

    float r = length(q) / u_fade;
    float fog = exp(-r * r);
    f_color = vec4(mix(sky, floor_col, fog), 0.0);
}
