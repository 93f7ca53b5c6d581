"""Joint arrays as motion-generation research writes them: positions, feature vectors, MDM
results files, skeleton presets, and the safety of reading pickles."""

from __future__ import annotations

import json
import pickle
import tracemalloc
import zipfile

import imageio.v3 as iio
import numpy as np
import pytest

import bvhrender
from bvhrender import readers, skeletons
from bvhrender.errors import InputError, OptionError
from bvhrender.features import decode as decode_features

from conftest import WALK, assert_one_line_error, decode, run_bvhrender
from motion_synth import encode_features, mdm_results, t2m_walk


@pytest.fixture
def walk_npy(tmp_path):
    path = tmp_path / "walk.npy"
    np.save(path, t2m_walk(30))
    return path


def test_a_t2m_array_is_a_clip_with_the_preset_skeleton(walk_npy):
    clip = bvhrender.load(walk_npy)
    assert isinstance(clip, bvhrender.JointClip) and isinstance(clip, bvhrender.Motion)
    assert clip.names[0] == "pelvis" and clip.names[15] == "head" and len(clip.names) == 22
    assert clip.parents.tolist() == [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
    assert clip.fps == 20 and "only preset with 22 joints" in clip.rig_reason
    assert clip.up_axis() == "y" and 1.4 < clip.figure_height() < 1.9  # metres, a person
    np.testing.assert_array_equal(clip.world_positions(), t2m_walk(30).astype(np.float64))


@pytest.mark.parametrize("layout", ["flat", "mdm", "npz"])
def test_every_layout_of_the_same_positions_reads_the_same(tmp_path, layout):
    walk = t2m_walk(30)
    path = tmp_path / f"walk.{'npz' if layout == 'npz' else 'npy'}"
    if layout == "flat":
        np.save(path, walk.reshape(30, -1))
    elif layout == "mdm":
        np.save(path, walk.transpose(1, 2, 0))  # (J, 3, F)
    else:
        np.savez(path, joints=walk, text=np.array(["not motion"]))
    np.testing.assert_array_equal(bvhrender.load(path).world_positions(), walk.astype(np.float64))


def test_npz_with_two_candidates_needs_a_key(tmp_path):
    path = tmp_path / "two.npz"
    np.savez(path, a=t2m_walk(10), b=t2m_walk(12))
    with pytest.raises(InputError, match=r"several arrays that could be motion.*a \(10, 22, 3\).*--key"):
        bvhrender.load(path)
    assert len(bvhrender.load(path, key="b")) == 12
    with pytest.raises(InputError, match=r"no array 'c'"):
        bvhrender.load(path, key="c")


def test_feature_vectors_decode_to_the_positions_they_encode(tmp_path):
    walk = t2m_walk(40).astype(np.float64)
    walk -= walk[:1, :1] * np.array([1.0, 0.0, 1.0])  # the decode starts the root at x = z = 0
    theta = np.linspace(0.0, 1.2, len(walk))  # a turning heading exercises the rotations
    feats = encode_features(walk, theta)
    assert feats.shape == (40, 263)
    np.testing.assert_allclose(decode_features(feats), walk, atol=1e-12)
    # normalised, as models emit them, and de-normalised by --mean/--std
    mean, std = feats.mean(axis=0), feats.std(axis=0) + 0.5
    np.save(tmp_path / "Mean.npy", mean)
    np.save(tmp_path / "Std.npy", std)
    np.save(tmp_path / "gen.npy", (feats - mean) / std)
    clip = bvhrender.load(tmp_path / "gen.npy", mean=str(tmp_path / "Mean.npy"), std=str(tmp_path / "Std.npy"))
    np.testing.assert_allclose(clip.world_positions(), walk, atol=1e-9)


def test_feature_vectors_still_normalised_are_said_to_look_so(tmp_path):
    """Without --mean/--std normalised vectors decode to nonsense: their foot contacts, 0 or 1 in
    the datasets, fall well outside that, and info and the render's summary say what to pass."""
    walk = t2m_walk(40).astype(np.float64)
    walk -= walk[:1, :1] * np.array([1.0, 0.0, 1.0])
    feats = encode_features(walk, np.zeros(len(walk)))
    feats[:, -4:] = (np.arange(len(walk))[:, None] // 10 + np.arange(4)) % 2  # steps: 0 or 1
    mean, std = feats.mean(axis=0), feats.std(axis=0) + 1e-3
    np.save(tmp_path / "raw.npy", feats)
    np.save(tmp_path / "gen.npy", (feats - mean) / std)
    np.save(tmp_path / "Mean.npy", mean)
    np.save(tmp_path / "Std.npy", std)
    assert bvhrender.load(tmp_path / "raw.npy").doubt is None
    doubt = bvhrender.load(tmp_path / "gen.npy").doubt
    assert doubt.startswith("its foot contacts (the last 4 values) span -1.00 to 1.00, not 0 to 1") and (
        doubt.endswith("pass --mean and --std (the dataset's Mean.npy and Std.npy)"))
    stats_given = dict(mean=str(tmp_path / "Mean.npy"), std=str(tmp_path / "Std.npy"))
    assert bvhrender.load(tmp_path / "gen.npy", **stats_given).doubt is None
    info = run_bvhrender("info", tmp_path / "gen.npy")
    assert info.returncode == 0 and f"warning:     {doubt}" in info.stdout
    stats = bvhrender.render(tmp_path / "gen.npy", tmp_path / "g.png", width=96, height=72, start=3)
    assert f"{tmp_path / 'gen.npy'}: {doubt}" in stats.notes


def test_an_array_with_every_joint_at_one_point_is_said_to_hold_no_figure(tmp_path):
    """A model's output of zeros renders (a dot, on a floor), with a warning in info and the summary."""
    np.save(tmp_path / "zeros.npy", np.zeros((6, 22, 3), np.float32))
    doubt = bvhrender.load(tmp_path / "zeros.npy").doubt
    assert doubt.startswith("every joint is at one point in every frame")
    assert bvhrender.from_joints(np.ones((6, 22, 3)) * 3.0).doubt == doubt  # anywhere, not only at zero
    assert bvhrender.from_joints(t2m_walk(6)).doubt is None
    info = run_bvhrender("info", tmp_path / "zeros.npy")
    assert info.returncode == 0 and f"warning:     {doubt}" in info.stdout
    stats = bvhrender.render(tmp_path / "zeros.npy", tmp_path / "z.png", width=96, height=72, start=3)
    assert f"{tmp_path / 'zeros.npy'}: {doubt}" in stats.notes and (tmp_path / "z.png").exists()


def test_kit_features_decode_with_the_kit_preset(tmp_path):
    rng = np.random.default_rng(1)
    feats = rng.normal(size=(12, 251)) * 0.01
    np.save(tmp_path / "kit.npy", feats)
    clip = bvhrender.load(tmp_path / "kit.npy")
    assert len(clip.names) == 21 and clip.fps == 12.5 and clip.names[0] == "root"


def test_mdm_results_give_every_sample_trimmed_and_captioned(tmp_path):
    np.save(tmp_path / "results.npy", mdm_results(samples=3, repetitions=2, frames=20))
    clips = bvhrender.load(tmp_path / "results.npy")
    assert isinstance(clips, bvhrender.Samples) and len(clips) == 6 and clips.columns == 3
    assert [len(c) for c in clips] == [20, 18, 16, 20, 18, 16]
    assert clips[4].caption == "a person walks forward, take 4" and clips[4].name == "results_04"
    one = bvhrender.load(tmp_path / "results.npy", sample=4)
    assert isinstance(one, bvhrender.JointClip) and len(one) == 18


def test_samples_are_counted_from_headers_as_load_would_give_them(tmp_path):
    """``count_samples`` (batch names every output before any render) agrees with ``load`` for
    each way of storing samples, without reading a plain array's data (a 26 MB stack costs its
    header), and says None for one motion, a chosen sample and a file that is not one."""
    data = mdm_results(samples=3, repetitions=2, frames=6)
    np.save(tmp_path / "results.npy", data)
    np.save(tmp_path / "stack.npy", np.zeros((50, 22, 3, 2000), np.float32))
    np.savez_compressed(tmp_path / "packed.npz", motion=data["motion"], lengths=data["lengths"])
    np.savez(tmp_path / "one.npz", x=t2m_walk(5))
    (tmp_path / "junk.npy").write_bytes(b"\x93NUMPY junk")
    read = bvhrender.ReadOptions()
    tracemalloc.start()
    counts = {p.name: readers.count_samples(p, read) for p in sorted(tmp_path.iterdir())}
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert counts == {"junk.npy": None, "one.npz": None, "packed.npz": 6, "results.npy": 6, "stack.npy": 50}
    assert peak < 2_000_000
    assert len(bvhrender.load(tmp_path / "packed.npz")) == 6
    assert readers.count_samples(tmp_path / "results.npy", read.replace(sample=1)) is None
    assert readers.count_samples(WALK, read) is None


def test_results_render_one_output_per_sample_beside_the_named_one(tmp_path):
    np.save(tmp_path / "results.npy", mdm_results(samples=2, repetitions=1, frames=6))
    result = run_bvhrender(tmp_path / "results.npy", "-o", tmp_path / "out.mp4", "--size", "64x48")
    assert result.returncode == 0, result.stderr
    assert "out_00.mp4" in result.stderr and "out_01.mp4" in result.stderr
    assert result.stderr.count("camera:") == 1 and " 2 outputs (auto:" in result.stderr  # one count, not a note each
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out_00.mp4", "out_01.mp4", "results.npy"]
    assert [len(decode(tmp_path / f"out_0{i}.mp4")[1]) for i in (0, 1)] == [6, 4]


def test_results_to_a_png_pattern_with_no_folder_number_each_samples_frames(tmp_path, monkeypatch):
    """``frame_%03d.png`` gives ``frame_00_000.png`` ... (one separator, not ``frame__00_``)."""
    monkeypatch.chdir(tmp_path)
    np.save("results.npy", mdm_results(samples=2, repetitions=1, frames=6))
    stats = bvhrender.render("results.npy", "frame_%03d.png", width=64, height=48, end=1)
    assert stats.outputs == ("frame_00_%03d.png", "frame_01_%03d.png")
    assert sorted(p.name for p in tmp_path.glob("frame*")) == ["frame_00_000.png", "frame_01_000.png"]


def test_results_in_a_grid_are_rows_of_repetitions(tmp_path):
    """Four samples of two repetitions: 4x2 (not about square, 3x3) through every way in."""
    path = tmp_path / "results.npy"
    np.save(path, mdm_results(samples=4, repetitions=2, frames=6))
    ports = [v.viewport for v in bvhrender.prepare(str(path), layout="grid", width=400, height=200).views]
    assert ports == [(x, y, 100, 100) for y in (0, 100) for x in (0, 100, 200, 300)]
    assert [v.viewport for v in bvhrender.prepare(bvhrender.load(path), layout="grid").views] == [
        v.viewport for v in bvhrender.prepare(str(path), layout="grid").views]
    image = next(bvhrender.frames(str(path), layout="grid", width=96, height=64))
    stats = bvhrender.render(str(path), tmp_path / "grid.mp4", layout="grid", width=96, height=64)
    assert stats.outputs == (str(tmp_path / "grid.mp4"),) and len(decode(tmp_path / "grid.mp4")[1]) == 6
    bvhrender.render(str(path), tmp_path / "first.png", layout="grid", width=96, height=64, start=0)
    assert (iio.imread(tmp_path / "first.png")[..., :3] == image).all()


def test_a_grids_empty_places_are_the_background(tmp_path):
    """Five samples in a 3x2 grid: the sixth place is the background colour, not black."""
    np.save(tmp_path / "results.npy", mdm_results(samples=5, repetitions=1, frames=8))
    image = next(bvhrender.frames(str(tmp_path / "results.npy"), layout="grid", width=96, height=64,
                                  columns=3, background="#336699"))
    assert (image[56:, 80:] == (0x33, 0x66, 0x99)).all()  # (above it the fifth caption may reach)


def test_a_pickle_that_would_run_code_is_refused_and_runs_nothing(tmp_path):
    victim = tmp_path / "pwned.txt"

    class Payload:
        def __reduce__(self):
            return (open, (str(victim), "w"))

    path = tmp_path / "results.npy"
    np.save(path, np.array({"motion": Payload()}, dtype=object), allow_pickle=True)
    with pytest.raises(InputError, match=r"refused to unpickle (builtins|io)\.open"):
        bvhrender.load(path)
    result = run_bvhrender(path, "-o", tmp_path / "out.mp4")
    assert_one_line_error(result, str(path), "refused to unpickle")
    assert not victim.exists() and not (tmp_path / "out.mp4").exists()


def test_pytorch_pickle_and_fbx_files_are_refused_unread_with_what_to_give_instead(tmp_path):
    """A .pt (a zip holding a pickle, which NumPy would open as an archive) or a .pkl is refused
    by its name before a byte is read: nothing in it runs, and the line says what to save."""
    victim = tmp_path / "pwned.txt"

    class Payload:
        def __reduce__(self):
            return (open, (str(victim), "w"))

    with zipfile.ZipFile(tmp_path / "motion.pt", "w") as archive:
        archive.writestr("archive/data.pkl", pickle.dumps(Payload()))
    (tmp_path / "motion.pkl").write_bytes(pickle.dumps(Payload()))
    (tmp_path / "take.fbx").write_bytes(b"Kaydara FBX Binary  \x00")
    advice = {"motion.pt": "a PyTorch file (reading one can run code); bvhrender reads .bvh, .npy and .npz: "
                           "save the tensor with np.save(path, tensor.cpu().numpy())",
              "motion.pkl": "a pickle (reading one can run code); bvhrender reads .bvh, .npy and .npz: save the "
                            "arrays with np.save or np.savez",
              "take.fbx": "FBX; bvhrender reads .bvh, .npy and .npz: export the animation as BVH"}
    for name, says in advice.items():
        with pytest.raises(InputError) as info:
            bvhrender.load(tmp_path / name)
        assert str(info.value).startswith(f"{tmp_path / name}: {says}")
    result = run_bvhrender(tmp_path / "motion.pt", "-o", tmp_path / "out.mp4")
    assert_one_line_error(result, str(tmp_path / "motion.pt"), "PyTorch")
    assert not victim.exists() and not (tmp_path / "out.mp4").exists()


def test_plain_data_pickles_of_every_protocol_are_read(tmp_path):
    data = mdm_results(samples=1, repetitions=1, frames=5)
    for protocol in (2, 3, 4, 5):
        path = tmp_path / f"p{protocol}.npy"
        array = np.array(data, dtype=object)
        with open(path, "wb") as f:  # what np.save writes, at each protocol
            np.lib.format.write_array_header_1_0(f, np.lib.format.header_data_from_array_1_0(array))
            pickle.dump(array, f, protocol=protocol)
        assert len(bvhrender.load(path)[0]) == 5, protocol
    assert pickle.HIGHEST_PROTOCOL >= 5


@pytest.mark.parametrize("array, message", [
    (np.zeros((10, 5)), r"shape \(10, 5\): expected joint positions"),
    (np.zeros((0, 22, 3)), r"shape \(0, 22, 3\): no frames"),
    (np.zeros((10, 23, 3)), r"no skeleton preset has 23 joints \(presets: t2m \(22 joints\).*\); pass a rig.json "
                            r"with .* \(--skeleton, or skeleton= from Python\)$"),
    (np.array(["a", "b"]), r"holds dtype <U1, not numbers"),
])
def test_bad_arrays_name_the_file_and_shape(tmp_path, array, message):
    path = tmp_path / "bad.npy"
    np.save(path, array)
    with pytest.raises(InputError, match=message) as info:
        bvhrender.load(path)
    assert str(info.value).startswith(str(path))


def test_nan_frames_are_listed(tmp_path):
    walk = t2m_walk(10)
    walk[[3, 7], 4] = np.nan
    np.save(tmp_path / "nan.npy", walk)
    result = run_bvhrender(tmp_path / "nan.npy", "-o", tmp_path / "out.mp4")
    assert_one_line_error(result, "nan.npy", "NaN or infinite values in 2 frames (3, 7)")
    assert not (tmp_path / "out.mp4").exists()


def test_skeleton_flag_presets_and_rig_files(tmp_path, walk_npy):
    result = run_bvhrender(walk_npy, "-o", tmp_path / "o.mp4", "--skeleton", "kit")
    assert_one_line_error(result, "walk.npy", "has 22 joints but the skeleton 'kit' has 21")
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"names": [f"j{i}" for i in range(22)], "parents": [-1] + list(range(21)), "fps": 60}))
    clip = bvhrender.load(walk_npy, skeleton=str(rig))
    assert clip.names[3] == "j3" and clip.parents[5] == 4 and clip.fps == 60
    assert clip.fps_reason == "the rate rig.json gives"  # a rig file is no dataset
    rig.write_text(json.dumps({"names": ["a", "b"], "parents": [-1, 1]}))
    with pytest.raises(InputError, match=r"rig.json: joint 1 \('b'\) has parent 1"):
        skeletons.named(str(rig))
    with pytest.raises(OptionError, match=r"unknown skeleton 'smp'"):
        bvhrender.load(walk_npy, skeleton="smp")
    with pytest.raises(OptionError, match="a preset's name or a rig.json path, got dict"):
        bvhrender.from_joints(np.load(walk_npy), skeleton={"names": ["a"], "parents": [-1]})
    assert bvhrender.load(walk_npy, skeleton="humanml3d", input_fps=30).fps == 30


