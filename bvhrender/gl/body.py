"""The body pass: skinned meshes (``frame.BodyPose``), then their silhouettes' anti-aliasing fins.

Each body is skinned, lit and tinted once a frame into a buffer by transform feedback
(body_skin.vert.glsl), which its faces then read as vertices, and its fins (body.geom.glsl, one
point per edge) as a texture the buffer is copied into: skinning again there would cost four
times the vertices, and a CPU rasteriser runs a vertex shader per index of an indexed draw.
Tints (the overlays' colours, ``BodyPose.tints``) take a build of the skinning of their own, so
a body without them fetches none.

Each mesh's buffers are made once and kept for the last few meshes drawn (a render draws one
per clip; a batch of one rig keeps meeting the same cached mesh); a chunk of frames' bone
transforms (and tints) goes up as one float texture per mesh, and each frame only says which row
it is.
Per frame that is three draw calls per body (skin, faces, fins) and no per-vertex work in Python.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..frame import Tile

_KEEP = 8  # meshes whose buffers stay on the GPU
ROW = 1024  # vertices to a row of the textures the fins read (body.geom.glsl's BODY_ROW)


class BodyPass:
    """The body programs of one context and the GPU copies of the meshes and bones drawn."""

    def __init__(self, ctx, program):
        import moderngl

        self.ctx, self.gl = ctx, moderngl
        self.skin = {tinted: program("body_skin.vert.glsl", None, {"TINTED": "1"} if tinted else None,
                                     varyings=("out_position", "out_light", "out_tint")) for tinted in (False, True)}
        # The faces and the fins, untextured and textured: two builds, not a branch on a
        # uniform, which a CPU rasteriser would take both sides of for every pixel.
        self.mesh = {textured: program("body.vert.glsl", "body.frag.glsl", {"TEXTURED": "1"} if textured else None)
                     for textured in (False, True)}
        self.fins = {textured: program("body_fins.vert.glsl", "body.frag.glsl",
                                       {"BODY_ROW": str(ROW), **({"TEXTURED": "1"} if textured else {})},
                                       geometry="body.geom.glsl") for textured in (False, True)}
        for p in self.skin.values():
            p["u_bones"] = 0
        self.skin[True]["u_tints"] = 4
        for p in (self.mesh[True], self.fins[True]):
            p["u_texture"] = 1
        for p in self.fins.values():
            p["u_skinned"], p["u_static"] = 2, 3
        self._meshes: OrderedDict[int, _OnGpu] = OrderedDict()  # by id(mesh), the last used last

    def _on_gpu(self, mesh) -> _OnGpu:
        """The mesh's buffers, made on first sight."""
        got = self._meshes.get(id(mesh))
        if got is None:
            got = self._meshes[id(mesh)] = _OnGpu(self, mesh)
        self._meshes.move_to_end(id(mesh))
        return got

    def draw(self, t: Tile, view: np.ndarray, proj: np.ndarray) -> None:
        """The tile's bodies (depth-tested, written) and then their fins (tested, blended), into
        the bound framebuffer inside its scissor box."""
        from .passes import matrix_bytes

        for p in self.skin.values():
            p["u_view"].write(matrix_bytes(view))
        for p in (*self.mesh.values(), *self.fins.values()):
            p["u_proj"].write(matrix_bytes(proj))
        for p in self.fins.values():
            p["u_viewport"] = tuple(float(v) for v in t.viewport)
        bodies = [(pose, self._on_gpu(pose.mesh)) for pose in t.bodies]
        if len({id(p.mesh) for p in t.bodies}) < len(bodies):  # poses of one mesh share its buffer
            for body in bodies:
                self._draw([body])
        else:
            self._draw(bodies)
        while len(self._meshes) > max(_KEEP, len(bodies)):  # the least recently drawn go
            self._meshes.popitem(last=False)[1].release()

    def _draw(self, bodies: list) -> None:
        """Skin ``bodies`` ((pose, buffers) pairs of distinct meshes), then draw all their faces,
        then all their fins (so each fin blends over every body behind it)."""
        gl, ctx = self.gl, self.ctx
        for pose, got in bodies:
            got.upload(pose.bones, pose.tints)
            got.bones.use(0)
            tinted = pose.tints is not None
            if tinted:
                got.tints.use(4)
            self.skin[tinted]["u_row"] = pose.row
            got.skin[tinted].transform(got.skinned, gl.POINTS, vertices=len(pose.mesh.vertices))
            got.skinned_texture.write(got.skinned)  # a copy on the GPU, for the fins
        ctx.enable(gl.DEPTH_TEST | gl.CULL_FACE)
        ctx.disable(gl.BLEND)
        ctx.front_face = "cw"  # the projection flips Y, and with it the winding on screen
        ctx.depth_func = "<"
        for _, got in bodies:
            got.draw(got.faces, gl.TRIANGLES)
        ctx.disable(gl.CULL_FACE)
        ctx.front_face = "ccw"
        ctx.enable(gl.BLEND)
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA
        ctx.depth_mask = False
        ctx.depth_func = "<="
        for _, got in bodies:
            got.skinned_texture.use(2)
            got.static_texture.use(3)
            got.draw(got.fins, gl.POINTS)
        ctx.depth_mask = True
        ctx.depth_func = "<"
        ctx.disable(gl.BLEND)


