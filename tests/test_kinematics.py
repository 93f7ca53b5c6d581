"""Forward kinematics against the reference positions and against hand-built matrices."""

import itertools

import numpy as np
import pytest

import bvhrender
from bvhrender.kinematics import euler_to_matrix, matrix_to_euler

from conftest import SHARED_BVH, shared_params


def _diag(points: np.ndarray) -> float:
    flat = points.reshape(-1, 3)
    return float(np.linalg.norm(flat.max(axis=0) - flat.min(axis=0)))


@pytest.mark.parametrize("path", shared_params())
def test_matches_reference_positions(path):
    expected = np.load(SHARED_BVH / "expected" / f"{path.stem}.npz")
    idx = expected["frame_indices"]
    for mode, key in (("auto", "positions"), ("add", "positions_add"), ("replace", "positions_replace")):
        clip = bvhrender.load(path, positions=mode)
        assert clip.names == tuple(expected["names"])
        got = clip.world_positions(idx)
        tol = 1e-6 * _diag(expected[key])
        np.testing.assert_allclose(got, expected[key], rtol=0, atol=tol, err_msg=f"{path.name} positions={mode}")
    clip = bvhrender.load(path)
    readings = dict(zip(expected["position_joints"].tolist(), expected["position_readings"].tolist()))
    assert clip.position_readings == readings


def _elementary(axis: str, degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return {
        "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def _chain(order: str, angles: tuple[float, float, float]) -> str:
    channels = " ".join(f"{a}rotation" for a in order)
    values = " ".join(str(a) for a in angles)
    return f"""HIERARCHY
ROOT hips
{{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition {channels}
  JOINT knee
  {{
    OFFSET 0 -4 0
    CHANNELS 3 {channels}
    End Site
    {{
      OFFSET 0.5 0 2
    }}
  }}
}}
MOTION
Frames: 1
Frame Time: 0.04
10 20 30 {values} {values}
"""


@pytest.mark.parametrize("order", ["".join(p) for p in itertools.permutations("XYZ")])
def test_each_rotation_order_composes_intrinsically(order):
    angles = (30.0, -50.0, 70.0)
    clip = bvhrender.loads(_chain(order, angles), positions="add")
    rot = _elementary(order[0], angles[0]) @ _elementary(order[1], angles[1]) @ _elementary(order[2], angles[2])
    root = np.array([11.0, 22.0, 33.0])  # OFFSET + channels
    knee = root + rot @ [0, -4, 0]
    end = knee + rot @ rot @ [0.5, 0, 2]
    np.testing.assert_allclose(clip.world_positions()[0], [root, knee, end], atol=1e-12)
    transforms = clip.world_transforms()[0]
    np.testing.assert_allclose(transforms[1, :3, :3], rot @ rot, atol=1e-12)
    np.testing.assert_allclose(transforms[2, :3, 3], end, atol=1e-12)


def test_position_channels_on_a_non_root_joint_and_two_roots():
    text = """HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 1 Zrotation
  JOINT b
  {
    OFFSET 1 0 0
    CHANNELS 4 Xposition Yposition Zposition Xrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
ROOT c
{
  OFFSET 5 5 5
  CHANNELS 0
}
MOTION
Frames: 2
Frame Time: 0.5
90 0 0 0 0
90 1 0 0 90
"""
    add = bvhrender.loads(text, positions="add").world_positions()
    # frame 0: a turns 90 about Z, so b's (1,0,0) goes to (0,1,0); b's end (0,1,0) to (-1,1,0).
    np.testing.assert_allclose(add[0], [[0, 0, 0], [0, 1, 0], [-1, 1, 0], [5, 5, 5]], atol=1e-12)
    # frame 1: b moves by (1,0,0) in a's frame -> (0,2,0); b turns 90 about X: its end (0,1,0)
    # becomes (0,0,1) in b, which a's turn leaves pointing along world Z.
    np.testing.assert_allclose(add[1], [[0, 0, 0], [0, 2, 0], [0, 2, 1], [5, 5, 5]], atol=1e-12)
    replace = bvhrender.loads(text, positions="replace").world_positions()
    np.testing.assert_allclose(replace[1, 1], [0, 1, 0], atol=1e-12)  # t = channels (1,0,0) alone
    clip = bvhrender.loads(text)
    assert clip.position_readings == {"b": "add"}  # p=(0,0,0) sits on zero, not on the OFFSET
    assert clip.parents.tolist() == [-1, 0, 1, -1]


def test_euler_round_trip_all_orders():
    rng = np.random.default_rng(1)
    angles = rng.uniform(-180, 180, (200, 3))
    angles[:, 1] = rng.uniform(-89.9, 89.9, 200)
    for order in ("".join(p) for p in itertools.permutations("XYZ")):
        back = matrix_to_euler(order, euler_to_matrix(order, angles))
        np.testing.assert_allclose(back, angles, atol=1e-9)
        locked = euler_to_matrix(order, [[20.0, 90.0, 35.0], [-10.0, -90.0, 5.0]])
        np.testing.assert_allclose(euler_to_matrix(order, matrix_to_euler(order, locked)), locked, atol=1e-12)