@pytest.mark.parametrize("content", ["[" * 100_000, None], ids=["nested", "endless"])
def test_a_rig_file_that_is_no_rig_is_one_line_naming_it(tmp_path, walk_npy, content):
    """Nested past Python's recursion limit, or /dev/zero: never read whole."""
    rig = "/dev/zero" if content is None else tmp_path / "rig.json"
    if content is not None:
        rig.write_text(content)
    result = run_bvhrender(walk_npy, "-o", tmp_path / "o.mp4", "--skeleton", rig)
    assert_one_line_error(result, f"{rig}: not a")
    assert not (tmp_path / "o.mp4").exists()


def test_usage_errors_come_before_any_work(tmp_path, walk_npy):
    result = run_bvhrender(walk_npy, "-o", tmp_path / "o.mp4", "--mean", tmp_path / "m.npy")
    assert_one_line_error(result, "--std", status=2)
    result = run_bvhrender(walk_npy, "-o", tmp_path / "o.mp4", "--input-fps", "0")
    assert_one_line_error(result, "--input-fps", status=2)


def test_info_says_which_skeleton_and_rate_and_why(cli, walk_npy):
    result = cli("info", walk_npy)
    assert result.exit_code == 0, result.stderr
    assert "skeleton:    t2m: the only preset with 22 joints" in result.stdout
    assert "20 fps (t2m's dataset rate" in result.stdout and "metres" in result.stdout
    doc = json.loads(cli("info", walk_npy, "--json").stdout)
    assert doc["kind"] == "joints" and doc["joints"] == 22 and doc["skeleton"].startswith("t2m")
    assert doc["sample"] is None and "(sample" not in result.stdout
    results = walk_npy.parent / "results.npy"
    np.save(results, mdm_results(samples=2, repetitions=1, frames=6))
    text = cli("info", results).stdout  # a block per sample, each saying which
    assert f"file:        {results} (sample 00)" in text and f"file:        {results} (sample 01)" in text


