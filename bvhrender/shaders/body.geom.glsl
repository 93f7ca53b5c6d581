#version 330
// Geometric anti-aliasing for the body: for each mesh edge (with the two triangles that share
// it) where the surface turns from facing the camera to facing away, a quad one pixel wide
// along the silhouette, on its outer side. Its fragments blend the surface's own shade over
// what lies behind by the pixel's coverage (shaders/body.frag.glsl), as the impostors' soft
// edges do, so the mesh needs no multisampling.
// Each edge comes as one point carrying its four vertex numbers, and the vertices are read
// from textures: a CPU rasteriser runs a vertex shader per index of an indexed draw, so lines
// with adjacency would cost four vertex runs per edge, and nearly every edge emits nothing.
// Vertex v's texels are in row v / BODY_ROW (BODY_ROW is defined when the program is built).
layout(points) in;
layout(triangle_strip, max_vertices = 4) out;
uniform mat4 u_proj;
uniform vec4 u_viewport;
uniform sampler2D u_skinned; // three texels a vertex: position, light, tint (body_skin.vert.glsl's)
uniform sampler2D u_static;  // two: texture coordinates, colour
flat in uvec4 v_edge[];
out Surface {
    vec3 pos;
    vec3 light;
    vec3 uv;
    vec3 color;
    vec4 tint;
    float edge;
} fin;

const float WIDTH = 1.0;     // pixels: coverage falls from one half at the edge to none here

vec4 fetch(sampler2D s, uint v, int texels, int k) {
    return texelFetch(s, ivec2(int(v % uint(BODY_ROW)) * texels + k, int(v / uint(BODY_ROW))), 0);
}

vec2 to_pixels(vec4 clip) {
    return clip.xy / clip.w * 0.5 * u_viewport.zw;
}

void emit(uint v, vec3 pos, vec4 clip, vec2 shift, float edge) {
    gl_Position = vec4(clip.xy + shift / (0.5 * u_viewport.zw) * clip.w, clip.zw);
    fin.pos = pos;
    fin.light = fetch(u_skinned, v, 3, 1).xyz;
    fin.tint = fetch(u_skinned, v, 3, 2);
    fin.uv = fetch(u_static, v, 2, 0).xyz;
    fin.color = fetch(u_static, v, 2, 1).xyz;
    fin.edge = edge;
    EmitVertex();
}

void main() {
    // vertices: o1, a, b, o2 with triangles (a, b, o1) and (b, a, o2) wound the same way
    uvec4 e = v_edge[0];
    vec3 o1 = fetch(u_skinned, e.x, 3, 0).xyz, a = fetch(u_skinned, e.y, 3, 0).xyz;
    vec3 b = fetch(u_skinned, e.z, 3, 0).xyz, o2 = fetch(u_skinned, e.w, 3, 0).xyz;
    bool f1 = dot(cross(b - a, o1 - a), a) < 0.0;          // faces the camera (eye at the origin)
    bool f2 = dot(cross(a - b, o2 - b), b) < 0.0;
    if (f1 == f2) return;
    vec4 ca = u_proj * vec4(a, 1.0), cb = u_proj * vec4(b, 1.0);
    if (ca.w <= 0.0 || cb.w <= 0.0) return;
    vec2 pa = to_pixels(ca), pb = to_pixels(cb);
    vec2 d = pb - pa;
    float len = length(d);
    if (len < 1e-6) return;
    vec2 along = d / len;
    vec2 out_dir = vec2(-along.y, along.x);
    vec3 inner = f1 ? o1 : o2;                              // the front triangle's far corner
    if (dot(to_pixels(u_proj * vec4(inner, 1.0)) - pa, out_dir) > 0.0) out_dir = -out_dir;
    vec2 reach = out_dir * WIDTH;
    emit(e.y, a, ca, vec2(0.0), 0.0);
    emit(e.z, b, cb, vec2(0.0), 0.0);
    emit(e.y, a, ca, reach - along * 0.5 * WIDTH, WIDTH);
    emit(e.z, b, cb, reach + along * 0.5 * WIDTH, WIDTH);
    EndPrimitive();
}
