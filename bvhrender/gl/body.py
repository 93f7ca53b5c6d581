"""The body pass: skinned meshes (``frame.BodyPose``), then their silhouettes' anti-aliasing fins.

Each body is skinned once a frame into a buffer by transform feedback (body_skin.vert.glsl),
which its faces and its fins (body.geom.glsl) then both read: the fins' geometry shader sees
every edge, and skinning there again would cost four times the vertices.

Each mesh's buffers are made once and kept for the last few meshes drawn (a render draws one
per clip; a batch of one rig keeps meeting the same cached mesh); a chunk of frames' bone
transforms goes up as one float texture, and each frame only says which row it is. Per frame
that is three draw calls per body (skin, faces, fins) and no per-vertex work in Python.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..frame import BodyPose, Tile

_KEEP = 8  # meshes whose buffers stay on the GPU


class BodyPass:
    """The body programs of one context and the GPU copies of the meshes and bones drawn."""

    def __init__(self, ctx, program):
        import moderngl

        self.ctx, self.gl = ctx, moderngl
        self.skin = program("body_skin.vert.glsl", None, varyings=("out_position", "out_normal", "out_light"))
        self.mesh = program("body.vert.glsl", "body.frag.glsl")  # the faces
        self.fins = program("body.vert.glsl", "body.frag.glsl", geometry="body.geom.glsl")
        self.skin["u_bones"] = 0
        for p in (self.mesh, self.fins):
            p["u_texture"] = 1
        self._meshes: OrderedDict = OrderedDict()  # id(mesh) -> (mesh, vaos, texture, GL objects)
        self._bones = None  # the texture of the chunk last uploaded
        self._bones_of = None  # ... and which array it holds (compared by identity)

    def _buffers(self, mesh):
        """The mesh's vertex arrays (faces, fins) and texture, made on first sight."""
        got = self._meshes.get(id(mesh))
        if got is not None:
            self._meshes.move_to_end(id(mesh))
            return got[1:]
        ctx = self.ctx
        data = np.concatenate([mesh.vertices, mesh.normals, mesh.joints, mesh.weights, mesh.uvs, mesh.colors],
                              axis=1).astype(np.float32)
        vbo = ctx.buffer(np.ascontiguousarray(data).tobytes())
        skinned = ctx.buffer(reserve=len(mesh.vertices) * 9 * 4)
        layout = [(skinned, "3f 12x 3f", "in_position", "in_light"), (vbo, "56x 3f 3f", "in_uv", "in_color")]
        faces = ctx.buffer(np.ascontiguousarray(mesh.triangles, np.uint32).tobytes())
        edges = ctx.buffer(np.ascontiguousarray(mesh.edges, np.uint32).tobytes())
        vaos = (ctx.vertex_array(self.mesh, layout, faces, index_element_size=4),
                ctx.vertex_array(self.fins, layout, edges, index_element_size=4),
                ctx.vertex_array(self.skin, [(vbo, "3f 3f 4f 4f 24x", "in_position", "in_normal", "in_joints",
                                              "in_weights")]),
                skinned)
        texture = None
        if mesh.texture is not None:
            h, w = mesh.texture.shape[:2]
            texture = ctx.texture((w, h), 4, np.ascontiguousarray(mesh.texture[::-1]).tobytes())
            texture.filter = (self.gl.LINEAR, self.gl.LINEAR)
            texture.repeat_x = texture.repeat_y = True
        got = (mesh, vaos, texture, [vbo, faces, edges, *vaos] + ([texture] if texture else []))
        self._meshes[id(mesh)] = got  # holding the mesh keeps its id from being reused
        while len(self._meshes) > _KEEP:
            _release(self._meshes.popitem(last=False)[1][3])
        return got[1:]

    def _upload(self, bones: np.ndarray) -> None:
        """A chunk's dual quaternions (K, N, 8) as a (2N x K) RGBA float texture, unless it is there."""
        if self._bones_of is bones:
            return
        k, n = bones.shape[:2]
        if self._bones is None or self._bones.size != (2 * n, k):
            if self._bones is not None:
                self._bones.release()
            self._bones = self.ctx.texture((2 * n, k), 4, dtype="f4")
            self._bones.filter = (self.gl.NEAREST, self.gl.NEAREST)
        self._bones.write(np.ascontiguousarray(bones, np.float32).tobytes())
        self._bones_of = bones

    def draw(self, t: Tile, view: np.ndarray, proj: np.ndarray) -> None:
        """The tile's bodies (depth-tested, written) and then their fins (tested, blended), into
        the bound framebuffer inside its scissor box."""
        from .passes import matrix_bytes

        gl, ctx = self.gl, self.ctx
        self.skin["u_view"].write(matrix_bytes(view))
        for p in (self.mesh, self.fins):
            p["u_proj"].write(matrix_bytes(proj))
        self.fins["u_viewport"] = tuple(float(v) for v in t.viewport)
        for pose in t.bodies:
            self._skin(pose)
        ctx.enable(gl.DEPTH_TEST | gl.CULL_FACE)
        ctx.disable(gl.BLEND)
        ctx.front_face = "cw"  # the projection flips Y, and with it the winding on screen
        ctx.depth_func = "<"
        for pose in t.bodies:
            self._draw(pose, 0)
        ctx.disable(gl.CULL_FACE)
        ctx.front_face = "ccw"
        ctx.enable(gl.BLEND)
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA
        ctx.depth_mask = False
        ctx.depth_func = "<="
        for pose in t.bodies:
            self._draw(pose, 1)
        ctx.depth_mask = True
        ctx.depth_func = "<"
        ctx.disable(gl.BLEND)

    def _skin(self, pose: BodyPose) -> None:
        """The pose's vertices and normals, skinned and lit, into the mesh's buffer of them."""
        vaos, _, _ = self._buffers(pose.mesh)
        self._upload(pose.bones)
        self._bones.use(0)
        self.skin["u_row"] = pose.row
        vaos[2].transform(vaos[3], self.gl.POINTS, vertices=len(pose.mesh.vertices))

    def _draw(self, pose: BodyPose, which: int) -> None:
        vaos, texture, _ = self._buffers(pose.mesh)
        program = (self.mesh, self.fins)[which]
        program["u_textured"] = texture is not None
        if texture is not None:
            texture.use(1)
        vaos[which].render(self.gl.TRIANGLES if which == 0 else self.gl.LINES_ADJACENCY)


def _release(objs) -> None:
    for obj in objs:
        obj.release()
