"""A real headless Chromium for the gallery's tests and bench: Debian's ``chromium`` package
(``tools/system-deps`` installs it), driven through Playwright's Python package pointed at that
binary, so nothing is downloaded."""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator

# Debian's launcher script (/usr/bin/chromium) only adds flags; the binary behind it starts faster
CANDIDATES = ("/usr/lib/chromium/chromium", "chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
ARGS = ["--autoplay-policy=no-user-gesture-required", "--mute-audio", "--disable-gpu"]


def chromium_path() -> str | None:
    """The Chromium to drive: ``$BVHRENDER_CHROMIUM``, else the first of ``CANDIDATES`` found."""
    for name in (os.environ.get("BVHRENDER_CHROMIUM"), *CANDIDATES):
        if name and (found := shutil.which(name) or (os.access(name, os.X_OK) and name)):
            return found
    return None


def why_not() -> str | None:
    """Why no browser test can run here, in words; None when one can."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright's Python package is missing: pip install -e '.[test]'"
    if chromium_path() is None:
        return "no Chromium found: run tools/system-deps (Debian's chromium package) or set BVHRENDER_CHROMIUM"
    return None


@contextlib.contextmanager
def chromium() -> Iterator:
    """A launched headless browser (Playwright's ``Browser``), closed afterwards."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium_path(), headless=True, args=ARGS)
        try:
            yield browser
        finally:
            browser.close()
