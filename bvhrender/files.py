"""Every file the tool writes, written so that nothing is ever half-written, lost or mixed.

- One file (a video, a still, a report, ``options.json``, JUnit XML): written under a temporary
  name beside the target and moved onto it with ``os.replace`` once complete (``atomic``).
- A set of files in one folder (a PNG sequence's frames, a golden set): staged in a hidden
  folder, then swapped in as one step (``replace_set``); the old set is moved aside first and
  removed only once the new one is in place.
- Temporaries carry their writer in their name (a hash of the host name, the process id and its
  start time), so a later run can tell a dead run's leftovers from a live one's: ``sweep``
  removes only temporaries of this tool whose process is gone, on this host, and finishes or
  rolls back a dead run's swap, so the set is whole again. A live run's, or another host's
  (sixteen shards may share one output folder), are never touched.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import secrets
import shutil
import socket
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import signals
from .errors import OutputError

_TAG = ".bvhrender-"
# .walk.mp4.bvhrender-tmp.<host>.<pid>.<start>.<token>.mp4 and .bvhrender-set.<host>.<pid>.<start>.<token>
_NAME = re.compile(r"\.bvhrender-(tmp|set)\.([0-9a-f]{8})\.(\d+)\.(\d+)\.([0-9a-f]{8})")
_ASIDE = "ASIDE"  # in a staging folder: the old set is all aside, the new one going in
NAME_MAX = 255  # bytes in a file name on every file system bvhrender writes to


def _host() -> str:
    return hashlib.sha1(socket.gethostname().encode("utf-8", "surrogateescape")).hexdigest()[:8]


def _start_time(pid: int) -> int:
    """When process ``pid`` started (clock ticks since boot; 0 where /proc does not say), so a
    recycled process id is not mistaken for the writer."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return int(f.read().rsplit(b")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return 0


def _owner() -> str:
    pid = os.getpid()
    return f"{_host()}.{pid}.{_start_time(pid)}.{secrets.token_hex(4)}"


def _is_gone(host: str, pid: int, start: int) -> bool:
    """Whether the process that wrote a temporary has ended: known only on the same host."""
    if host != _host():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        pass
    return start != 0 and _start_time(pid) not in (0, start)


def temp_path(target: str | os.PathLike, suffix: str = "") -> Path:
    """A fresh temporary name beside ``target`` that ``sweep`` recognises (``suffix``, such as
    ``.mp4``, for tools that read the format from the name). The target's name in it is cut
    short where the whole would pass ``NAME_MAX``, so any name that can be written has one."""
    target = Path(target)
    tail = f"{_TAG}tmp.{_owner()}{suffix}"
    name = target.name
    while len(os.fsencode(f".{name}{tail}")) > NAME_MAX:
        name = name[:-1]
    return target.with_name(f".{name}{tail}")


