// How far from its axis a capsule's shadow reaches on the floor at height h above it, for both
// shadow shaders (gl/background.py bounds the drawing with the same formula and numbers).
uniform float u_size;        // the figure size: how soft and how far shadows reach
uniform vec3 u_shadow;       // height limit, spread with height, base reach (x size)

float reach(float r, float h) {
    return r + u_shadow.y * min(h, u_shadow.x * u_size) + u_shadow.z * u_size;
}