class _OnGpu:
    """One mesh's buffers: its static vertices, the skinned ones, the faces and fins to draw, its
    image, and its bones texture (each mesh its own, so side-by-side tiles never re-upload)."""

    def __init__(self, passes: BodyPass, mesh):
        ctx, gl = passes.ctx, passes.gl
        data = np.concatenate([mesh.vertices, mesh.normals, mesh.joints, mesh.weights, mesh.uvs, mesh.colors],
                              axis=1).astype(np.float32)
        vbo = ctx.buffer(np.ascontiguousarray(data).tobytes())
        rows = -(-len(mesh.vertices) // ROW)
        self.skinned = ctx.buffer(reserve=rows * ROW * 12 * 4)  # position, light, tint; whole rows
        # the fins' textures (body.geom.glsl): the skinned vertices, copied in each frame, and
        # each vertex's texture coordinates and colour
        self.skinned_texture = ctx.texture((3 * ROW, rows), 4, dtype="f4")
        static = np.zeros((rows * ROW, 6), np.float32)
        static[: len(mesh.vertices)] = np.concatenate([mesh.uvs, mesh.colors], axis=1)
        self.static_texture = ctx.texture((2 * ROW, rows), 3, static.tobytes(), dtype="f4")
        for tex in (self.skinned_texture, self.static_texture):
            tex.filter = (gl.NEAREST, gl.NEAREST)
        textured = mesh.texture is not None
        # the textured build takes the texture coordinates, the other the colours
        layout = [(self.skinned, "3f 4x 3f 4x 4f", "in_position", "in_light", "in_tint"),
                  (vbo, "56x 3f 12x", "in_uv") if textured else (vbo, "68x 3f", "in_color")]
        faces = ctx.buffer(np.ascontiguousarray(mesh.triangles, np.uint32).tobytes())
        edges = ctx.buffer(np.ascontiguousarray(mesh.edges, np.uint32).tobytes())
        self.faces = ctx.vertex_array(passes.mesh[textured], layout, faces, index_element_size=4)
        self.fins = ctx.vertex_array(passes.fins[textured], [(edges, "4u", "in_edge")])
        self.skin = {tinted: ctx.vertex_array(p, [(vbo, "3f 3f 4f 4f 24x", "in_position", "in_normal", "in_joints",
                                                   "in_weights")]) for tinted, p in passes.skin.items()}
        self.texture = None
        if mesh.texture is not None:
            h, w = mesh.texture.shape[:2]
            self.texture = ctx.texture((w, h), 4, np.ascontiguousarray(mesh.texture[::-1]).tobytes())
            self.texture.filter = (gl.LINEAR, gl.LINEAR)
            self.texture.repeat_x = self.texture.repeat_y = True
        self.mesh, self.ctx, self.gl = mesh, ctx, gl  # holding the mesh keeps its id from being reused
        # the textures of the chunk last uploaded, and which arrays they hold (compared by identity)
        self.bones = self.tints = None
        self._held: dict[str, np.ndarray | None] = {"bones": None, "tints": None}
        self._objects = [vbo, self.skinned, self.skinned_texture, self.static_texture, faces, edges, self.faces,
                         self.fins, *self.skin.values(), self.texture]

    def upload(self, bones: np.ndarray, tints: np.ndarray | None) -> None:
        """A chunk's dual quaternions (K, N, 8) as a (2N x K) RGBA float texture, and its tints
        (K, N, 4), if any, as an (N x K) one, unless they are there."""
        self._texture("bones", bones, 2)
        if tints is not None:
            self._texture("tints", tints, 1)

    def _texture(self, name: str, values: np.ndarray, texels: int) -> None:
        """``values`` (K, N, 4 * texels) into the texture attribute ``name``, made anew for a new size."""
        if self._held[name] is values:
            return
        k, n = values.shape[:2]
        tex = getattr(self, name)
        if tex is None or tex.size != (texels * n, k):
            if tex is not None:
                tex.release()
            tex = self.ctx.texture((texels * n, k), 4, dtype="f4")
            tex.filter = (self.gl.NEAREST, self.gl.NEAREST)
            setattr(self, name, tex)
        tex.write(np.ascontiguousarray(values, np.float32).tobytes())
        self._held[name] = values

    def draw(self, vao, mode) -> None:
        if self.texture is not None:
            self.texture.use(1)
        vao.render(mode)

    def release(self) -> None:
        for obj in self._objects + [self.bones, self.tints]:
            if obj is not None:
                obj.release()
