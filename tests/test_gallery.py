"""``batch --gallery`` and ``bvhrender gallery``: real batch runs (EGL, the bundled ffmpeg) over
the fixtures, and the page they leave opened in a real headless Chromium (``browser.py``)."""

from __future__ import annotations

import json
import os
import re
import shutil
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from bvhrender import gallery, poster
from bvhrender.batch.report import FOLDER

from browser import chromium, why_not
from conftest import CHAIN, WALK, ZOMBIE, assert_one_line_error, run_bvhrender
from motion_synth import mdm_results

XSS = "<img src=x onerror=alert(1)>"
CAPTION = "</script><script>alert(2)</script> a person waves & <b>bows</b>"
SIZE = "160x120"
NAMES = {"walks/walk.bvh": WALK, "zombie.bvh": ZOMBIE, "odd #1/chain ?&é.bvh": CHAIN, f"sub/{XSS}.bvh": ZOMBIE}
BROKEN = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n"  # line 4: two numbers


def batch(src: Path, out: Path, *args: object):
    return run_bvhrender("batch", src, "-o", out, "--size", SIZE, "--end", 12, "-q", "--gallery", "-j", 1, *args)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("mocap")
    for name, fixture in NAMES.items():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(fixture, src / name)
    (src / "bad.bvh").write_text(BROKEN)
    return src


@pytest.fixture(scope="module")
def rendered(dataset, tmp_path_factory) -> Path:
    """The dataset rendered with ``--gallery``: four clips and a failure."""
    out = tmp_path_factory.mktemp("renders") / "renders"
    result = batch(dataset, out)
    assert result.returncode == 1, result.stderr  # bad.bvh failed, the rest rendered
    return out


def kept(out: Path, name: str = "report.json") -> dict:
    return json.loads((out / FOLDER / name).read_text())


def page_data(page: Path) -> list[dict]:
    """The clips inlined in a page, read back as the page's script reads them."""
    text = page.read_text(encoding="utf-8")
    block = re.search(r'<script type="application/json" id="clips">(.*?)</script>', text, re.S).group(1)
    return json.loads(block)["clips"]


# -- what batch leaves, and the page as data -----------------------------------------------------
def test_batch_gallery_keeps_details_posters_and_a_page(rendered):
    files = {Path(e["input"]).name: e for e in kept(rendered)["files"]}
    walk = files["walk.bvh"]
    assert (walk["status"], walk["joints"], walk["up_axis"], walk["clip_frames"], walk["frames"]) == \
        ("rendered", 19, "y", 101, 12)
    assert walk["duration"] == pytest.approx(101 / 24, rel=1e-3) and walk["camera"] == "fit"
    assert walk["units"] == "centimetres" and files["zombie.bvh"]["up_axis"] == "z"
    assert (walk["rel_output"], walk["rel_poster"]) == ("walks/walk.mp4", "walks/walk.poster.png")
    image = iio.imread(rendered / "walks" / "walk.poster.png")
    assert image.shape == (120, 160, 3) and image.std() > 5  # the middle frame: a figure on a floor
    bad = files["bad.bvh"]
    assert bad["status"] == "failed" and "bad.bvh:4:" in bad["error"]
    assert bad["rel_poster"] is None and not (rendered / "bad.poster.png").exists()
    clips = page_data(rendered / "index.html")
    assert len(clips) == 5
    chain = next(c for c in clips if c["name"] == "chain ?&é.bvh")
    assert (chain["src"], chain["path"]) == ("odd%20%231/chain%20%3F%26%C3%A9.mp4", "odd #1/chain ?&é.mp4")


def test_a_generated_samples_caption_reaches_its_card(tmp_path):
    src = tmp_path / "samples"
    src.mkdir()
    np.save(src / "results.npy", np.array(mdm_results(samples=2, repetitions=1, frames=12), dtype=object),
            allow_pickle=True)
    out = tmp_path / "out"
    result = run_bvhrender("batch", src, "-o", out, "--glob", "*.npy", "--sample", 1, "--size", SIZE, "-q",
                           "--gallery", "-j", 1)
    assert result.returncode == 0, result.stderr
    (card,) = page_data(out / "index.html")
    assert card["caption"] == "a person walks forward, take 1" and card["joints"] == 22
    assert card["poster"] == "results.poster.png"


