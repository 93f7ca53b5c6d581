"""What ``bvhrender info`` reports about a clip, as a plain dict and as text."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from .clip import Clip
from .joints import JointClip
from .motion import Motion
from .options import RenderOptions

# Figure heights that a standing person has in each unit; the first match names the guess.
_UNIT_GUESSES = (
    (0.5, 3.0, "metres"),
    (3.0, 30.0, "decimetres, or the CMU converters' units"),
    (30.0, 100.0, "inches"),
    (100.0, 300.0, "centimetres"),
    (300.0, 3000.0, "millimetres"),
)


def guess_units(height: float) -> str:
    """The unit in which a human of ``height`` would be a plausible size."""
    for low, high, name in _UNIT_GUESSES:
        if low <= height < high:
            return name
    return "unknown"


def describe(clip: Motion) -> dict[str, Any]:
    """Everything ``info`` prints, JSON-ready."""
    sk = clip.skeleton
    joints = [i for i in range(len(sk)) if not sk.is_end_site[i]]
    lo, hi = clip.bounds()
    height = clip.figure_height()
    out: dict[str, Any] = {
        "file": clip.source,
        "kind": "bvh" if isinstance(clip, Clip) else "joints",
        "joints": len(joints),
        "end_sites": int(sk.is_end_site.sum()),
        "roots": [sk.names[r] for r in sk.roots],
    }
    if isinstance(clip, Clip):
        orders = Counter("".join(c[0] for c in sk.channels[j] if c.endswith("rotation")) or "-" for j in joints)
        out.update(channels=sk.num_channels, rotation_orders=dict(orders.most_common()))
    if isinstance(clip, JointClip):
        out.update(skeleton=clip.rig_reason, fps_source=clip.fps_reason, caption=clip.caption, sample=clip.part,
                   doubt=clip.doubt)
    out.update({
        "frames": clip.num_frames,
        "frame_time": clip.frame_time,
        "fps": clip.fps,
        "duration": clip.duration,
        "bounds": {"min": lo.tolist(), "max": hi.tolist()},
        "up_axis": clip.up_axis(),
        "upside_down": clip.upside_down(),
        "figure_height": height,
        "units_guess": guess_units(height),
        "position_readings": getattr(clip, "position_readings", {}),
        "names": list(sk.names),
        "parents": sk.parents.tolist(),
    })
    return out


def camera_choice(clip: Motion, options: RenderOptions | None = None) -> dict[str, Any]:
    """The camera a render of ``clip`` with ``options`` (default: the defaults) takes and why,
    with the frame size it was judged at (``--camera auto`` depends on it), as ``describe``'s
    dict takes them (the command adds them: a render's survey costs a pass over the frames,
    which ``batch`` has made already)."""
    from .errors import BVHRenderError
    from .scene import Scene

    try:
        scene = Scene(clip, options)
    except BVHRenderError:  # nothing to render (no frames): no camera either
        return {"camera": None, "camera_note": None, "camera_size": None}
    return {"camera": scene.camera_mode,
            "camera_note": next((n for n in scene.notes if n.startswith("camera:")), None),
            "camera_size": [scene.options.width, scene.options.height]}


def format_text(summary: dict[str, Any]) -> str:
    """The human-readable form of ``describe``'s dict."""
    fmt = lambda v: np.array2string(np.asarray(v), precision=3, suppress_small=True, separator=", ")  # noqa: E731
    lines = [
        f"file:        {summary['file']}" + (f" (sample {summary['sample']})" if summary.get("sample") else ""),
        f"joints:      {summary['joints']} ({summary['end_sites']} end sites, roots: {', '.join(summary['roots'])})",
    ]
    if "channels" in summary:
        orders = ", ".join(f"{order} x{n}" for order, n in summary["rotation_orders"].items())
        lines.append(f"channels:    {summary['channels']} (rotation orders: {orders})")
    rate = f"{summary['fps']:.6g} fps (frame time {summary['frame_time']:.9g} s)"
    if "skeleton" in summary:
        lines.append(f"skeleton:    {summary['skeleton']}")
        rate = f"{summary['fps']:.6g} fps ({summary['fps_source']}; --input-fps to change)"
    if summary.get("caption"):
        lines.append(f"caption:     {summary['caption']}")
    if summary.get("doubt"):
        lines.append(f"warning:     {summary['doubt']}")
    lines += [
        f"frames:      {summary['frames']} at {rate}",
        f"duration:    {summary['duration']:.3f} s",
        f"bounds:      min {fmt(summary['bounds']['min'])}  max {fmt(summary['bounds']['max'])}",
        f"up axis:     {summary['up_axis'].upper()}{', head downwards (drawn upright)' * summary['upside_down']}"
        f" (figure about {summary['figure_height']:.4g} units tall: "
        f"{summary['units_guess']}, if it is a person)",
    ]
    if summary.get("camera_note"):
        width, height = summary["camera_size"]
        lines.append(f"render:      at {width}x{height}, {summary['camera_note']}")
    readings = summary["position_readings"]
    if readings:
        by_reading = Counter(readings.values())
        detail = ", ".join(f"{name}: {how}" for name, how in list(readings.items())[:8])
        more = f", ... ({len(readings) - 8} more)" if len(readings) > 8 else ""
        counts = ", ".join(f"{n} {how}" for how, n in by_reading.items())
        lines.append(f"positions:   {counts} ({detail}{more})")
    return "\n".join(lines)


def contacts(clip: Motion) -> dict[str, Any]:
    """The foot contacts and skate measures of ``info --contacts`` (``contacts.Contacts.summary``)."""
    from . import contacts as feet

    return feet.of_clip(clip).summary()


def format_contacts(summary: dict[str, Any], fps: float) -> str:
    """``contacts``'s dict as text: the thresholds, each foot's contact intervals, the measures."""
    if not summary["feet"]:
        return "contacts:    no feet found (no foot, toe or ankle joints, nor a lowest end effector per leg)"
    units = summary["threshold_units"]
    lines = [f"contacts:    under {summary['contact_height']:.4g} units above the floor; sliding over "
             f"{summary['skate_speed_threshold']:.4g} units/s is skating (set in {units})"]
    for foot in summary["feet"] + [dict(summary, foot="both")]:
        spans = " ".join(f"{a}:{b}" for a, b in foot.get("contacts", []))
        where = f"; frames {spans} (half-open)" if spans else ""
        frames = foot["contact_frames"]
        lines.append(f"  {foot['foot']}: {frames} contact frames ({frames / fps:.2f} s), "
                     f"skate {foot['skate_speed']:.4g} units/s ({foot['skate_speed_heights']:.3g} figure heights/s), "
                     f"{100 * foot['skating_share']:.1f}% sliding{where}")
    return "\n".join(lines)
