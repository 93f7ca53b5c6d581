"""The yuv420p frame an MP4 sink takes and the renderer makes on the GPU: one definition.

A frame is the Y plane (W*H bytes, rows top first), then the U and V planes ((W/2)*(H/2) bytes
each): BT.601 limited range, each chroma sample the mean of its 2x2 block. With R, G, B in
[0, 1]::

    Y = 16 + 219 * (0.299 R + 0.587 G + 0.114 B)
    U = 128 + 224 * (B - Y') / 1.772       (Y' = 0.299 R + 0.587 G + 0.114 B)
    V = 128 + 224 * (R - Y') / 1.402

that is ``OFFSET + MATRIX @ rgb`` for rgb in 0..255, rounded. The MP4 is tagged the same way
(``COLORSPACE``, ``RANGE``), and ffmpeg's own conversion of rgb24/rgba input uses the same matrix
(with a wider chroma filter than the 2x2 mean, which only shows at sharp colour edges).
``from_rgb`` is the reference the GPU conversion is tested against.
"""

from __future__ import annotations

import numpy as np

MATRIX = np.array(
    [
        [0.299, 0.587, 0.114],
        [-0.299 / 1.772, -0.587 / 1.772, 0.886 / 1.772],
        [0.701 / 1.402, -0.587 / 1.402, -0.114 / 1.402],
    ]
) * (np.array([[219.0], [224.0], [224.0]]) / 255.0)
OFFSET = np.array([16.0, 128.0, 128.0])
COLORSPACE, RANGE = "smpte170m", "tv"  # how ffmpeg names BT.601 limited range


def frame_bytes(width: int, height: int) -> int:
    """Bytes in one frame (width and height even)."""
    return width * height * 3 // 2


def from_rgb(rgb: np.ndarray) -> np.ndarray:
    """An (H, W, 3|4) uint8 frame (H and W even) as yuv420p bytes: a flat uint8 array."""
    h, w = rgb.shape[:2]
    yuv = rgb[..., :3].astype(np.float32) @ MATRIX.T.astype(np.float32) + OFFSET.astype(np.float32)
    y = yuv[..., 0]
    uv = yuv[..., 1:].reshape(h // 2, 2, w // 2, 2, 2).mean(axis=(1, 3))
    planes = (y, uv[..., 0], uv[..., 1])
    return np.concatenate([np.clip(np.rint(p), 0, 255).astype(np.uint8).ravel() for p in planes])
