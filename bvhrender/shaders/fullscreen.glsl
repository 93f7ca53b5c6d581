// One triangle covering the viewport, for full-tile passes (the scissor limits it to a
// rectangle): this vertex's corner, in normalised device coordinates.
vec2 fullscreen_corner() {
    return vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
}
