"""Golden-image comparison that forgives rasteriser differences but not a moved joint.

The measure: both images are blurred with the 3x3 binomial kernel (1 2 1 / 2 4 2 / 1 2 1, /16);
then a pixel is *bad* when no pixel within one pixel of it in the other blurred image is within
``THRESHOLD`` of its colour (largest channel difference), checked both ways. The score is the
fraction of bad pixels; the images match when it is at most ``MAX_BAD``.

Why it survives other Mesa versions and GPUs: they differ by a few levels in shading and by a
fraction of a pixel in where an anti-aliased edge falls. The blur turns an edge or a one-pixel
line that moved by a fraction of a pixel into a small change of level, and the one-pixel
neighbourhood absorbs what remains. Why it still catches a joint that moved a few pixels: the
pixels it left and the pixels it now covers differ from everything near them by far more than
the threshold even after the blur. Calibrated on 320x240 renders of the fixtures (the tests
prove both sides): moving one joint by 3 pixels leaves 7 to 31 bad pixels; moving the whole
picture by half a pixel, multisampling, or shading noise of +-6 levels leaves none (the largest
blurred difference seen was 36). Grid lines have less contrast than the threshold, so a GPU that
filters them differently cannot fail a comparison either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

THRESHOLD = 40  # of 255, largest channel difference after the blur
MAX_BAD = 4e-5  # fraction of bad pixels still accepted (3 at 320x240)


@dataclass(frozen=True)
class Comparison:
    """``score``: fraction of bad pixels; ``diff_image``: (H, W, 3) uint8, the golden image dimmed
    with bad pixels in red and near-misses (over a third of the threshold) in yellow."""

    score: float
    passed: bool
    diff_image: np.ndarray


def _blur(image: np.ndarray) -> np.ndarray:
    """The 3x3 binomial blur, edges repeated."""
    h, w = image.shape[:2]
    p = np.pad(image.astype(np.float32), ((1, 1), (1, 1), (0, 0)), mode="edge")
    rows = p[:, :-2] + 2 * p[:, 1:-1] + p[:, 2:]
    return (rows[:-2] + 2 * rows[1:-1] + rows[2:])[:h, :w] / 16


def _nearest_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per pixel of ``a``: the least largest-channel difference to any pixel of ``b`` within one pixel."""
    h, w = a.shape[:2]
    padded = np.pad(b, ((1, 1), (1, 1), (0, 0)), mode="edge")
    best = np.full((h, w), np.inf, np.float32)
    for dy in range(3):
        for dx in range(3):
            np.minimum(best, np.abs(a - padded[dy : dy + h, dx : dx + w]).max(axis=2), out=best)
    return best


def compare(golden: np.ndarray, rendered: np.ndarray, *, threshold: float = THRESHOLD,
            max_bad: float = MAX_BAD) -> Comparison:
    """Compare two (H, W, 3|4) uint8 images (alpha ignored); see the module docstring."""
    g = np.asarray(golden)[..., :3]
    r = np.asarray(rendered)[..., :3]
    if g.shape != r.shape:
        diff = np.zeros(r.shape[:2] + (3,), np.uint8)
        diff[..., 0] = 255
        return Comparison(1.0, False, diff)
    gb, rb = _blur(g), _blur(r)
    err = np.maximum(_nearest_error(rb, gb), _nearest_error(gb, rb))
    bad = err > threshold
    score = float(bad.mean()) if bad.size else 0.0
    diff = (g // 3).astype(np.uint8)
    diff[(err > threshold / 3) & ~bad] = (200, 180, 0)
    diff[bad] = (255, 0, 0)
    return Comparison(score, score <= max_bad, diff)