def test_from_joints_wraps_an_array_without_touching_it():
    walk = t2m_walk(8)
    clip = bvhrender.from_joints(walk, fps=25)
    assert clip.fps == 25 and walk.flags.writeable
    assert len(clip[2:6]) == 4 and clip[2:6].fps == 25 and clip[20:].bounds().shape == (2, 3)  # slices, empty too
    frames = list(bvhrender.frames(clip, width=64, height=48))
    assert len(frames) == 8 and frames[0].shape == (48, 64, 3)
    assert bvhrender.from_joints(walk[:, :17], skeleton="h36m").names[10] == "head"


def test_the_array_path_draws_what_the_bvh_path_draws(tmp_path):
    """The same motion as a BVH and as its joint positions on the same tree: the same scene."""
    clip = bvhrender.load(WALK)
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"names": list(clip.names), "parents": clip.parents.tolist()}))
    joints = bvhrender.from_joints(clip.world_positions(), skeleton=str(rig), fps=clip.fps)
    a = bvhrender.prepare(clip, width=64, height=48)
    b = bvhrender.prepare(joints, width=64, height=48)
    np.testing.assert_allclose(b.positions(0, [0, 5, 50]), a.positions(0, [0, 5, 50]), atol=1e-9)
    assert b.fps == a.fps and b.length == a.length and b.up == a.up


