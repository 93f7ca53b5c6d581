"""The GL platform: the EGL and GL libraries, the devices EGL lists, one standalone context.

EGL needs no display: Mesa's llvmpipe is a software device on any Linux machine, and on a GPU
node every GPU is a device. ``device`` picks one by its index in EGL's list (``--device N``, or
the ``BVHRENDER_DEVICE`` variable); None takes EGL's default display.
"""

from __future__ import annotations

import ctypes
import os

from ..errors import OptionError, RenderError

DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
LIBEGL, LIBGL = "libEGL.so.1", "libGL.so.1"
DEVICE_VARIABLE = "BVHRENDER_DEVICE"


def missing_library() -> str | None:
    """The first of the EGL and GL libraries the dynamic loader cannot open, or None."""
    for lib in (LIBEGL, LIBGL):
        try:
            ctypes.CDLL(lib)
        except OSError:
            return lib
    return None


def _require_libraries() -> None:
    missing = missing_library()
    if missing:
        raise RenderError(f"cannot open EGL: {missing} is missing (Debian/Ubuntu: apt-get install {DEBIAN_PACKAGES})")


def device_count() -> int:
    """How many devices EGL lists (EGL_EXT_device_enumeration); 0 where it cannot say."""
    try:
        egl = ctypes.CDLL(LIBEGL)
    except OSError:
        return 0
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    address = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    if not address:
        return 0
    query = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_int))(address)
    count = ctypes.c_int(0)
    return count.value if query(0, None, ctypes.byref(count)) else 0


def default_device() -> int | None:
    """The device ``BVHRENDER_DEVICE`` names, or None (EGL's default display)."""
    text = os.environ.get(DEVICE_VARIABLE, "").strip()
    if not text:
        return None
    if not text.isdigit():
        raise OptionError("device", f"{DEVICE_VARIABLE}={text!r} is not a device number (0, 1, ...)")
    return int(text)


def create_context(device: int | None = None):
    """A standalone OpenGL 3.3 context on ``device`` (see the module); ``RenderError`` saying
    what to install when there is none."""
    try:
        import moderngl
    except ImportError as e:  # the wheel is a dependency; its C part can still fail to load
        raise RenderError(f"cannot import moderngl: {e}") from None
    _require_libraries()
    if device is not None and (not isinstance(device, int) or isinstance(device, bool) or device < 0):
        raise OptionError("device", f"must be a device number (0, 1, ...), got {device!r}")
    # llvmpipe: rasterise in the calling thread. Its worker threads save no wall time here and
    # cost CPU the encoder needs (measured: 2.8 -> 2.0 ms CPU a frame at 640x480).
    os.environ.setdefault("LP_NUM_THREADS", "0")
    settings = {} if device is None else {"device_index": device}
    try:
        # Naming the libraries skips ctypes.util.find_library, which costs ~0.2 s of ldconfig.
        return moderngl.create_standalone_context(backend="egl", libgl=LIBGL, libegl=LIBEGL, **settings)
    except Exception as e:
        why = " ".join(str(e).split()) or type(e).__name__
        if device is not None and "device" in why:
            raise OptionError("device", f"no EGL device {device} ({why})") from None
        raise RenderError(f"cannot open an EGL OpenGL 3.3 context ({why}); the Mesa driver may be missing "
                          f"(Debian/Ubuntu: apt-get install {DEBIAN_PACKAGES})") from None