@pytest.mark.parametrize("first", ["gallery", "plain"])
def test_each_sample_of_a_results_file_is_a_card_with_its_caption(tmp_path, first):
    """Rendered with ``--gallery``, or without it first (then the ``--skip-existing --gallery``
    run describes the samples: details and posters, no render); a ``--skip-existing`` rerun
    renders nothing and keeps every card."""
    src, out = tmp_path / "samples", tmp_path / "out"
    src.mkdir()
    np.save(src / "results.npy", mdm_results(samples=3, repetitions=1, frames=8))
    args = ("--gallery",) if first == "gallery" else ()
    made = run_bvhrender("batch", src, "-o", out, "--glob", "*.npy", "--size", SIZE, "-q", "-j", 1, *args)
    assert made.returncode == 0, made.stderr
    videos = {p.name: p.stat().st_mtime_ns for p in out.glob("*.mp4")}
    assert sorted(videos) == ["results_00.mp4", "results_01.mp4", "results_02.mp4"]
    for status in ["rendered"] * (first == "gallery") + ["skipped", "skipped"]:
        if status == "skipped":
            result = batch(src, out, "--glob", "*.npy", "--skip-existing")
            assert result.returncode == 0, result.stderr
        cards = page_data(out / "index.html")
        assert [(c["name"], c["sample"], c["src"], c["poster"], c["status"]) for c in cards] == \
            [(f"results.npy #{i:02d}", f"{i:02d}", f"results_{i:02d}.mp4", f"results_{i:02d}.poster.png", status)
             for i in range(3)]
        assert [c["caption"] for c in cards] == [f"a person walks forward, take {i}" for i in range(3)]
        assert [c["clip_frames"] for c in cards] == [8, 6, 4] and {c["joints"] for c in cards} == {22}
        assert kept(out)["summary"]["frames"] == (sum([8, 6, 4]) if status == "rendered" else 0)
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.mp4")} == videos  # never rendered again
    for i in range(3):
        assert iio.imread(out / f"results_{i:02d}.poster.png").std() > 5


def test_inlined_data_cannot_close_its_script_block():
    text = gallery.script_json({"caption": CAPTION, "sep": "a\u2028b\u2029c"})
    assert not re.search("[<>&\u2028\u2029]", text)
    assert json.loads(text) == {"caption": CAPTION, "sep": "a\u2028b\u2029c"}
    html = gallery.page([], "</title><script>alert(3)</script>")
    assert "<script>alert(3)" not in html and html.count("</script>") == 2


def test_links_are_relative_and_percent_encoded_per_segment(tmp_path):
    assert gallery.href(tmp_path / "a b" / "#1?.mp4", tmp_path) == "a%20b/%231%3F.mp4"
    assert gallery.href(tmp_path / "x.mp4", tmp_path / "pages") == "../x.mp4"
    assert gallery.href(tmp_path / os.fsdecode(b"caf\xe9.mp4"), tmp_path) == "caf%E9.mp4"  # the name's own bytes


def test_posters_shrink_by_whole_factors_to_at_most_320_wide():
    image = np.zeros((480, 640, 3), np.uint8)
    image[:, 1::2] = 255  # one-pixel stripes average to grey, not alias
    small = poster.shrink(image)
    assert small.shape == (240, 320, 3) and np.all(small == 128)
    assert poster.shrink(image[:, :200]).shape == (480, 200, 3)
    assert poster.path_for("out/a/b.mp4", ".mp4") == "out/a/b.poster.png"
    assert poster.path_for("out/a/b", "") == "out/a/b.poster.png"


def test_skip_existing_rerun_keeps_each_clips_details(dataset, rendered, tmp_path):
    out = tmp_path / "renders"
    shutil.copytree(rendered, out)  # mtimes kept: every output is newer than its capture
    result = batch(dataset, out, "--skip-existing")
    assert result.returncode == 1, result.stderr
    files = {Path(e["input"]).name: e for e in kept(out)["files"]}
    walk = files["walk.bvh"]
    assert (walk["status"], walk["joints"], walk["clip_frames"], walk["frames"]) == ("skipped", 19, 101, 12)
    assert walk["rel_poster"] == "walks/walk.poster.png"
    assert kept(out)["summary"]["frames"] == 0  # nothing rendered this time
    cards = {c["name"]: c for c in page_data(out / "index.html")}
    assert cards["walk.bvh"]["status"] == "skipped" and cards["walk.bvh"]["joints"] == 19