def test_plot_3d_motion_is_a_drop_in(tmp_path):
    """The research code's call, unchanged: chains, (F, J, 3) joints, a title, fps; figsize in
    inches at 100 dpi."""
    from bvhrender.skeletons import T2M_CHAINS

    out = tmp_path / "sample.mp4"
    walk = t2m_walk(12)
    stats = bvhrender.plot_3d_motion(str(out), T2M_CHAINS, walk, "a person walks forward", dataset="humanml",
                                     figsize=(1.6, 1.2), fps=20)
    meta, frames = decode(out)
    assert stats.frames == 12 and len(frames) == 12 and meta["size"] == (160, 120) and meta["fps"] == 20
    # the figure is drawn, and the title is written across the top
    plain = bvhrender.plot_3d_motion(str(tmp_path / "plain.mp4"), T2M_CHAINS, walk, "", figsize=(1.6, 1.2), fps=20)
    assert plain.frames == 12
    _, untitled = decode(tmp_path / "plain.mp4")
    top = slice(0, 12)
    assert np.abs(frames[0][top].astype(int) - untitled[0][top].astype(int)).max() > 100
    # gt_frames in a second colour, the others as they were
    bvhrender.plot_3d_motion(str(tmp_path / "gt.mp4"), T2M_CHAINS, walk, "", figsize=(1.6, 1.2), fps=20,
                             gt_frames=[0, 1])
    _, gt = decode(tmp_path / "gt.mp4")
    changed = [int((np.abs(gt[k].astype(int) - untitled[k].astype(int)).max(axis=2) > 40).sum()) for k in (0, 6)]
    assert changed[0] > 20 and changed[1] < 3, changed  # (the encoder's own noise aside)
    # any tree, not only the presets': joints named by number
    bvhrender.plot_3d_motion(str(tmp_path / "arm.gif"), [[0, 1, 2, 3]], walk[:, [0, 3, 6, 9]], "arm", fps=10)
    assert (tmp_path / "arm.gif").stat().st_size > 0


