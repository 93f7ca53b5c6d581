"""``bvhrender gallery``: one self-contained HTML page over a rendered dataset.

The page is built from the reports ``batch --gallery`` keeps inside its output folder
(``batch.report.read_kept`` merges them: shards, reruns, runs into sub-folders), so it can be
rebuilt without rendering again. Everything it needs is inlined: its style and script (the
package's ``web/`` files) and its data, a JSON document in a ``<script type="application/json">``
block, escaped so that nothing in it can close the block. The script inserts every name, path,
caption and error as text, never as markup. Media are linked by paths relative to the page,
each segment percent-encoded, so the folder can be moved or served; nothing is fetched from the
network, and it works from ``file://``.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import math
import os
import re
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import quote

from . import files
from .batch.plan import PNG_PATTERN
from .batch.report import FOLDER, PAGE, kept_reports, read_kept
from .errors import BVHRenderError, OptionError

_KEPT = ("status", "error", "frames", "seconds", "clip_frames", "fps", "duration", "joints", "up_axis", "units",
         "camera", "sample", "skeleton")
_UNSAFE_IN_SCRIPT = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}
_SLOT = re.compile(r"\{\{(\w+)\}\}")
GENERATOR = '<meta name="generator" content="bvhrender gallery">'  # in every page: how a rebuild knows its own


def _text(value: Any) -> Any:
    """A value for the page: a name undecodable as UTF-8 (kept by ``surrogateescape``) shown
    with replacement characters, a number that is not finite as unknown (JSON has neither)."""
    if isinstance(value, str):
        return value.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def href(path: str | os.PathLike, page_dir: str | os.PathLike) -> str:
    """``path`` as a link from a page in ``page_dir``: relative, '/'-separated, every segment
    percent-encoded from its bytes (``#``, ``?``, ``%``, spaces and non-ASCII names all survive)."""
    rel = os.path.relpath(os.path.abspath(path), os.path.abspath(page_dir))
    return "/".join(quote(os.fsencode(part), safe="") for part in Path(rel).parts)


def _media(output: str, page_dir: Path) -> dict[str, Any]:
    """Where a card's clip is: a video or GIF, or a PNG sequence's folder and the number width
    of its frame names (``00000.png``)."""
    if os.path.basename(output) == PNG_PATTERN:
        folder = os.path.dirname(output)
        digits = int(re.search(r"\d+", PNG_PATTERN).group())
        return {"kind": "png", "src": href(os.path.join(folder, PNG_PATTERN % 0), page_dir),
                "seq": href(folder, page_dir) + "/", "digits": digits,
                "path": _text(os.path.relpath(folder, page_dir)) + "/"}
    return {"kind": os.path.splitext(output)[1].lstrip(".").lower(), "src": href(output, page_dir),
            "path": _text(os.path.relpath(output, page_dir))}


def cards(entries: Iterable[Mapping[str, Any]], page_dir: str | os.PathLike) -> list[dict[str, Any]]:
    """The page's data: one card per report entry (``read_kept``'s: a file's, or a sample's of a
    file of several), paths relative to ``page_dir``.
    A failed file's card has no media: its output, if any, is an earlier run's."""
    page_dir = Path(os.path.abspath(page_dir))
    made = []
    for entry in entries:
        card = {key: _text(entry.get(key)) for key in _KEPT}
        sample = entry.get("sample")  # one of a file's several samples: a card each, told apart by number
        card["name"] = _text(os.path.basename(entry["input"]) + (f" #{sample}" if isinstance(sample, str) else ""))
        card["input"] = _text(entry["input"])
        caption = entry.get("caption") or entry.get("title")  # a generated sample's prompt
        card["caption"] = _text(caption) if isinstance(caption, str) else None
        output, poster = entry.get("output_path"), entry.get("poster_path")
        if output and entry["status"] != "failed":
            card.update(_media(output, page_dir))
        else:
            card.update(kind=None, src=None, path=_text(os.path.relpath(output, page_dir)) if output else card["name"])
        card["poster"] = href(poster, page_dir) if poster and card["src"] else None
        made.append(card)
    made.sort(key=lambda c: (c["path"].encode("utf-8"), c["input"].encode("utf-8")))
    return made


def _asset(name: str) -> str:
    return resources.files("bvhrender").joinpath("web", name).read_text(encoding="utf-8")


def script_json(doc: Any) -> str:
    """``doc`` as JSON that is safe inside a ``<script>`` block: ``<``, ``>`` and ``&`` (so no
    ``</script>`` or ``<!--``) and the JavaScript line separators as ``\\u`` escapes, which
    JSON reads back as the same characters."""
    text = json.dumps(doc, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return re.sub("[<>&\u2028\u2029]", lambda m: _UNSAFE_IN_SCRIPT[m.group()], text)


def page(clips: list[dict[str, Any]], title: str) -> str:
    """The whole page for ``clips`` (``cards``' dicts), as one HTML string. Its content security
    policy lets only its own script run (by hash): markup that slipped into the page could not."""
    script = _asset("page.js")
    digest = base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode("ascii")
    slots = {"title": html.escape(title), "css": _asset("page.css"), "js": script,
             "script_hash": f"'sha256-{digest}'", "data": script_json({"clips": clips})}
    return _SLOT.sub(lambda m: slots[m.group(1)], _asset("page.html"))  # one pass: no value is read as a slot


def check_output(folder: str | os.PathLike, output: str | os.PathLike | None) -> Path:
    """The page's path (``FOLDER/index.html`` by default); ``OptionError`` for one that is not an
    ``.html`` file in an existing folder, or that would replace a file that is not a gallery
    page (someone's own ``index.html``), before any work."""
    path = Path(folder, PAGE) if output is None else Path(output)
    if path.suffix.lower() not in (".html", ".htm"):
        raise OptionError("output", f"{os.fspath(path)!r}: the gallery is an .html file")
    if path.is_dir():
        raise OptionError("output", f"{os.fspath(path)!r} is a folder")
    if not path.parent.is_dir():
        raise OptionError("output", f"the folder of {os.fspath(path)!r} does not exist")
    if path.exists() and not _is_page(path):
        raise OptionError("output", f"{os.fspath(path)!r} exists and is not a bvhrender gallery page; "
                                    "choose another with -o")
    return path


def _is_page(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            return GENERATOR.encode() in f.read(4096)
    except OSError:
        return False


def write_page(folder: str | os.PathLike, output: str | os.PathLike | None = None) -> int:
    """Write the page of every report kept under ``folder`` to ``output`` (default
    ``FOLDER/index.html``), atomically; the number of cards. ``BVHRenderError`` when there is
    no report to build it from."""
    path = check_output(folder, output)
    if not kept_reports(folder):
        raise BVHRenderError(f"{os.fspath(folder)}: no batch reports under it ({FOLDER}/report*.json); "
                             "render it with 'bvhrender batch IN -o OUT --gallery'")
    clips = cards(read_kept(folder).values(), path.parent)
    title = os.path.basename(os.path.abspath(folder)) or os.fspath(folder)
    files.write_text(path, page(clips, _text(title)))
    return len(clips)

