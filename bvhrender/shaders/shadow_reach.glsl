// How far from its axis a capsule's shadow reaches on the floor at height h above it, for a
// figure of the given size (how soft and how far shadows reach), for both shadow shaders
// (gl/background.py bounds the drawing with the same formula; the SHADOW_ numbers are its,
// compiled in).
float reach(float r, float h, float size) {
    return r + SHADOW_SPREAD * min(h, SHADOW_HEIGHT * size) + SHADOW_BASE * size;
}