def test_plot_3d_motion_takes_mld_and_motionlcms_argument_order(tmp_path):
    """MLD and MotionLCM call (save_path, joints, title, figsize, fps, radius, kinematic_tree=):
    the same video as the MDM order with dataset="humanml"."""
    from bvhrender.compat import plot_3d_motion_mld
    from bvhrender.skeletons import T2M_CHAINS

    walk, size = t2m_walk(8), dict(figsize=(1.6, 1.2), fps=20)
    stats = plot_3d_motion_mld(str(tmp_path / "mld.mp4"), walk, "a person walks", (1.6, 1.2), 20, 3)
    bvhrender.plot_3d_motion(str(tmp_path / "mdm.mp4"), T2M_CHAINS, walk, "a person walks", dataset="humanml", **size)
    assert stats.frames == 8
    np.testing.assert_array_equal(np.stack(decode(tmp_path / "mld.mp4")[1]), np.stack(decode(tmp_path / "mdm.mp4")[1]))
    plot_3d_motion_mld(str(tmp_path / "arm.mp4"), walk[:, [0, 3, 6, 9]], "arm", kinematic_tree=[[0, 1, 2, 3]], **size)
    assert (tmp_path / "arm.mp4").stat().st_size > 0


def test_a_control_hint_is_drawn_as_target_markers(tmp_path):
    """OmniControl's and MotionLCM's ``hint`` (F, J, 3), zero where a joint is not controlled:
    every controlled point is a fixed magenta marker on every frame, in either argument order;
    an all-zero hint draws none; a hint that holds no points is refused and nothing written."""
    from bvhrender import overlays
    from bvhrender.compat import plot_3d_motion_mld
    from bvhrender.skeletons import T2M_CHAINS

    walk, size = t2m_walk(8), dict(figsize=(3, 3), fps=20)
    hint = np.zeros_like(walk)
    hint[[0, 7], 0] = walk[[0, 7], 0] + [0.6, 0.0, 0.0]  # the pelvis controlled at two frames, clear of the body
    target = np.array(overlays.TARGET) * 255

    def magenta(path):
        frames = np.stack(decode(path)[1]).astype(int)
        return (np.abs(frames - target).max(axis=3) < 60).sum(axis=(1, 2))

    plot_3d_motion_mld(str(tmp_path / "lcm.mp4"), walk, "", hint=hint, **size)
    bvhrender.plot_3d_motion(str(tmp_path / "omni.mp4"), T2M_CHAINS, walk, "", dataset="humanml", hint=hint, **size)
    plot_3d_motion_mld(str(tmp_path / "none.mp4"), walk, "", hint=np.zeros_like(walk), **size)
    assert (magenta(tmp_path / "lcm.mp4") > 10).all() and (magenta(tmp_path / "omni.mp4") > 10).all()
    assert not magenta(tmp_path / "none.mp4").any()
    with pytest.raises(OptionError, match=r"hint: expected control points \(\.\.\., 3\), got shape \(8, 22\)"):
        plot_3d_motion_mld(str(tmp_path / "bad.mp4"), walk, "", hint=hint[..., 0], **size)
    with pytest.raises(OptionError, match=r"hint: expected control points \(\.\.\., 3\) of numbers"):
        plot_3d_motion_mld(str(tmp_path / "bad.mp4"), walk, "", hint=[[0.0, 0.0, 0.0], [1.0, 2.0]], **size)
    assert not (tmp_path / "bad.mp4").exists()


def test_plot_3d_motion_knows_a_presets_tree_from_any_chains_that_make_it(tmp_path):
    """action2motion's humanact12 chains (SMPL's 24 joints, hands included) and the t2m chains
    listed in another order are those presets: joint names, so sides are tinted apart; a tree
    of no preset is joints named by number."""
    from bvhrender.compat import _rig

    humanact12 = [[0, 1, 4, 7, 10], [0, 2, 5, 8, 11], [0, 3, 6, 9, 12, 15], [9, 13, 16, 18, 20, 22],
                  [9, 14, 17, 19, 21, 23]]
    assert _rig(humanact12, 24) is skeletons.PRESETS["smpl"]
    assert _rig(skeletons.T2M_CHAINS[::-1], 22) is skeletons.PRESETS["t2m"]
    assert _rig(skeletons.T2M_CHAINS, 24) is skeletons.PRESETS["smpl"]  # MDM's humanact12 call: hands undrawn
    assert _rig([[0, 1, 2, 3]], 4).names == ("joint0", "joint1", "joint2", "joint3")
    assert _rig([[0, 2, 5, 8]], 22).names[0] == "joint0"  # a few bones of one: too little to tell by
    # drawn so: one side in the orange's cooler tint (a lone orange has no bright pixel bluer than red)
    smpl = np.concatenate([t2m_walk(4), t2m_walk(4)[:, 20:22] + np.float32([0.0, 0.0, 0.08])], axis=1)
    bvhrender.plot_3d_motion(str(tmp_path / "a2m.mp4"), humanact12, -smpl, "", dataset="humanact12",
                             figsize=(1.6, 1.2), fps=20)
    frame = decode(tmp_path / "a2m.mp4")[1][0].astype(int)
    assert ((frame[..., 2] > frame[..., 0]) & (frame.max(axis=2) > 90)).sum() > 20


