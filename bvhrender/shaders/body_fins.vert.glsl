#version 330
// One point per mesh edge for body.geom.glsl, which reads the edge's vertices itself.
in uvec4 in_edge;            // o1, a, b, o2 (skin.silhouette_edges)
flat out uvec4 v_edge;

void main() {
    v_edge = in_edge;
    gl_Position = vec4(0.0);
}
