#version 330
// The grid over the floor rows of a tile, as one full-tile triangle (fullscreen.vert.glsl's).
// The floor coordinates of a pixel are a projective function of its screen position (the ray
// through it meets the floor plane), so each corner carries them homogeneously, (g * w, w)
// with w the ray's downward slope, and linear interpolation across the screen is exact: the
// fragment shader only divides, without a ray of its own (on a CPU rasteriser that costs every
// pixel, as does every use of a uniform: the line colour comes as a flat input).
uniform vec2 u_proj;         // P[0][0], P[1][1] of the projection
uniform mat3 u_cam_rot;      // camera-to-world rotation
uniform vec3 u_eye;
uniform vec3 u_up;
uniform float u_ground;
uniform vec3 u_centre;
uniform vec3 u_axis_u;
uniform vec3 u_axis_v;
uniform float u_spacing;
uniform vec2 u_phase;        // the centre's floor coordinates modulo the spacing
uniform vec3 u_delta;        // between the line and floor colours
noperspective out vec3 v_grid;  // (floor coordinates in cells, relative to a line) * w, and w
flat out vec3 v_delta;

#include "fullscreen.glsl"

void main() {
    vec2 p = fullscreen_corner();
    vec3 rd = u_cam_rot * vec3(p.x / u_proj.x, p.y / u_proj.y, -1.0);
    float down = -dot(rd, u_up);
    vec3 eye = u_eye - u_centre;
    // eye + rd * height / down on the floor, times down
    vec2 q = vec2(dot(eye, u_axis_u), dot(eye, u_axis_v)) * down
           + vec2(dot(rd, u_axis_u), dot(rd, u_axis_v)) * (dot(u_eye, u_up) - u_ground);
    v_grid = vec3((q + u_phase * down) / u_spacing, down);
    v_delta = u_delta;
    gl_Position = vec4(p, 1.0, 1.0);
}