def test_plot_3d_motion_takes_a_title_per_frame(tmp_path):
    """MDM's list of titles, one per frame (its text changing partway), each on its own frame
    and wrapped as one title is; a list of the wrong length is refused, nothing written."""
    from bvhrender.skeletons import T2M_CHAINS

    walk, size = t2m_walk(12), dict(figsize=(1.6, 1.2), fps=20)
    first, then = "a person walks", "then stops and waves with both hands"
    bvhrender.plot_3d_motion(str(tmp_path / "both.mp4"), T2M_CHAINS, walk, [first] * 5 + [then] * 7, **size)
    for text in (first, then):
        bvhrender.plot_3d_motion(str(tmp_path / f"{len(text)}.mp4"), T2M_CHAINS, walk, text, **size)
    _, both = decode(tmp_path / "both.mp4")
    _, ones = decode(tmp_path / f"{len(first)}.mp4")
    _, thens = decode(tmp_path / f"{len(then)}.mp4")
    top = slice(0, 20)  # the two lines ``then`` wraps to
    far = lambda a, b: int(np.abs(a[top].astype(int) - b[top].astype(int)).max())  # noqa: E731
    for k in (0, 4, 5, 11):
        own, other = (ones, thens) if k < 5 else (thens, ones)
        assert far(both[k], own[k]) < 40 < 100 < far(both[k], other[k]), k  # (the encoder's own noise aside)
    out = tmp_path / "short.mp4"
    with pytest.raises(OptionError, match="^title: 4 titles for the 12 frames of .*: give one per frame$"):
        bvhrender.plot_3d_motion(str(out), T2M_CHAINS, walk, [first] * 4, **size)
    assert not out.exists()


def figure_rows(frame: np.ndarray) -> tuple[int, int]:
    """The first and last rows the figure's orange covers."""
    orange = (frame[..., 0].astype(int) - frame[..., 2].astype(int)) > 60
    rows = np.flatnonzero(orange.any(axis=1))
    return int(rows[0]), int(rows[-1])


@pytest.mark.parametrize("dataset, scale", [("kit", 1000.0), ("humanact12", -1.0)])
def test_plot_3d_motion_frames_every_dataset_as_humanml(tmp_path, dataset, scale):
    """The original's own scales before ``radius``: a KIT body in millimetres at the default
    radius (0.003 x 1.6 m is taller than its axes, which it draws past) shows whole, as tall
    as the same motion in metres with ``humanml``; humanact12's, stored upside down, too."""
    from bvhrender.skeletons import T2M_CHAINS

    walk = t2m_walk(4)
    heights = {}
    for name, data in (("humanml", walk), (dataset, walk * scale)):
        bvhrender.plot_3d_motion(str(tmp_path / f"{name}.mp4"), T2M_CHAINS, data, "", dataset=name, fps=20)
        frame = decode(tmp_path / f"{name}.mp4")[1][0]
        top, bottom = figure_rows(frame)
        assert top > 0 and bottom < frame.shape[0] - 1, (name, top, bottom)  # nothing cut at an edge
        heights[name] = (bottom - top) / frame.shape[0]
    assert 0.5 < heights["humanml"] < 0.8 and abs(heights[dataset] - heights["humanml"]) < 0.05, heights


def test_check_and_sheet_take_arrays(tmp_path, walk_npy):
    golden = tmp_path / "golden"
    assert run_bvhrender("check", walk_npy, "--golden", golden, "--update", "--size", "64x48").returncode == 0
    assert sorted(p.name for p in golden.iterdir())[-1] == "options.json"
    result = run_bvhrender("check", walk_npy, "--golden", golden)
    assert result.returncode == 0 and "1 of 1 clips passed" in result.stderr
    np.save(tmp_path / "results.npy", mdm_results(samples=2, repetitions=1, frames=6))
    result = run_bvhrender("sheet", tmp_path / "results.npy", "-o", tmp_path / "s.png")
    assert_one_line_error(result, "results.npy: holds 2 samples: choose one with --sample N (0 to 1)")
    result = run_bvhrender("sheet", tmp_path / "results.npy", "-o", tmp_path / "s.png", "--sample", "1",
                           "--size", "64x48", "--frames", "2")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "s.png").is_file()


@pytest.mark.parametrize("name, data, message", [
    ("trunc.npy", None, "not a readable .npy array"),
    ("bad.npz", b"PK\x03\x04" + bytes(50), "not a readable .npz archive"),
    ("deep.npy", b"\x80\x03]" + b"(]" * 100_000 + b".", "holds list, not numbers"),
])
def test_malformed_numpy_files_are_one_line_errors(tmp_path, name, data, message):
    path = tmp_path / name
    if data is None:  # a real results file cut short inside its pickle
        np.save(path, mdm_results(samples=1, repetitions=1, frames=4))
        path.write_bytes(path.read_bytes()[:300])
    elif name.endswith(".npy"):  # an object array's header, then a deeply nested pickle
        header = np.lib.format.header_data_from_array_1_0(np.array(None, dtype=object))
        with open(path, "wb") as f:
            np.lib.format.write_array_header_1_0(f, header)
            f.write(data)
    else:
        path.write_bytes(data)
    assert_one_line_error(run_bvhrender("info", path), f"{path}: {message}")


@pytest.mark.parametrize("name, array, message", [
    ("far.npy", lambda: t2m_walk(30).astype(np.float64) * 1e300,
     "shape (30, 22, 3): 1.7e+300 is out of range (joint arrays' values must be within ±1e15)"),
    ("huge.npy", lambda: t2m_walk(30).astype(np.float64) * 1e10,
     "shape (30, 22, 3): the joints span 1.755e+10 units (joint positions may span at most 1e9)"),
    ("inf.npy", lambda: np.full((10, 263), np.inf, np.float32),
     "shape (10, 263): NaN or infinite values in 10 frames (0, 1, 2, 3, 4, ...)"),
])
def test_numbers_too_large_to_draw_are_one_line_errors_without_warnings(tmp_path, name, array, message):
    """Overflow is said of the file, in one line: no NumPy warning before it, no internal error."""
    path = tmp_path / name
    np.save(path, array())
    assert_one_line_error(run_bvhrender("info", path), f"{path}: {message}")


