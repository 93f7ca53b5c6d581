"""``--style body``: the mesh a skeleton gets (closed, one piece, weights that sum to one, fingers
and faces folded away), the transforms that pose it (dual quaternions; swing transforms for
joint positions), and real renders: every corpus file, one connected silhouette in rest and
bent poses, a bent knee as thick as the leg around it, textures."""

from __future__ import annotations

import dataclasses

import imageio.v3 as iio
import numpy as np
import pytest

import bvhrender
from bvhrender import body, figure
from bvhrender.body import pose, profile
from bvhrender.kinematics import euler_to_matrix

from conftest import CHAIN, SHARED_BVH, WALK, ZOMBIE, assert_one_line_error, run_bvhrender, shared_params

W, H = 160, 120
LIGHT = dict(color="white", background="black")  # white bodies on black: every shade stands out


def make_body(clip, color=(0.9, 0.9, 0.85), texture=None) -> body.Body:
    up = np.eye(3)[1 if clip.up_axis() == "y" else 2]
    return body.for_clip(clip, np.eye(4), up, figure.sides(clip.names, clip.parents), color, texture)


def components(labels_of: np.ndarray) -> int:
    """How many 8-connected regions a boolean image has."""
    seen = np.zeros_like(labels_of)
    count = 0
    for start in zip(*np.nonzero(labels_of)):
        if seen[start]:
            continue
        count += 1
        stack = [start]
        seen[start] = True
        while stack:
            y, x = stack.pop()
            for ny, nx in ((y + dy, x + dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)):
                if 0 <= ny < seen.shape[0] and 0 <= nx < seen.shape[1] and labels_of[ny, nx] and not seen[ny, nx]:
                    seen[ny, nx] = True
                    stack.append((ny, nx))
    return count


def mesh_pieces(triangles: np.ndarray, n: int) -> int:
    parent = np.arange(n)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b, c in triangles:
        for u, v in ((a, b), (b, c)):
            ru, rv = find(u), find(v)
            if ru != rv:
                parent[ru] = rv
    return len({find(i) for i in range(n)})


@pytest.mark.parametrize("path", [WALK, ZOMBIE], ids=["walk", "zombie"])
def test_flat_parts_get_fewer_triangles_and_the_surface_keeps_its_shape(path):
    """Edge collapses where the body is flat take out around half the triangles surface nets
    give, keep the topology (the same Euler characteristic, every edge between two triangles),
    leave every vertex on the surface and keep the thin parts' own triangles."""
    from bvhrender.body import model, simplify, surface

    clip = bvhrender.load(path)
    mesh = make_body(clip).mesh
    up = np.eye(3)[1 if clip.up_axis() == "y" else 2]
    prims = model.geometry(clip.names, clip.parents, clip.skeleton.is_end_site, body.bind_world(clip)[:, :3, 3],
                           up).prims
    span = np.ptp(np.concatenate([prims.a, prims.b]), axis=0).max() + 2 * max(prims.r0.max(), prims.r1.max())
    cell = span / surface.CELLS
    values, origin = surface._grid(prims, cell)
    dense_v, dense_t = surface.surface_nets(values, origin, cell)

    def euler(v, t):
        return v - 3 * len(t) // 2 + len(t)

    assert 0.4 * len(dense_t) < len(mesh.triangles) < 0.65 * len(dense_t)
    assert euler(len(mesh.vertices), mesh.triangles) == euler(len(dense_v), dense_t)
    # as close to the surface as the dense mesh's vertices once moved onto it
    on_surface = np.abs(surface.field(prims, surface._onto(prims, dense_v, cell)[0])).max()
    assert np.abs(surface.field(prims, mesh.vertices.astype(float))).max() <= on_surface + 0.01 * cell
    # a flat mesh collapses and a curved one does not
    grid = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0)), -1).reshape(-1, 2)
    flat_v = np.c_[grid, np.zeros(36)]
    quads = [(i * 6 + j, i * 6 + j + 1, (i + 1) * 6 + j + 1, (i + 1) * 6 + j) for i in range(5) for j in range(5)]
    flat_t = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    flat_n = np.tile([0.0, 0.0, 1.0], (36, 1))
    assert len(simplify.simplify(flat_v, flat_n, flat_t, 1.0)[2]) < len(flat_t)
    bent = np.c_[0.6 * (-1.0) ** grid, np.full(36, 0.5)]  # ridged both ways: no two neighbours alike
    bent /= np.linalg.norm(bent, axis=1, keepdims=True)
    assert len(simplify.simplify(flat_v, bent, flat_t, 1.0)[2]) == len(flat_t)


