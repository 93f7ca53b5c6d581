"""The gallery page over 10,000 clips in headless Chromium: how soon it is interactive.

One capture is rendered small with ``batch --gallery``; its report entry is reused for CARDS
cards (each its own name), and the page opened in Debian's Chromium through Playwright
(``tests/browser.py``). Printed per round: the page's size, the time from navigation to the
page's script having laid out the grid and bound its keys (``data-ready``, by the page's own
clock), the wall time until Playwright sees it, and how long a filter and a jump to the end
take to show. Best and median of ROUNDS; asserts nothing. Run with `make bench`.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from bvhrender import gallery  # noqa: E402

from browser import chromium, why_not  # noqa: E402

CARDS = 10_000
ROUNDS = 5
CAPTURE = ROOT / "fixtures" / "bvhtoolbox_walk01_sci_e007.bvh"

TIMED_INPUT = """async (text) => {
  const filter = document.getElementById('filter'), t0 = performance.now();
  filter.value = text;
  filter.dispatchEvent(new Event('input'));
  await new Promise(requestAnimationFrame);
  return [performance.now() - t0, document.getElementById('count').textContent];
}"""
TIMED_END = """async () => {
  const t0 = performance.now();
  window.scrollTo(0, document.body.scrollHeight);
  await new Promise(requestAnimationFrame);
  await new Promise(requestAnimationFrame);
  return performance.now() - t0;
}"""


def build(tmp: Path) -> Path:
    """The 10,000-card page, beside one real render."""
    src, out = tmp / "in", tmp / "out"
    src.mkdir()
    (src / "walk.bvh").write_bytes(CAPTURE.read_bytes())
    subprocess.run([sys.executable, "-m", "bvhrender", "batch", str(src), "-o", str(out), "--size", "320x240",
                    "--gallery", "-q"], check=True)
    entry = json.loads((out / ".bvhrender" / "report.json").read_text())["files"][0]
    entry.update(output_path=str(out / "walk.mp4"), poster_path=str(out / "walk.poster.png"))
    entries = [{**entry, "input": f"mocap/session_{i // 100:03d}/take_{i:05d}.bvh", "duration": i % 977 / 7,
                "caption": f"a person walks, take {i}"} for i in range(CARDS)]
    page = out / "10k.html"
    page.write_text(gallery.page(gallery.cards(entries, out), "10k"), encoding="utf-8")
    return page


def main() -> None:
    if (reason := why_not()) is not None:
        sys.exit(f"bench_gallery: {reason}")
    with tempfile.TemporaryDirectory() as tmp:
        page_path = build(Path(tmp))
        print(f"gallery: {CARDS} cards, page {page_path.stat().st_size / 1e6:.1f} MB")
        ready, wall, filters, ends = [], [], [], []
        with chromium() as browser:
            for _ in range(ROUNDS):
                context = browser.new_context(viewport={"width": 1600, "height": 1000})
                page = context.new_page()
                started = time.perf_counter()
                page.goto(page_path.as_uri())
                page.wait_for_function("() => document.documentElement.dataset.ready")
                wall.append((time.perf_counter() - started) * 1000)
                ready.append(float(page.evaluate("() => document.documentElement.dataset.ready")))
                took, count = page.evaluate(TIMED_INPUT, "take_0999?.bvh")
                assert count.startswith("10 of"), count
                filters.append(took)
                page.evaluate(TIMED_INPUT, "")
                ends.append(page.evaluate(TIMED_END))
                context.close()
    for name, values in (("interactive (page clock)", ready), ("interactive (wall, goto to ready)", wall),
                         ("filter to 10 cards, drawn", filters), ("jump to the end, drawn", ends)):
        print(f"  {name:34s} best {min(values):7.1f} ms   median {statistics.median(values):7.1f} ms")


if __name__ == "__main__":
    main()