def test_a_motion_far_from_the_origin_is_drawn_as_at_it(tmp_path):
    walk = t2m_walk(6).astype(np.float64)
    np.save(tmp_path / "near.npy", walk)
    np.save(tmp_path / "far.npy", walk + 1e12)
    near, far = (next(bvhrender.frames(str(tmp_path / n), width=64, height=48)) for n in ("near.npy", "far.npy"))
    assert np.abs(near.astype(int) - far.astype(int)).max() < 40


def test_feature_vectors_are_checked_as_the_file_holds_them(tmp_path):
    feats = np.zeros((101, 263))
    feats[5, 7] = np.nan
    np.save(tmp_path / "gen.npy", feats)
    np.save(tmp_path / "empty.npy", np.zeros((0, 263)))
    with pytest.raises(InputError, match=r"gen\.npy: shape \(101, 263\): NaN or infinite values in 1 frame \(5\)$"):
        bvhrender.load(tmp_path / "gen.npy")
    with pytest.raises(InputError, match=r"empty\.npy: shape \(0, 263\): no frames$"):
        bvhrender.load(tmp_path / "empty.npy")


def test_a_bad_sample_of_a_results_file_is_named(tmp_path):
    data = mdm_results(samples=3, repetitions=2, frames=40)
    data["motion"][3, 5, 1, 10] = np.nan
    np.save(tmp_path / "res.npy", data)
    result = run_bvhrender("info", tmp_path / "res.npy")
    assert_one_line_error(result, "res.npy: sample 3: shape (40, 22, 3): NaN or infinite values in 1 frame (10)")
    np.save(tmp_path / "none.npy", {**data, "motion": data["motion"][..., :0]})
    with pytest.raises(InputError, match=r"'motion' has shape \(6, 22, 3, 0\): the file holds no frames$"):
        bvhrender.load(tmp_path / "none.npy")


@pytest.mark.parametrize("lengths, expected", [
    (np.array([40, 38]), [30, 30]),  # longer than the frames stored: cut to them, as MDM's slice cuts
    (np.float32([28, 26]), [28, 26]),  # whole-valued floats, as some forks save them
    (np.float32([28, 26.5]), r"lengths must be whole numbers from 1 up, got \[28.0, 26.5\]"),
    (np.array([0, 3]), r"lengths must be whole numbers from 1 up, got \[0, 3\]"),
    (np.array([np.inf, np.nan]), r"lengths must be whole numbers from 1 up, got \[inf, nan\]"),
])
def test_results_lengths_are_cut_to_the_frames_stored(tmp_path, lengths, expected):
    np.save(tmp_path / "res.npy", {**mdm_results(samples=1, repetitions=2, frames=30), "lengths": lengths})
    if isinstance(expected, str):
        with pytest.raises(InputError, match=expected):
            bvhrender.load(tmp_path / "res.npy")
    else:
        assert [len(c) for c in bvhrender.load(tmp_path / "res.npy")] == expected


def test_a_batch_of_joint_arrays_is_its_samples(tmp_path):
    """T2M-GPT's ``pred_xyz`` (1, F, 22, 3) is that one clip; a batch (N, F, J, 3) is N samples,
    counted from the header as ``load`` gives them; MDM's (N, J, 3, F) stays as it was."""
    walk = t2m_walk(12)
    np.save(tmp_path / "pred_xyz.npy", walk[None])
    np.save(tmp_path / "batch.npy", np.stack([walk, walk[::-1], walk]))
    np.save(tmp_path / "wide.npy", np.zeros((1, 12, 22, 5)))
    one = bvhrender.load(tmp_path / "pred_xyz.npy")
    assert isinstance(one, bvhrender.JointClip)
    np.testing.assert_array_equal(one.world_positions(), walk.astype(np.float64))
    batch = bvhrender.load(tmp_path / "batch.npy")
    assert isinstance(batch, bvhrender.Samples) and len(batch) == 3 and batch[1].name == "batch_01"
    np.testing.assert_array_equal(batch[1].world_positions(), walk[::-1].astype(np.float64))
    np.save(tmp_path / "person.npy", walk[:, None])  # (F, 1, J, 3): a pose estimator's one person
    person = bvhrender.load(tmp_path / "person.npy")
    assert isinstance(person, bvhrender.JointClip) and len(person) == 12
    np.testing.assert_array_equal(person.world_positions(), walk.astype(np.float64))
    read = bvhrender.ReadOptions()
    assert [readers.count_samples(tmp_path / n, read) for n in ("pred_xyz.npy", "batch.npy", "person.npy")] == [
        None, 3, None]
    mdm = bvhrender.load(tmp_path / "batch.npy", sample=1)
    np.save(tmp_path / "mdm.npy", np.stack([walk, walk[::-1]]).transpose(0, 2, 3, 1))
    np.testing.assert_array_equal(bvhrender.load(tmp_path / "mdm.npy")[1].world_positions(), mdm.world_positions())
    with pytest.raises(InputError, match=r"wide\.npy: shape \(1, 12, 22, 5\): expected joint positions") as info:
        bvhrender.load(tmp_path / "wide.npy")
    assert "'motion'" not in str(info.value)