@pytest.mark.parametrize("path", [WALK, ZOMBIE, CHAIN], ids=["walk", "zombie", "chain"])
def test_mesh_is_closed_one_piece_and_weights_sum_to_one(path):
    clip = bvhrender.load(path)
    mesh = make_body(clip).mesh
    assert 2 * len(mesh.edges) == 3 * len(mesh.triangles)  # every edge between exactly two triangles
    assert mesh_pieces(mesh.triangles, len(mesh.vertices)) == 1
    assert (mesh.weights >= 0).all()
    np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0, atol=1e-6)
    assert ((mesh.joints >= 0) & (mesh.joints < len(clip.names))).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    # the normals point out: away from the bone each vertex mostly follows, in the pose it is made in
    bind = body.bind_world(clip)[:, :3, 3]
    main = mesh.joints[np.arange(len(mesh.joints)), mesh.weights.argmax(axis=1)].astype(int)
    assert (np.einsum("vk,vk->v", mesh.vertices - bind[main], mesh.normals) > 0).mean() > 0.9


def test_weights_fall_across_a_joint():
    """Along the leg, the thigh's weight falls from one to none around the knee, never jumping."""
    clip = bvhrender.load(WALK)
    mesh = make_body(clip).mesh
    rest = clip.rest_positions()
    hip, knee, ankle = (clip.skeleton.index(n) for n in ("LeftUpLeg", "LeftLeg", "LeftFoot"))
    w_thigh = np.where(mesh.joints == hip, mesh.weights, 0).sum(axis=1)
    axis = rest[ankle] - rest[hip]
    t = (mesh.vertices - rest[hip]) @ axis / (axis @ axis)
    radial = np.linalg.norm(mesh.vertices - rest[hip] - np.outer(t, axis), axis=1)
    leg = (radial < 0.1 * np.linalg.norm(axis)) & (t > 0.15) & (t < 0.9)
    k = ((rest[knee] - rest[hip]) @ axis) / (axis @ axis)
    assert w_thigh[leg & (t < k - 0.15)].min() > 0.95
    assert w_thigh[leg & (t > k + 0.1)].max() < 0.05
    middle = leg & (np.abs(t - k) < 0.03)
    assert 0.2 < w_thigh[middle].mean() < 0.8


def test_roles_from_the_names_exporters_use():
    cases = {"LeftUpLeg": "thigh", "thigh.L": "thigh", "upperleg01.R": "thigh", "LeftHip": "thigh",
             "rShin": "shin", "LeftLeg": "shin", "LoArm_L": "forearm", "lShldr": "upperarm",
             "upper_arm.R": "upperarm", "Hips": "pelvis", "LHipJoint": "pelvis", "Spine1": "spine",
             "Chest2": "chest", "neck01": "neck", "Head": "head", "RightHandIndex1": "finger",
             "LeftToeBase": "toe", "jaw": "face", "Root": "pelvis", "LowerBack": "spine"}
    for name, role in cases.items():
        side = figure.side_of(name)
        assert profile.role_of(name, side) == role, name
    assert profile.role_of("child1", 0) is None


def test_small_parts_fold_into_hands_feet_and_heads():
    """The zombie's fingers, jaw, tongue and eyes get no capsules; its hands, feet and head do."""
    clip = bvhrender.load(ZOMBIE)
    prims = make_body(clip).figure
    owners = {clip.names[j] for j in prims.a}
    assert {"Hand_L", "Hand_R", "Foot_L", "Foot_R", "Head"} <= owners
    assert not {n for n in owners if any(w in n for w in ("Index", "Thumb", "Jaw", "Tongue", "Eye", "Toe"))}


def test_a_rig_without_names_gets_even_tubes():
    clip = bvhrender.load(CHAIN)
    bind = body.bind_world(clip)[:, :3, 3]
    prims = profile.primitives(clip.names, clip.parents, bind, figure.sides(clip.names, clip.parents),
                               np.array([0.0, 1.0, 0.0]))
    assert len(prims) == 3 and np.ptp(prims.r0) == 0 and np.ptp(prims.r1) == 0
    assert (prims.flat == 0).all()


