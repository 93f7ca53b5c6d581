"""The image ``--texture`` wraps around the body, read once per render."""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import RenderError

MAX_SIDE = 4096  # larger images are shrunk (by whole steps) to this: a body never shows more


def load_texture(path: str) -> np.ndarray:
    """(H, W, 4) uint8 RGBA of an image file (PNG, JPEG, ...): grey and RGB get an opaque alpha.
    A file that is missing or no image is a one-line ``RenderError`` naming it."""
    import imageio.v3 as iio
    from PIL import Image

    try:
        with warnings.catch_warnings():  # Pillow warns of images over 89 megapixels; this one is shrunk below
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            Image.open(path).close()  # a file that is no image said so, where imageio would blame its plugins
            image = np.asarray(iio.imread(path))
    except FileNotFoundError:
        raise RenderError(f"{path}: no such texture image") from None
    except Image.UnidentifiedImageError:
        raise RenderError(f"{path}: the texture is not an image file (PNG, JPEG, ...)") from None
    except Exception as e:
        reason = " ".join(str(e).split()) or type(e).__name__
        raise RenderError(f"{path}: cannot read the texture image ({reason})") from None
    if image.ndim == 2:
        image = image[:, :, None]
    if image.ndim != 3 or image.shape[2] not in (1, 2, 3, 4) or not image.size:
        raise RenderError(f"{path}: the texture is not a 2-D image (shape {image.shape})")
    if image.dtype != np.uint8:
        top = 65535.0 if image.dtype == np.uint16 else max(float(image.max()), 1.0)
        image = np.clip(image.astype(np.float64) / top * 255 + 0.5, 0, 255).astype(np.uint8)
    step = -(-max(image.shape[:2]) // MAX_SIDE)
    image = image[::step, ::step]
    if image.shape[2] < 3:
        image = np.repeat(image[:, :, :1], 3, axis=2)
    if image.shape[2] == 3:
        image = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], axis=2)
    return np.ascontiguousarray(image)