@contextlib.contextmanager
def atomic(target: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Write ``target`` through a temporary path, yielded: moved onto the target when the block
    ends cleanly, removed on any exception (Ctrl-C included). ``OSError`` becomes an
    ``OutputError`` naming the target."""
    target = Path(target)
    temp = temp_path(target, suffix)
    try:
        yield temp
        os.replace(temp, target)
    except OSError as e:
        remove_quietly(temp)
        raise OutputError(f"cannot write {os.fspath(target)!r}: {e.strerror or e}") from None
    except BaseException:
        remove_quietly(temp)
        raise


def write_bytes(target: str | os.PathLike, data: bytes) -> None:
    """``data`` to ``target``, atomically."""
    with atomic(target) as temp, open(temp, "xb") as f:
        f.write(data)


def write_text(target: str | os.PathLike, text: str) -> None:
    write_bytes(target, text.encode("utf-8"))


def write_json(target: str | os.PathLike, doc: Any) -> None:
    write_text(target, json.dumps(doc, indent=2) + "\n")


def write_png(target: str | os.PathLike, image: np.ndarray) -> None:
    """An (H, W, 3|4) uint8 image as one RGB PNG, atomically (imageio: no process to start)."""
    import imageio.v3 as iio

    with atomic(target, ".png") as temp:
        iio.imwrite(temp, np.ascontiguousarray(np.asarray(image)[..., :3]), extension=".png")


def remove_quietly(path: str | os.PathLike) -> None:
    """Remove a file or folder this run made; nothing if it is already gone (or never could
    have been made there)."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError, NotADirectoryError):
            path.unlink()


def is_temporary(name: str) -> bool:
    """Whether a file name is one of this tool's temporaries (never a capture or an output)."""
    return _NAME.search(name) is not None


def check_writable(folder: str | os.PathLike) -> None:
    """``OSError`` now, before any work, when no file can be created in ``folder``: creating one
    is the only honest test (read-only mounts, ACLs, root)."""
    probe = temp_path(Path(folder) / "probe")
    os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
    os.remove(probe)


# -- folders ---------------------------------------------------------------------------------
def make_folders(folder: str | os.PathLike) -> list[Path]:
    """Create ``folder`` and any missing parents; the ones created, deepest first (for
    ``remove_empty`` to take back if what goes in them fails)."""
    folder = Path(os.path.abspath(folder))
    missing = []
    while not folder.is_dir() and folder.parent != folder:
        missing.append(folder)
        folder = folder.parent
    if missing:
        try:
            missing[0].mkdir(parents=True)
        except FileExistsError:
            pass  # another worker made it meanwhile
        except OSError as e:
            raise OutputError(f"cannot create output folder {os.fspath(missing[0])!r}: {e.strerror}") from None
    return missing


def remove_empty(folders: list[Path]) -> None:
    """Remove ``folders`` (deepest first), stopping at the first that is not empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            break


def inside(path: str | os.PathLike, folder: str | os.PathLike) -> bool:
    """Whether ``path`` lies in ``folder`` (or is it), with symbolic links and ``..`` resolved."""
    real, base = os.path.realpath(path), os.path.realpath(folder)
    return os.path.commonpath([real, base]) == base


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether two paths name one existing file (hard links and case-folding file systems too)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


# -- sets of files swapped as one step -------------------------------------------------------
@contextlib.contextmanager
def replace_set(folder: str | os.PathLike, belongs: Callable[[str], bool]) -> Iterator[Path]:
    """Stage a new set of files in the staging folder yielded; when the block ends cleanly, the
    files in ``folder`` whose names ``belongs`` accepts are replaced by the staged ones, as one
    step: no mix of old and new is ever left, whatever happens (see ``sweep``). On an exception
    the staging folder is removed and the old set is left as it was."""
    folder = Path(folder)
    staging = folder / f"{_TAG}set.{_owner()}"
    staging.mkdir()
    try:
        (staging / "new").mkdir()
        yield staging / "new"
        with signals.deferred():  # a swap runs to its end or is rolled back, never left half way
            _swap(folder, staging, belongs)
    except BaseException:
        if not (staging / _ASIDE).exists():  # before the old set is aside, the old set stands
            _restore(folder, staging)
        raise


def _swap(folder: Path, staging: Path, belongs: Callable[[str], bool]) -> None:
    """Old set aside, ``ASIDE`` marked, new set in, staging dropped. A failure undoes what was
    done; a kill leaves the markers that tell ``sweep`` which way to go."""
    old, new = staging / "old", staging / "new"
    old.mkdir()
    moved_in: list[str] = []
    try:
        for name in sorted(os.listdir(folder)):
            if belongs(name) and not name.startswith(_TAG) and (folder / name).is_file():
                os.replace(folder / name, old / name)
        (staging / _ASIDE).touch()
        for name in sorted(os.listdir(new)):
            os.replace(new / name, folder / name)
            moved_in.append(name)
    except OSError as e:
        with contextlib.suppress(OSError):
            for name in moved_in:
                os.replace(folder / name, new / name)
            (staging / _ASIDE).unlink()
            _restore(folder, staging)
        raise OutputError(f"cannot replace the files in {os.fspath(folder)!r}: {e.strerror}") from None
    shutil.rmtree(staging, ignore_errors=True)


def _finish(folder: Path, staging: Path) -> None:
    """A dead run's swap whose old set was all aside: move the rest of the new set in."""
    new = staging / "new"
    for name in sorted(os.listdir(new)):
        os.replace(new / name, folder / name)
    shutil.rmtree(staging, ignore_errors=True)


def _restore(folder: Path, staging: Path) -> None:
    """Move whatever of the old set was moved aside back, then drop the staging folder."""
    old = staging / "old"
    if old.is_dir():
        for name in os.listdir(old):
            os.replace(old / name, folder / name)
    shutil.rmtree(staging, ignore_errors=True)


def sweep(folder: str | os.PathLike, pid: int | None = None) -> list[str]:
    """Clean up after runs that died in ``folder``: remove their temporary files and staging
    folders, and make each set they were swapping whole again (a swap whose old set was all
    aside is finished, one cut short before that is rolled back). Only this tool's temporaries
    whose process is gone are touched; ``pid``: only that process's (a batch worker that died).
    Returns the names dealt with."""
    folder = Path(folder)
    try:
        names = os.listdir(folder)
    except OSError:
        return []
    done = []
    for name in names:
        m = _NAME.search(name) if name.startswith(".") else None  # every temporary is hidden
        if not m or (pid is not None and int(m.group(3)) != pid):
            continue
        if not _is_gone(m.group(2), int(m.group(3)), int(m.group(4))):
            continue
        path = folder / name
        if m.group(1) == "set" and path.is_dir():
            try:
                if (path / _ASIDE).exists():
                    _finish(folder, path)
                else:
                    _restore(folder, path)
            except OSError:
                continue  # leave it for a run that can
        else:
            remove_quietly(path)
        done.append(name)
    return done