def test_a_folder_rendered_without_gallery_gets_its_details_without_rendering_again(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    src.mkdir()
    shutil.copy(ZOMBIE, src / "zombie.bvh")
    plain = run_bvhrender("batch", src, "-o", out, "--size", SIZE, "--end", 12, "-q", "-j", 1)
    assert plain.returncode == 0 and not (out / "zombie.poster.png").exists() and not (out / FOLDER).exists()
    video = (out / "zombie.mp4").stat().st_mtime_ns
    assert batch(src, out, "--skip-existing").returncode == 0
    (entry,) = kept(out)["files"]
    assert (entry["status"], entry["joints"], entry["up_axis"], entry["rel_poster"]) == \
        ("skipped", 75, "z", "zombie.poster.png")
    assert (out / "zombie.mp4").stat().st_mtime_ns == video and kept(out)["summary"]["frames"] == 0
    assert iio.imread(out / "zombie.poster.png").std() > 5


def test_gallery_merges_every_shards_report(dataset, tmp_path):
    out = tmp_path / "sharded"
    for shard in ("0/2", "1/2"):
        batch(dataset, out, "--shard", shard)
    assert sorted(p.name for p in (out / FOLDER).iterdir()) == ["report-0-of-2.json", "report-1-of-2.json"]
    result = run_bvhrender("gallery", out, "-o", out / "all.html")
    assert result.returncode == 0 and "5 clips" in result.stderr, result.stderr
    clips = page_data(out / "all.html")
    assert sorted(c["name"] for c in clips) == sorted([*(Path(n).name for n in NAMES), "bad.bvh"])


def test_gallery_errors_are_one_line(tmp_path, rendered):
    (tmp_path / "empty").mkdir()
    assert_one_line_error(run_bvhrender("gallery", tmp_path / "empty"), "no batch reports", status=1)
    assert_one_line_error(run_bvhrender("gallery", rendered, "-o", tmp_path / "x.txt"), "--output", ".html",
                          status=2)
    broken = tmp_path / "broken"
    (broken / FOLDER).mkdir(parents=True)
    for text, why in (("{not json", "(not JSON: "), ("[]", '(expected an object with a "files" list)'),
                      ('{"files": [3]}', "(a file without its input or status)")):
        (broken / FOLDER / "report.json").write_text(text)
        result = run_bvhrender("gallery", broken)
        assert_one_line_error(result, "report.json", "not a bvhrender batch report", why)
        assert "Error" not in result.stderr  # no Python exception names
    assert not (broken / "index.html").exists()


def test_someone_elses_index_html_is_never_replaced(dataset, rendered, tmp_path):
    out = tmp_path / "site"
    out.mkdir()
    (out / "index.html").write_text("<p>my own page</p>")
    assert_one_line_error(batch(dataset, out), "--gallery", "not a bvhrender gallery page", status=2)
    assert sorted(p.name for p in out.iterdir()) == ["index.html"]  # nothing rendered: refused before any work
    assert_one_line_error(run_bvhrender("gallery", rendered, "-o", out / "index.html"), "--output", status=2)
    assert (out / "index.html").read_text() == "<p>my own page</p>"
    assert run_bvhrender("gallery", rendered, "-q").returncode == 0  # its own page it rebuilds


def test_a_run_with_nothing_to_render_leaves_an_empty_page(dataset, tmp_path):
    out = tmp_path / "none"
    assert batch(dataset, out, "--glob", "*.none").returncode == 0
    assert page_data(out / "index.html") == []


# -- the page in a real browser ----------------------------------------------------------------
def cannot(reason: str) -> None:
    """Skip, saying why; under CI, which installs Debian's Chromium, fail instead."""
    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser tests: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    if (reason := why_not()) is not None:
        cannot(reason)
    with chromium() as b:
        yield b


class Page:
    """A page opened in its own browser context, recording any dialog (an ``alert`` that
    injected markup ran) and any script error."""

    def __init__(self, browser, path: Path, width: int = 1280, height: int = 800):
        self.context = browser.new_context(viewport={"width": width, "height": height})
        self.page = self.context.new_page()
        self.dialogs: list[str] = []
        self.errors: list[str] = []
        self.page.on("dialog", lambda d: (self.dialogs.append(d.message), d.dismiss()))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        started = time.perf_counter()
        self.page.goto(path.resolve().as_uri())
        self.page.wait_for_function("() => document.documentElement.dataset.ready")
        self.load_s = time.perf_counter() - started

    def js(self, expression: str, arg=None):
        return self.page.evaluate(expression, arg)

    def names(self) -> list[str]:
        """The names on the cards in the DOM, in the order shown."""
        return self.js("() => [...document.querySelectorAll('.card')].sort((a, b) => a.pos - b.pos)"
                       ".map(c => c.querySelector('.name').textContent)")

    def count(self) -> str:
        return self.page.text_content("#count")

    def close(self) -> None:
        assert self.errors == [] and self.dialogs == []
        self.context.close()


@pytest.fixture
def opened(browser):
    pages = []

    def open_page(path: Path, **size) -> Page:
        pages.append(Page(browser, path, **size))
        return pages[-1]

    yield open_page
    for p in pages:
        p.close()


def test_a_card_per_clip_and_failures_show_their_error(rendered, opened):
    page = opened(rendered / "index.html")
    assert page.count() == "5 of 5 shown · 1 failed"
    assert sorted(page.names()) == sorted([*(Path(n).name for n in NAMES), "bad.bvh"])
    error = page.js("() => document.querySelector('.card.failed .error').textContent")
    assert "bad.bvh:4:" in error
    assert page.js("() => document.querySelector('.card.failed .badge').textContent") == "failed"


def test_filtering_narrows_by_substring_glob_and_caption(rendered, opened):
    page = opened(rendered / "index.html")
    page.page.fill("#filter", "walk")
    assert page.names() == ["walk.bvh"] and page.count() == "1 of 5 shown"
    page.page.fill("#filter", "odd */*.mp4")
    assert page.names() == ["chain ?&é.bvh"]
    page.page.fill("#filter", "z*")
    assert page.names() == ["zombie.bvh"]
    page.page.fill("#filter", "sub/**")
    assert page.names() == [f"{XSS}.bvh"]
    page.page.fill("#filter", "no such clip")
    assert page.names() == [] and page.js("() => !document.getElementById('empty').hidden")
    page.page.fill("#filter", "")
    page.page.select_option("#sort", "duration")
    assert page.names()[0] == "walk.bvh"  # 4.2 s, the longest capture
    page.page.select_option("#sort", "status")
    assert page.names()[0] == "bad.bvh"


def test_visible_videos_play_and_the_page_is_not_blank(rendered, opened, tmp_path):
    page = opened(rendered / "index.html")
    if not page.js("() => document.createElement('video').canPlayType('video/mp4; codecs=\"avc1.42E01E\"')"):
        cannot("this Chromium cannot decode H.264 (Debian's can: tools/system-deps installs it)")
    page.page.wait_for_function("() => document.querySelectorAll('.card video').length === 4 && "
                                "[...document.querySelectorAll('.card video')].every(v => v.readyState >= 2)")
    before = page.js("() => [...document.querySelectorAll('.card video')].map(v => v.currentTime)")
    page.page.wait_for_timeout(600)
    after = page.js("() => [...document.querySelectorAll('.card video')].map(v => [v.currentTime, v.paused])")
    assert all(t1 != t0 and not paused for t0, (t1, paused) in zip(before, after)), (before, after)
    posters = page.js("() => [...document.querySelectorAll('.card img.poster[src]')].map(i => i.naturalWidth)")
    assert posters == [160] * 4  # loaded through their encoded relative paths ('odd #1/chain ?&é')
    shot = iio.imread(page.page.screenshot(path=str(tmp_path / "shot.png")))
    colours, pixels = np.unique(shot.reshape(-1, shot.shape[-1]), axis=0, return_counts=True)
    assert len(colours) > 200 and pixels.max() < 0.8 * pixels.sum()  # not one background colour


def test_names_and_captions_are_text_never_markup(rendered, tmp_path, opened):
    out = tmp_path / "captioned"
    shutil.copytree(rendered, out)
    doc = kept(out)
    doc["files"][-1]["caption"] = CAPTION
    (out / FOLDER / "report.json").write_text(json.dumps(doc))
    assert run_bvhrender("gallery", out, "-q").returncode == 0
    page = opened(out / "index.html")
    assert f"{XSS}.bvh" in page.names() and page.count() == "5 of 5 shown · 1 failed"
    assert page.js("() => document.querySelectorAll('img[src=\"x\"], .meta b, .meta script').length") == 0
    captions = page.js("() => [...document.querySelectorAll('.card .caption')].map(c => c.textContent)")
    assert CAPTION in captions
    page.page.fill("#filter", "waves & <b>")
    assert len(page.names()) == 1  # captions are searchable
    # page.close() (by the fixture) asserts that no dialog opened and no script failed


def test_keyboard_selects_opens_and_closes(rendered, opened):
    page = opened(rendered / "index.html")
    page.page.keyboard.press("ArrowRight")
    page.page.keyboard.press("ArrowRight")
    selected = page.js("() => document.querySelector('.card.selected .name').textContent")
    assert selected == page.names()[1]
    page.page.keyboard.press("Enter")
    assert page.js("() => !document.getElementById('viewer').hidden")
    assert page.page.text_content("#viewer .name") == selected
    assert "joints" in page.page.text_content("#viewer .info")
    page.page.keyboard.press("ArrowRight")
    assert page.page.text_content("#viewer .name") == page.names()[2]
    page.page.keyboard.press("Escape")
    assert page.js("() => document.getElementById('viewer').hidden")
    page.page.keyboard.press("End")
    assert page.js("() => document.querySelector('.card.selected .name').textContent") == page.names()[-1]


def test_png_sequences_and_gifs_show_their_frames(tmp_path, opened):
    src = tmp_path / "in"
    src.mkdir()
    shutil.copy(WALK, src / "walk.bvh")
    for fmt in ("png", "gif"):
        out = tmp_path / fmt
        assert batch(src, out, "--format", fmt).returncode == 0
        page = opened(out / "index.html")
        img = "document.querySelector('.card img.poster')"
        if fmt == "gif":  # in view, the GIF itself plays in place of its poster
            page.page.wait_for_function(f"() => {img}.src.endsWith('walk.gif') && {img}.naturalWidth === 160")
        else:  # hovered, a sequence flips through its frames
            assert page.js(f"() => {img}.src").endswith("walk.poster.png")
            page.page.hover(".card")
            page.page.wait_for_function(f"() => /walk\\/000(0[1-9]|1[01])\\.png$/.test({img}.src)")
            page.page.mouse.move(1200, 780)
            page.page.wait_for_function(f"() => {img}.src.endsWith('walk.poster.png')")


def test_ten_thousand_cards_stay_virtual(rendered, tmp_path, opened):
    """One small render reused for 10,000 cards: only the rows in view are in the DOM."""
    entry = {**kept(rendered)["files"][1], "output_path": str(rendered / "walks" / "walk.mp4"),
             "poster_path": str(rendered / "walks" / "walk.poster.png")}
    entries = [{**entry, "input": f"mocap/clip_{i:05d}.bvh"} for i in range(10_000)]
    page_path = rendered / "10k.html"
    (page_path).write_text(gallery.page(gallery.cards(entries, rendered), "10k"))
    page = opened(page_path)
    assert page.count() == "10000 of 10000 shown"
    assert 0 < len(page.names()) < 100
    page.js("() => window.scrollTo(0, document.body.scrollHeight)")
    page.page.wait_for_function("() => [...document.querySelectorAll('.card .name')].some(n => "
                                "n.textContent === 'clip_09999.bvh')")
    assert len(page.names()) < 100
    page.page.fill("#filter", "clip_0999?.bvh")
    assert page.count() == "10 of 10000 shown"