def test_dual_quaternions_move_points_as_their_matrices_do():
    rng = np.random.default_rng(1)
    m = np.tile(np.eye(4), (50, 1, 1))
    m[:, :3, :3] = euler_to_matrix("ZXY", rng.uniform(-180, 180, (50, 3)))
    m[:, :3, 3] = rng.normal(size=(50, 3)) * 10
    dq = pose.dual_quaternions(m).astype(np.float64)
    r, d = dq[:, :4], dq[:, 4:]
    p = rng.normal(size=(50, 3))
    # the vertex shader's formula (body_skin.vert.glsl)
    moved = p + 2 * np.cross(r[:, :3], np.cross(r[:, :3], p) + r[:, 3:] * p)
    moved += 2 * (r[:, 3:] * d[:, :3] - d[:, 3:] * r[:, :3] + np.cross(r[:, :3], d[:, :3]))
    np.testing.assert_allclose(moved, np.einsum("nkl,nl->nk", m[:, :3, :3], p) + m[:, :3, 3], atol=1e-4)


def test_swing_transforms_pose_a_skeleton_from_its_positions_alone(walk):
    """From FK positions only: each joint sits where it is, each bone points where it points,
    and the rotation differs from the capture's own by at most a twist about the bone."""
    frames = np.arange(0, len(walk), 7)
    positions = walk.world_positions(frames)
    rest = walk.rest_positions()
    t = pose.swing_transforms(walk.parents, rest, positions)
    rot = t[..., :3, :3]
    np.testing.assert_allclose(rot @ rot.transpose(0, 1, 3, 2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-9)
    np.testing.assert_allclose(t[..., :3, 3], positions, atol=1e-12)
    true = walk.world_transforms(frames)[..., :3, :3]
    for j in range(len(walk.names)):
        kids = np.flatnonzero(walk.parents == j)
        if len(kids) != 1:
            continue
        c = kids[0]
        bone = rest[c] - rest[j]
        if np.linalg.norm(bone) < 1e-6:
            continue
        np.testing.assert_allclose(np.einsum("fkl,l->fk", rot[:, j], bone), positions[:, c] - positions[:, j],
                                   atol=1e-6)
        # the capture's rotation undone leaves a turn about the bone only
        rel = np.einsum("flk,flm->fkm", true[:, j], rot[:, j])
        unit = bone / np.linalg.norm(bone)
        np.testing.assert_allclose(np.einsum("fkl,l->fk", rel, unit), np.broadcast_to(unit, (len(frames), 3)),
                                   atol=1e-6)


def test_swing_transforms_take_the_least_turn():
    """A straight chain bending in one plane: no joint twists about its bone."""
    parents = np.array([-1, 0, 1])
    rest = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0]])
    a = np.radians(60)
    bent = np.array([[[0.0, 0, 0], [0, 1, 0], [np.sin(a), 1 + np.cos(a), 0]]])
    t = pose.swing_transforms(parents, rest, bent)
    np.testing.assert_allclose(t[0, 0, :3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(t[0, 1, :3, 2], [0, 0, 1], atol=1e-12)  # turned about z only


def silhouette(renderer, frame) -> np.ndarray:
    """Where the bodies of ``frame`` cover the floor: the frame against the same frame without
    them (render white bodies on black, ``LIGHT``, so the darkest shade stands out)."""
    renderer.draw(frame)
    image = renderer.rgb().astype(int)
    bare = dataclasses.replace(frame, tiles=tuple(dataclasses.replace(t, bodies=()) for t in frame.tiles))
    renderer.draw(bare)
    return np.abs(image - renderer.rgb()).max(axis=2) > 8


@pytest.mark.parametrize("path", shared_params())
def test_every_corpus_file_renders_as_one_body(path, renderer):
    scene = bvhrender.prepare(path, width=W, height=H, style="body", **LIGHT)
    mask = silhouette(renderer, scene.frame(scene.length // 2))
    assert mask.sum() > 30
    assert components(mask) == 1


@pytest.mark.parametrize("path, frames", [(WALK, (0, 25, 50, 75)), (ZOMBIE, (0, 20)), (CHAIN, (0, 60))],
                         ids=["walk", "zombie", "chain"])
def test_silhouette_is_one_region_in_rest_and_bent_poses(path, frames, renderer):
    scene = bvhrender.prepare(path, width=W, height=H, style="body", **LIGHT)
    for k in frames:
        assert components(silhouette(renderer, scene.frame(k))) == 1, k
    # and in the bind pose itself: every bone at its bind transform
    frame = scene.frame(0)
    tile = frame.tiles[0]
    still = scene.bodies[0].bones(body.bind_world(scene.clips[0])[None])
    posed = dataclasses.replace(tile.bodies[0], bones=still, row=0)
    mask = silhouette(renderer, dataclasses.replace(frame, tiles=(dataclasses.replace(tile, bodies=(posed,)),)))
    assert mask.sum() > 100 and components(mask) == 1


def _widths_across(mask: np.ndarray, point: np.ndarray, direction: np.ndarray) -> float:
    """The mask's run through ``point`` across ``direction`` (pixels), a quarter pixel at a time."""
    normal = np.array([-direction[1], direction[0]]) / np.linalg.norm(direction)
    steps = np.arange(-200, 200) * 0.25
    pts = np.round(point[None] + steps[:, None] * normal[None]).astype(int)
    inside = (pts[:, 0] >= 0) & (pts[:, 0] < mask.shape[1]) & (pts[:, 1] >= 0) & (pts[:, 1] < mask.shape[0])
    hit = np.zeros(len(steps), bool)
    hit[inside] = mask[pts[inside, 1], pts[inside, 0]]
    centre = len(steps) // 2
    if not hit[centre]:
        return 0.0
    lo = centre - np.argmin(hit[centre::-1])
    hi = centre + np.argmin(hit[centre:])
    return (hi - lo) * 0.25


def test_a_bent_knee_keeps_the_legs_thickness(renderer):
    """The walk's deepest left-knee bend, seen square to the bend: the leg's width across the
    knee is within 25% of its width just above and below it (no pinch, no balloon)."""
    clip = bvhrender.load(WALK)
    hip, knee, ankle = (clip.skeleton.index(n) for n in ("LeftUpLeg", "LeftLeg", "LeftFoot"))
    pos = clip.world_positions()
    u, v = pos[:, hip] - pos[:, knee], pos[:, ankle] - pos[:, knee]
    angle = np.degrees(np.arccos(np.einsum("fk,fk->f", u, v) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)))
    k = int(np.argmin(angle))
    assert 180 - angle[k] > 45  # a real bend
    normal = np.cross(u[k], v[k])
    best = None
    for azimuth in range(0, 360, 15):  # the camera most square to the bend
        scene = bvhrender.prepare(clip, width=320, height=320, style="body", camera="fixed", azimuth=azimuth,
                                  elevation=0.0, start=k, end=k + 1, color="#808080")
        cam = scene.frame(0).tiles[0].camera
        look = (cam.target - cam.eye) / np.linalg.norm(cam.target - cam.eye)
        score = abs(look @ normal) / np.linalg.norm(normal)
        if best is None or score > best[0]:
            best = (score, scene)
    scene = best[1]
    frame = scene.frame(0)
    renderer.draw(frame)
    image = renderer.rgb().astype(int)
    leg = (image[:, :, 2] - image[:, :, 0] > 25) & silhouette(renderer, frame)  # the left side's cool tint
    px = frame.tiles[0].camera.project(scene.positions(0, [0])[0, [hip, knee, ankle]], 320, 320)[:, :2]
    h, kn, a = px
    near = [_widths_across(leg, kn + f * (h - kn), h - kn) for f in (0.3, 0.35)]
    near += [_widths_across(leg, kn + f * (a - kn), a - kn) for f in (0.3, 0.35)]
    # across the knee: along the bend's bisector, square to the leg's mean direction there
    through = (kn - h) / np.linalg.norm(kn - h) + (a - kn) / np.linalg.norm(a - kn)
    at_knee = _widths_across(leg, kn, through)
    reference = float(np.mean(near))
    assert reference > 5
    assert abs(at_knee / reference - 1) <= 0.25, (at_knee, near)


def checker(path, n=8, size=64):
    y, x = np.mgrid[:size, :size] // (size // n)
    image = np.where(((x + y) % 2)[..., None] == 0, [230, 40, 40], [40, 40, 230]).astype(np.uint8)
    iio.imwrite(path, image)
    return path


def test_texture_wraps_an_image_around_the_body(tmp_path, renderer):
    tex = checker(tmp_path / "checker.png")
    plain = next(bvhrender.frames(WALK, width=W, height=H, style="body", indices=[50], renderer=renderer))
    textured = next(bvhrender.frames(WALK, width=W, height=H, style="body", texture=str(tex), indices=[50],
                                     renderer=renderer))
    mask = np.abs(plain.astype(int) - textured).max(axis=2) > 40
    assert mask.sum() > 100
    body_px = textured[mask].astype(int)
    # both of the checker's colours show
    assert ((body_px[:, 0] - body_px[:, 2]) > 40).sum() > 20 and ((body_px[:, 2] - body_px[:, 0]) > 40).sum() > 20


def test_texture_is_wrapped_in_cells_not_scattered(tmp_path, renderer):
    """A coarse checker shows as whole cells on the body: neighbouring body pixels mostly take
    the same colour (texture coordinates read from the wrong place, as they once were, scatter
    the image into speckle, where a neighbour matches about half the time)."""
    tex = checker(tmp_path / "checker.png", n=2)
    size = dict(width=2 * W, height=2 * H, style="body", indices=[50], renderer=renderer)
    plain = next(bvhrender.frames(WALK, **size)).astype(int)
    textured = next(bvhrender.frames(WALK, texture=str(tex), **size)).astype(int)
    body_px = np.abs(plain - textured).max(axis=2) > 40
    red = textured[..., 0] > textured[..., 2]
    across = body_px[:, 1:] & body_px[:, :-1]
    down = body_px[1:] & body_px[:-1]
    same = np.r_[(red[:, 1:] == red[:, :-1])[across], (red[1:] == red[:-1])[down]].mean()
    assert body_px.sum() > 500 and same > 0.75, same


def test_texture_errors(tmp_path):
    out = tmp_path / "a.png"
    r = run_bvhrender(WALK, "-o", out, "--texture", tmp_path / "nothing.png", "--start", "0", "--end", "1",
                      "--style", "body")
    assert "no such texture image" in assert_one_line_error(r, "nothing.png") and not out.exists()
    for name, text in [("text.png", "not an image"), ("tiny.png", "hi")]:  # not imageio's plugins' complaints
        (tmp_path / name).write_text(text)
        r = run_bvhrender(WALK, "-o", out, "--texture", tmp_path / name, "--start", "0", "--end", "1",
                          "--style", "body")
        assert assert_one_line_error(r, name).endswith(f"{name}: the texture is not an image file (PNG, JPEG, ...)")
    r = run_bvhrender(WALK, "-o", out, "--texture", checker(tmp_path / "c.png"), "--start", "0", "--end", "1")
    assert_one_line_error(r, "--texture", "body", status=2)
    assert not out.exists()


def test_a_texture_of_90_megapixels_is_shrunk_without_a_word(tmp_path):
    """Past 89 megapixels Pillow warns of a decompression bomb; the image is shrunk anyway."""
    iio.imwrite(tmp_path / "big.png", np.zeros((9500, 9500), np.uint8))
    r = run_bvhrender(WALK, "-o", tmp_path / "a.png", "--texture", tmp_path / "big.png", "--start", "0",
                      "--end", "1", "--style", "body", "-q")
    assert (r.returncode, r.stderr) == (0, "")


def test_sheet_shows_points_sticks_and_body(tmp_path):
    """The method's point and stick models beside the body (the texture is the body row's)."""
    out = tmp_path / "sheet.png"
    run_bvhrender("sheet", WALK, "-o", out, "--styles", "points,sticks,body", "--frames", "2", "--size", "96x72",
                  "--texture", checker(tmp_path / "c.png"), check=True)
    image = iio.imread(out)
    third = image.shape[0] // 3
    rows = [image[i * third : (i + 1) * third].astype(int) for i in range(3)]
    assert all(np.abs(a - b).max() > 60 for a, b in zip(rows, rows[1:]))


def test_joint_positions_get_a_body_that_follows_them(walk, renderer):
    """A clip of joint positions only (the walk's, through its own rig): a body posed by swing
    transforms, one region, covering nearly what the BVH's own body covers."""
    from bvhrender import joints, skeletons

    rig = skeletons.Rig("walk", walk.names, tuple(int(p) for p in walk.parents), walk.fps)
    clip = joints.make(walk.world_positions(), skeleton=rig, fps=walk.fps)
    masks = []
    for c in (walk, clip):
        scene = bvhrender.prepare(c, width=W, height=H, style="body", camera="fixed", azimuth=90.0,
                                  distance=4.0 * walk.figure_height(), **LIGHT)
        masks.append(silhouette(renderer, scene.frame(50)))
    assert components(masks[1]) == 1
    overlap = (masks[0] & masks[1]).sum() / (masks[0] | masks[1]).sum()
    assert overlap > 0.7, overlap


def test_a_humanml3d_array_gets_a_body(renderer):
    """22 SMPL joints in metres, no End Sites, bare wrists and a bare head: a whole body."""
    from motion_synth import t2m_walk

    clip = bvhrender.from_joints(t2m_walk(60))
    scene = bvhrender.prepare(clip, width=W, height=H, style="body", **LIGHT)
    owners = {clip.names[j] for j in scene.bodies[0].figure.a}
    assert {"left_wrist", "right_wrist", "head", "left_ankle"} <= owners
    for k in (0, 30):
        assert components(silhouette(renderer, scene.frame(k))) == 1


@pytest.mark.parametrize("layout", ["side", "overlay"])
def test_several_bodies_in_one_render(layout, renderer):
    """Two captures side by side (each tile its body) or overlaid (both in one): every body whole."""
    scene = bvhrender.prepare([WALK, ZOMBIE], width=2 * W, height=H, style="body", layout=layout, **LIGHT)
    frame = scene.frame(20)
    assert sum(len(t.bodies) for t in frame.tiles) == 2
    mask = silhouette(renderer, frame)
    if layout == "side":
        assert all(components(m) == 1 for m in (mask[:, :W], mask[:, W:]))
    else:
        assert 1 <= components(mask) <= 2 and mask.sum() > 100


def test_edges_are_anti_aliased_as_multisampling_would(renderer, monkeypatch):
    """The silhouette fins bring the body's edges close to a 4x multisampled render of it, and
    without them the edges are the rasteriser's stair-steps."""
    from bvhrender.gl import body as gl_body

    frame = bvhrender.prepare(WALK, width=W, height=H, style="body", **LIGHT).frame(50)

    def image(f):
        renderer.draw(f)
        return renderer.rgb().astype(int)

    ours, reference = image(frame), image(dataclasses.replace(frame, msaa=4))
    draw = gl_body._OnGpu.draw
    monkeypatch.setattr(gl_body._OnGpu, "draw", lambda self, vao, mode: None if vao is self.fins
                        else draw(self, vao, mode))
    jagged = image(frame)
    edge = np.abs(jagged - reference).max(axis=2) > 8  # where multisampling changes anything
    assert edge.sum() > 50
    err_ours = np.abs(ours - reference)[edge].mean()
    err_jagged = np.abs(jagged - reference)[edge].mean()
    assert err_ours < 0.7 * err_jagged, (err_ours, err_jagged)


def test_roles_read_from_the_tree_where_names_fall_short():
    """A floor helper above the root gets no part; a rig with no head finds it atop the neck;
    BioVision's LeftShoulder (its child the elbow) is the upper arm, MotionBuilder's a clavicle."""
    names = ["joint_Root", "Hips", "Spine", "Neck", "Neck1", "Neck1_end", "LeftShoulder", "LeftElbow",
             "RightShoulder", "RightArm"]
    parents = np.array([-1, 0, 1, 2, 3, 4, 2, 6, 2, 8])
    end = np.array([n.endswith("_end") for n in names])
    side = np.array([figure.side_of(n) for n in names])
    got = dict(zip(names, profile.roles(names, parents, side, end)))
    assert got["joint_Root"] == "helper" and got["Hips"] == "pelvis"
    assert got["Neck1"] == "head" and got["Neck"] == "neck"
    assert got["LeftShoulder"] == "upperarm" and got["RightShoulder"] == "clavicle"


def test_taller_frames_get_finer_meshes():
    from bvhrender.body.surface import CELLS, MAX_CELLS, cells_for

    assert cells_for(120) == cells_for(720) == CELLS and cells_for(1080) > CELLS and cells_for(8192) == MAX_CELLS
    clip = bvhrender.load(WALK)
    up = np.array([0.0, 1.0, 0.0])
    side = figure.sides(clip.names, clip.parents)
    small, large = (len(body.for_clip(clip, np.eye(4), up, side, (1, 1, 1), height=h).mesh.triangles)
                    for h in (480, 1080))
    assert large > 1.5 * small


@pytest.mark.parametrize("hierarchy", [
    "ROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\n",
    "ROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nEnd Site\n{\nOFFSET 0 10 0\n}\n}\n"],
    ids=["one-joint", "one-bone"])
def test_the_smallest_rigs_get_a_body(hierarchy, renderer):
    clip = bvhrender.loads(f"HIERARCHY\n{hierarchy}MOTION\nFrames: 2\nFrame Time: 0.033\n0 0 0\n1 0 0\n")
    scene = bvhrender.prepare(clip, width=W, height=H, style="body", **LIGHT)
    mesh = scene.bodies[0].mesh
    assert np.isfinite(mesh.vertices).all() and 2 * len(mesh.edges) == 3 * len(mesh.triangles)
    assert components(silhouette(renderer, scene.frame(1))) == 1


def test_overlays_draw_on_a_body_and_keep_its_shadow(renderer):
    """Trails and contact marks are impostors over the body; the body's shadow casters (alpha
    below 0) stay in the frame with them, and they cast the shadow."""
    scene = bvhrender.prepare(WALK, width=W, height=H, style="body", trail=("root",), contacts=True, **LIGHT)
    tile = scene.frame(60).tiles[0]
    alpha = tile.rows[:, 11]
    assert (alpha < 0).sum() == len(scene.bodies[0].figure) and (alpha > 0).any()
    renderer.draw(scene.frame(60))
    with_overlays = renderer.rgb().astype(int)
    plain = next(bvhrender.frames(WALK, width=W, height=H, style="body", indices=[60], renderer=renderer, **LIGHT))
    assert np.abs(with_overlays - plain).max() > 40  # the overlays show
    shadowless = dataclasses.replace(tile, rows=tile.rows[alpha > 0])
    renderer.draw(dataclasses.replace(scene.frame(60), tiles=(shadowless,)))
    assert np.abs(renderer.rgb().astype(int) - with_overlays).max() > 10  # the body's shadow was there


@pytest.mark.parametrize("fade", ["linear", "none"])
def test_onion_skin_of_bodies(fade, renderer):
    """Several poses of one body in one still (faded copies of the mesh, or the one mesh drawn
    pose after pose): as many separate figures as poses spread along a walk."""
    from bvhrender.onionskin import onion

    image = onion(WALK, width=2 * W, height=H, style="body", frames=[0, 50, 100], fade=fade, renderer=renderer,
                  **LIGHT)
    bare = onion(WALK, width=2 * W, height=H, style="points", frames=[0], fade=fade, renderer=renderer,
                 **{**LIGHT, "color": "black"})  # the floor alone, as near as a style draws it
    mask = np.abs(image.astype(int) - bare).max(axis=2) > 24
    assert components(mask) >= 2 and mask.sum() > 300


def test_a_rest_pose_with_the_arms_down_binds_to_a_frame_with_them_apart():
    """CMU's BioVision export rests with the arms hanging, which fused them to the torso; its
    first frame holds them out. A T-pose rest (the fixture walk) stays the bind pose."""
    arms_down = SHARED_BVH / "cmu_10_01_biovision19j_30fps.bvh"
    if not arms_down.is_file():
        pytest.skip(f"no {arms_down.name} in the real-world corpus (only in the team's checkout)")
    clip = bvhrender.load(arms_down)
    bind = body.bind_world(clip)[:, :3, 3]
    up = clip.up_vector()
    assert body.spread(bind, up) > 2 * body.spread(clip.rest_positions(), up)
    walk = bvhrender.load(WALK)
    np.testing.assert_array_equal(body.bind_world(walk)[:, :3, 3], walk.rest_positions())


def green(image: np.ndarray) -> np.ndarray:
    """Where a frame is green: the highlight colour these tests pick, far from white, black and
    the side tints."""
    px = image.astype(int)
    return px[..., 1] - np.maximum(px[..., 0], px[..., 2]) > 40


def test_highlights_colour_the_body(tmp_path, renderer):
    """The overlays' colours reach the mesh: a highlighted joint's part of the body (a head high,
    a thigh low), the whole body on highlighted frames and none on the others, over a texture
    too; the summary says nothing is left out."""
    size = dict(width=W, height=H, style="body", highlight_color="#00ff00", renderer=renderer, **LIGHT)

    def shot(index=60, **kw):
        return next(bvhrender.frames(WALK, indices=[index], **size, **kw))

    plain = shot()
    assert not green(plain).any()
    head, thigh = (np.argwhere(green(shot(highlight=(joint,)))) for joint in ("Head", "LeftUpLeg"))
    assert len(head) > 15 and len(thigh) > 15
    assert head[:, 0].mean() + 20 < thigh[:, 0].mean()  # rows: the head's above the thigh's
    lit = plain.max(axis=2) > 100  # the white body (the floor is dark)
    tinted = shot(highlight_frames="50:70")
    assert (np.abs(tinted.astype(int) - plain).max(axis=2) > 40)[lit].mean() > 0.8 and green(tinted).sum() > 100
    assert not green(shot(10, highlight_frames="50:70")).any()
    textured = shot(texture=str(checker(tmp_path / "checker.png")), highlight=("LeftUpLeg",))
    assert green(textured).sum() > 0.5 * len(thigh)
    stats = bvhrender.render(WALK, tmp_path / "a_%02d.png", width=96, height=72, style="body", start=40, end=43,
                             highlight_frames="40:60", contacts=True)
    assert stats.frames == 3 and not [n for n in stats.notes if n.startswith("body")]


def test_an_onion_skin_of_a_body_shows_each_poses_highlight(renderer):
    """``onion``: every pose's body takes the overlays' tints, faded with the pose."""
    from bvhrender.onionskin import onion

    shots = {name: onion(WALK, width=2 * W, height=H, style="body", frames=[0, 50, 100], renderer=renderer,
                         highlight_color="#00ff00", **kw, **LIGHT)
             for name, kw in (("plain", {}), ("highlighted", {"highlight": ("LeftUpLeg",)}))}
    def greenish(image):  # the oldest pose fades far towards the black background
        px = image.astype(int)
        return px[..., 1] > 1.4 * np.maximum(px[..., 0], px[..., 2]) + 8

    assert not greenish(shots["plain"]).any()
    assert components(greenish(shots["highlighted"])) == 3


def test_planted_feet_turn_the_bodys_foot_green(renderer):
    """``--contacts``: in frames where a foot is planted, green shows low on the body; the foot's
    toes, folded into it with no capsule of their own, take its colour (``overlays.carriers``)."""
    from bvhrender import overlays

    scene = bvhrender.prepare(ZOMBIE, width=W, height=H, style="body", contacts=True, **LIGHT)
    clip, fig = scene.clips[0], scene.figures[0]
    carrier = overlays.carriers(np.asarray(clip.parents), fig.a)
    owners = set(fig.a.tolist())
    folded = [j for j in range(len(clip.parents)) if j not in owners and carrier[j] != j]
    assert folded and all(carrier[j] in owners for j in folded)
    assert all(carrier[j] == j for j in owners)
    planted = 0
    for frame in scene.frames(range(0, scene.length, max(1, scene.length // 12))):
        pose = frame.tiles[0].bodies[0]
        renderer.draw(frame)
        rows = np.argwhere(green(renderer.rgb()))[:, 0]
        if pose.tints is not None and (pose.tints[pose.row, :, :3] == np.float32(overlays.PLANTED)).all(axis=1).any():
            planted += 1
            assert len(rows) > 3 and rows.mean() > 0.6 * H  # low in the frame: a foot
        else:
            assert not len(rows)
    assert planted, "no frame with a planted foot"
    plain = bvhrender.prepare(ZOMBIE, width=W, height=H, style="body", trail=("root",), **LIGHT)
    assert plain.frame(0).tiles[0].bodies[0].tints is None  # trails change no colour: no tints drawn


def test_tints_take_the_changed_capsules_colours_per_joint():
    """``overlays.tints``: the capsules whose colour changed give their joints' tints (alpha 1),
    the others none; unchanged rows give None."""
    from bvhrender import overlays
    from bvhrender.frame import ROW

    parents = np.array([-1, 0, 1, 1])
    static = np.zeros((2, ROW), np.float32)
    static[:, 8:11] = 0.5
    fig = figure.Figure(np.array([0, 1]), np.array([1, 2]), static, 0.1)
    rows = np.repeat(static[None], 3, axis=0)
    carrier = overlays.carriers(parents, fig.a)
    np.testing.assert_array_equal(carrier, [0, 1, 1, 1])
    assert overlays.tints(fig, rows, carrier) is None
    rows[1, 1, 8:11] = (0.0, 1.0, 0.0)
    tints = overlays.tints(fig, rows, carrier)
    assert tints.shape == (3, 4, 4) and tints.dtype == np.float32
    assert not tints[[0, 2]].any() and not tints[1, 0].any()
    np.testing.assert_array_equal(tints[1, 1:], [[0.0, 1.0, 0.0, 1.0]] * 3)
