#version 330
// Geometric anti-aliasing for the body: for each mesh edge (with the two triangles that share
// it) where the surface turns from facing the camera to facing away, a quad one pixel wide
// along the silhouette, on its outer side. Its fragments blend the surface's own shade over
// what lies behind by the pixel's coverage (shaders/body.frag.glsl), as the impostors' soft
// edges do, so the mesh needs no multisampling.
layout(lines_adjacency) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec4 u_viewport;
in Surface {
    vec3 pos;
    vec3 light;
    vec3 uv;
    vec3 color;
    float edge;
} gs[];
out Surface {
    vec3 pos;
    vec3 light;
    vec3 uv;
    vec3 color;
    float edge;
} fin;

const float WIDTH = 1.0;     // pixels: coverage falls from one half at the edge to none here

vec2 to_pixels(vec4 clip) {
    return clip.xy / clip.w * 0.5 * u_viewport.zw;
}

void emit(int i, vec2 shift, float edge) {
    vec4 clip = gl_in[i].gl_Position;
    gl_Position = vec4(clip.xy + shift / (0.5 * u_viewport.zw) * clip.w, clip.zw);
    fin.pos = gs[i].pos;
    fin.light = gs[i].light;
    fin.uv = gs[i].uv;
    fin.color = gs[i].color;
    fin.edge = edge;
    EmitVertex();
}

void main() {
    // vertices: o1, a, b, o2 with triangles (a, b, o1) and (b, a, o2) wound the same way
    vec3 o1 = gs[0].pos, a = gs[1].pos, b = gs[2].pos, o2 = gs[3].pos;
    bool f1 = dot(cross(b - a, o1 - a), a) < 0.0;          // faces the camera (eye at the origin)
    bool f2 = dot(cross(a - b, o2 - b), b) < 0.0;
    if (f1 == f2 || gl_in[1].gl_Position.w <= 0.0 || gl_in[2].gl_Position.w <= 0.0) return;
    vec2 pa = to_pixels(gl_in[1].gl_Position), pb = to_pixels(gl_in[2].gl_Position);
    vec2 d = pb - pa;
    float len = length(d);
    if (len < 1e-6) return;
    vec2 along = d / len;
    vec2 out_dir = vec2(-along.y, along.x);
    vec4 inner = f1 ? gl_in[0].gl_Position : gl_in[3].gl_Position;   // the front triangle's far corner
    if (dot(to_pixels(inner) - pa, out_dir) > 0.0) out_dir = -out_dir;
    vec2 reach = out_dir * WIDTH;
    emit(1, vec2(0.0), 0.0);
    emit(2, vec2(0.0), 0.0);
    emit(1, reach - along * 0.5 * WIDTH, WIDTH);
    emit(2, reach + along * 0.5 * WIDTH, WIDTH);
    EndPrimitive();
}
