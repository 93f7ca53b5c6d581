"""RenderOptions refuses what cannot render, before any work; the CLI says so as a usage error."""

import math

import pytest

from bvhrender.errors import RenderError
from bvhrender.options import RenderOptions, parse_color, parse_size
from test_cli import WALK, run


@pytest.mark.parametrize(
    "field, value",
    [("fps", math.inf), ("fps", 1e-6), ("fps", 0.0), ("distance", 0.0), ("distance", -3.0),
     ("distance", math.nan), ("azimuth", math.nan), ("elevation", math.inf), ("width", 8),
     ("style", "blobs"), ("preset", "fastest"), ("crf", 60), ("msaa", 3), ("color", "#12")],
)
def test_bad_values_are_refused(field, value):
    with pytest.raises(RenderError):
        RenderOptions(**{field: value})


def test_colours_and_sizes():
    assert parse_color("#fff") == (1.0, 1.0, 1.0)
    assert parse_color("Black") == (0.0, 0.0, 0.0)
    assert parse_size(" 640 x 480 ") == (640, 480)
    with pytest.raises(RenderError):
        parse_size("640by480")
    assert RenderOptions().replace(fps=30.0).fps == 30.0
    with pytest.raises(TypeError):
        RenderOptions().replace(frames_per_second=30)


@pytest.mark.parametrize("args", [["--fps", "inf"], ["--distance", "0"], ["--azimuth", "nan"], ["--size", "8x8"]])
def test_cli_usage_errors_exit_2_in_one_line(tmp_path, args):
    result = run(WALK, "-o", tmp_path / "x.mp4", *args)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr and "Error:" in result.stderr
    assert not list(tmp_path.iterdir())
