"""Options are parsed and validated once: RenderOptions, ReadOptions and Time refuse what cannot
render, naming the field, before any work."""

import math

import numpy as np
import pytest

from bvhrender.errors import BVHRenderError, OptionError
from bvhrender.options import ReadOptions, RenderOptions, Time, build, parse_color, parse_size


@pytest.mark.parametrize(
    "field, value",
    [("fps", math.inf), ("fps", 1e-6), ("fps", 0.0), ("fps", "30"), ("distance", 0.0), ("distance", -3.0),
     ("distance", math.nan), ("azimuth", math.nan), ("elevation", math.inf), ("width", 8), ("width", "160"),
     ("width", 160.0), ("width", True), ("height", 10**6), ("style", "blobs"), ("preset", "fastest"), ("crf", 60),
     ("msaa", 3), ("msaa", "4"), ("color", "#12"), ("background", None), ("label", "no"), ("label", 1), ("grid", "no"),
     ("start", "abc"), ("start", -5), ("end", "infs"), ("view", "under"), ("layout", None), ("title", 3),
     ("title", ["a", 3]), ("title", "x" * 2001)],
)
def test_bad_values_are_refused_naming_the_field(field, value):
    with pytest.raises(OptionError) as info:
        RenderOptions(**{field: value})
    assert info.value.field == field and isinstance(info.value, BVHRenderError)
    assert str(info.value).startswith(f"{field}: ") and "\n" not in str(info.value)


def test_numpy_numbers_are_numbers():
    o = RenderOptions(width=np.int64(320), height=np.int32(240), fps=np.float32(30), label=np.bool_(True))
    assert (o.width, o.height, o.fps, o.label) == (320, 240, 30.0, True)
    assert type(o.width) is int and type(o.fps) is float


@pytest.mark.parametrize("value, frames_at_24, text", [
    (120, 120, "120"), ("120", 120, "120"), ("2.5s", 60, "2.5s"), ("2.5", 60, "2.5s"), (2.5, 60, "2.5s"),
    (" 3S ", 72, "3s"), (np.int64(7), 7, "7"), (Time(4, False), 4, "4"),
])
def test_times_are_one_type_with_one_rule(value, frames_at_24, text):
    t = Time.parse(value)
    assert t.first_frame(1 / 24) == frames_at_24 and str(t) == text
    assert Time.parse(str(t)) == t  # what options.json stores reads back the same


def test_first_frame_is_at_or_after_the_time():
    assert Time.parse("0.41s").first_frame(1 / 24) == 10  # frame 10 is at 0.4167 s
    assert Time.parse("0.4166666s").first_frame(1 / 24) == 10  # a rounding hair early is on time


def test_options_round_trip_through_a_dict():
    o = RenderOptions(start="2s", end=100, fps=30, label=True, view="side")
    doc = o.to_dict()
    assert doc["start"] == "2s" and doc["end"] == "100"
    assert RenderOptions.from_dict(doc) == o
    titled = RenderOptions(title=["a person walks", "then stops"])  # one per frame: a list (JSON's) as a tuple
    assert titled.title == ("a person walks", "then stops") and RenderOptions.from_dict(titled.to_dict()) == titled
    assert RenderOptions(title=np.array(["a person walks", "then stops"])) == titled  # as an .npz holds prompts
    with pytest.raises(OptionError, match="did you mean 'width'"):
        RenderOptions.from_dict({**doc, "wdth": 3})
    with pytest.raises(OptionError):
        RenderOptions.from_dict(["not", "a", "mapping"])


def test_replace_and_build_take_either_records_fields():
    assert RenderOptions().replace(fps=30.0).fps == 30.0
    with pytest.raises(OptionError, match="frames_per_second"):
        RenderOptions().replace(frames_per_second=30)
    draw, read = build(None, None, {"style": "sticks", "positions": "add"})
    assert draw.style == "sticks" and read == ReadOptions(positions="add")
    with pytest.raises(OptionError) as info:
        build(None, None, {"positions": "xx"})
    assert info.value.field == "positions"
    with pytest.raises(OptionError):
        build("sticks", None, {})


def test_colours_and_sizes():
    assert parse_color("#fff") == (1.0, 1.0, 1.0)
    assert parse_color("Black") == (0.0, 0.0, 0.0)
    assert parse_size(" 640 x 480 ") == (640, 480)
    with pytest.raises(OptionError):
        parse_size("640by480")
    with pytest.raises(OptionError):
        parse_size("9" * 30 + "x480")


@pytest.mark.parametrize("ranges, fragment", [("3:3", "ends where it starts"), ("5:3", "ends before it starts"),
                                              ("1s:0.5s", "ends before it starts")])
def test_a_highlighted_range_must_end_after_it_starts(ranges, fragment):
    with pytest.raises(OptionError, match=fragment):
        RenderOptions(highlight_frames=ranges)