def test_a_batch_of_feature_vectors_is_its_samples(tmp_path):
    """A model's decoder output saved whole, (1, F, 263) normalised, is that clip de-normalised
    by --mean/--std; (N, F, 263) is N samples, each decoded, counted from the header; a bad one
    is named; MDM's (J, 3, 263) stays positions."""
    walk = t2m_walk(12).astype(np.float64)
    walk -= walk[:1, :1] * np.array([1.0, 0.0, 1.0])  # the decode starts the root at x = z = 0
    feats = encode_features(walk, np.linspace(0.0, 0.6, len(walk)))
    mean, std = feats.mean(axis=0), feats.std(axis=0) + 0.5
    np.save(tmp_path / "Mean.npy", mean)
    np.save(tmp_path / "Std.npy", std)
    np.save(tmp_path / "pred_motions.npy", ((feats - mean) / std)[None].astype(np.float32))
    stats = dict(mean=str(tmp_path / "Mean.npy"), std=str(tmp_path / "Std.npy"))
    one = bvhrender.load(tmp_path / "pred_motions.npy", **stats)
    assert isinstance(one, bvhrender.JointClip)
    np.testing.assert_allclose(one.world_positions(), walk, atol=1e-4)
    np.save(tmp_path / "feats.npy", np.stack([feats, feats, feats]))
    batch = bvhrender.load(tmp_path / "feats.npy")
    assert isinstance(batch, bvhrender.Samples) and len(batch) == 3 and batch[2].name == "feats_02"
    np.testing.assert_allclose(batch[2].world_positions(), walk, atol=1e-9)
    assert readers.count_samples(tmp_path / "feats.npy", bvhrender.ReadOptions()) == 3
    np.save(tmp_path / "bad.npy", np.stack([feats, feats * np.nan]))
    with pytest.raises(InputError, match=r"bad\.npy: sample 1: shape \(12, 263\): NaN or infinite values"):
        bvhrender.load(tmp_path / "bad.npy")
    np.save(tmp_path / "mdm.npy", np.zeros((22, 3, 263)))
    assert len(bvhrender.load(tmp_path / "mdm.npy")) == 263


def test_a_single_string_of_text_is_one_samples_prompt(tmp_path):
    data = mdm_results(samples=1, repetitions=1, frames=6)
    np.save(tmp_path / "one.npy", {**data, "text": "a person jumps"})
    assert bvhrender.load(tmp_path / "one.npy")[0].caption == "a person jumps"
    np.savez(tmp_path / "one.npz", motion=data["motion"], text=np.array("a person jumps"))
    assert bvhrender.load(tmp_path / "one.npz")[0].caption == "a person jumps"
    np.save(tmp_path / "six.npy", {**mdm_results(samples=3, repetitions=2, frames=6), "text": "a person jumps"})
    with pytest.raises(InputError, match=r"six\.npy: 'text' is one string for 6 samples: expected a list of 6"):
        bvhrender.load(tmp_path / "six.npy")


def test_prompts_saved_as_bytes_are_their_text(tmp_path):
    """np.array(texts, dtype="S") holds UTF-8 bytes: the captions are their text, not dropped."""
    data = mdm_results(samples=2, repetitions=1, frames=6)
    prompts = ["a person walks", "une personne s’assoit"]
    np.savez(tmp_path / "r.npz", motion=data["motion"], text=np.array([p.encode() for p in prompts], dtype="S"))
    assert [c.caption for c in bvhrender.load(tmp_path / "r.npz")] == prompts
    np.savez(tmp_path / "one.npz", motion=data["motion"][:1], text=np.array(b"a person jumps"))
    assert bvhrender.load(tmp_path / "one.npz")[0].caption == "a person jumps"


def test_a_key_reads_only_its_member_of_an_archive_with_a_refused_pickle(tmp_path):
    """The other members are not unpickled at all: a pickle that would run code runs nothing,
    and is still refused when no key passes it by."""
    victim = tmp_path / "pwned.txt"

    class Payload:
        def __reduce__(self):
            return (open, (str(victim), "w"))

    path = tmp_path / "eval.npz"
    np.savez(path, pred_xyz=t2m_walk(8)[None], meta=np.array([Payload()], dtype=object), allow_pickle=True)
    clip = bvhrender.load(path, key="pred_xyz")
    assert isinstance(clip, bvhrender.JointClip) and len(clip) == 8
    assert readers.count_samples(path, bvhrender.ReadOptions(key="pred_xyz")) is None
    with pytest.raises(InputError, match=r"has no array 'motion' \(it holds pred_xyz \(1, 8, 22, 3\), meta \(1,\)\)"):
        bvhrender.load(path, key="motion")
    with pytest.raises(InputError, match=r"eval\.npz\[meta\]: refused to unpickle"):
        bvhrender.load(path)
    with pytest.raises(InputError, match=r"refused to unpickle"):
        bvhrender.load(path, key="meta")
    assert not victim.exists()


def test_from_joints_takes_the_layouts_a_file_does_and_names_the_array_in_errors():
    walk = t2m_walk(8)
    for layout in (walk.reshape(8, -1), walk.transpose(1, 2, 0), walk[None], walk.transpose(1, 2, 0)[None]):
        np.testing.assert_array_equal(bvhrender.from_joints(layout).world_positions(), walk.astype(np.float64))
    with pytest.raises(InputError, match=r"^<array>: shape \(8, 5\): expected joint positions \(frames, joints, 3\), "
                                         r"\(frames, joints\*3\) or MDM's \(joints, 3, frames\)$"):
        bvhrender.from_joints(np.zeros((8, 5)))
    walk[2, 3] = np.nan
    with pytest.raises(InputError, match=r"^<array>: shape \(8, 22, 3\): NaN or infinite values in 1 frame \(2\)$"):
        bvhrender.from_joints(walk)
    assert bvhrender.from_joints(t2m_walk(8)).name == "clip"
