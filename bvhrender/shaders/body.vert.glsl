#version 330
// The skinned body's vertices (body_skin.vert.glsl made them, in camera space, with their light
// and tints) projected, with their texture coordinates and colours, for its faces (its fins:
// body.geom.glsl).
uniform mat4 u_proj;
in vec3 in_position;
in vec3 in_light;
in vec4 in_tint;
in vec3 in_uv;
in vec3 in_color;
out Surface {
    vec3 pos;                // camera space
    vec3 light;              // shading.glsl's lighting()
    vec3 uv;
    vec3 color;
    vec4 tint;               // body_skin.vert.glsl's, premultiplied
    float edge;              // pixels outside the silhouette (the fins'); < 0 on the faces
} vs;

void main() {
    vs.pos = in_position;
    vs.light = in_light;
    vs.uv = in_uv;
    vs.color = in_color;
    vs.tint = in_tint;
    vs.edge = -1.0;
    gl_Position = u_proj * vec4(in_position, 1.0);
}
