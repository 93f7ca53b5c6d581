#version 330
// The background without its grid: a gentle gradient, and a floor plane that fades into it
// with distance from the figure. The ray through each pixel meets the floor analytically. The
// alpha is how much of the floor shows through the fog, which scales the grid lines that
// grid.*.glsl blend over it; a camera that only slides along the floor (follow) sees this same
// image every frame, so it is drawn once.
uniform vec4 u_viewport;     // x, y, w, h of this tile in pixels
uniform vec2 u_proj;         // P[0][0], P[1][1] of the projection (P[1][1] < 0: Y flipped)
uniform mat3 u_cam_rot;      // camera-to-world rotation
uniform vec3 u_eye;
uniform vec3 u_up;
uniform float u_ground;      // floor height along up
uniform vec3 u_centre;       // the floor under the figure: where the fog is thinnest
uniform float u_fade;        // fog radius on the floor
uniform vec3 u_bg;
uniform vec3 u_floor;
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
    float r = length(u_eye + rd * (height / down) - u_centre) / u_fade;  // both on the floor
    float fog = exp(-r * r);
    f_color = vec4(mix(sky, u_floor, fog), fog);
}
