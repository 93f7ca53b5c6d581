"""The built-in bitmap font: mask geometry, glyph identity, in-place drawing and clipping."""

from __future__ import annotations

import numpy as np
import pytest

from bvhrender.font import ADVANCE, GLYPH_H, GLYPH_W, LINE_HEIGHT, draw_text, text_mask


def test_mask_sizes():
    assert text_mask("A").shape == (GLYPH_H, GLYPH_W)
    assert text_mask("frame 12").shape == (GLYPH_H, 8 * ADVANCE - 1)
    assert text_mask("ab\nc").shape == (2 * LINE_HEIGHT - 1, 2 * ADVANCE - 1)
    assert text_mask("Ab", scale=3).shape == (3 * GLYPH_H, 3 * (2 * ADVANCE - 1))
    assert text_mask("").shape == (GLYPH_H, 0)
    mask = text_mask("Hi")
    assert mask.dtype == np.float32 and set(np.unique(mask)) <= {0.0, 1.0}


def test_scale_repeats_pixels():
    assert np.array_equal(text_mask("7", 2), text_mask("7").repeat(2, 0).repeat(2, 1))
    with pytest.raises(ValueError):
        text_mask("x", 0)


def test_every_printable_glyph_is_distinct_and_digits_have_ink():
    glyphs = [text_mask(chr(c)).tobytes() for c in range(33, 127)]
    assert len(set(glyphs)) == len(glyphs)
    assert not text_mask(" ").any()
    for d in "0123456789":
        assert text_mask(d).sum() >= 10


def test_latin1_is_covered_and_every_glyph_distinct():
    """Captions are people's prompts: accents and Latin-1 signs draw as themselves."""
    codes = [c for c in range(33, 256) if c < 127 or (c > 160 and c != 0xAD)]  # soft hyphen draws as "-"
    glyphs = {chr(c): text_mask(chr(c)).tobytes() for c in codes}
    assert len(set(glyphs.values())) == len(glyphs)
    box = text_mask("\u4e2d").tobytes()
    assert box not in glyphs.values()
    assert np.array_equal(text_mask("\u00ad"), text_mask("-")) and not text_mask("\u00a0").any()
    # an accented letter is its base letter's ink under an accent
    e, e_acute = text_mask("e"), text_mask("\u00e9")
    assert np.array_equal(e_acute[2:], e[2:]) and e_acute[:2].any() and not e[:2].any()


def test_unknown_characters_draw_a_box():
    box = text_mask("\u4e2d")
    assert box.shape == (GLYPH_H, GLYPH_W)
    assert box[0].all() and box[6].all() and box[:7, 0].all() and box[:7, -1].all()
    assert np.array_equal(text_mask("\t"), box)


def test_letters_beyond_latin1_draw_as_the_letter_they_are_built_on():
    """Central European names and prompts: an accent Latin-1 lacks goes, the letter stays; what
    is like no covered letter (a CJK character, the euro sign) is still a box."""
    assert np.array_equal(text_mask("Dvořák, Łódź, Kraków, Gdańsk, Erdős"),
                          text_mask("Dvorák, Lódz, Kraków, Gdansk, Erdos"))
    assert np.array_equal(text_mask("\u20ac"), text_mask("\u4e2d"))


def test_descenders_below_the_baseline():
    assert text_mask("g")[7:].any() and not text_mask("a")[7:].any()


def test_draw_changes_exactly_the_glyph_pixels():
    image = np.full((20, 30, 3), 100, np.uint8)
    draw_text(image, "Hi", 3, 4, color=(255, 0, 10), shadow=False)
    mask = text_mask("Hi") > 0
    expected = np.zeros((20, 30), bool)
    expected[4 : 4 + mask.shape[0], 3 : 3 + mask.shape[1]] = mask
    assert (image[expected] == (255, 0, 10)).all()
    assert (image[~expected] == 100).all()


def test_shadow_is_dark_and_offset_by_one_font_pixel():
    image = np.full((30, 30, 3), 200, np.uint8)
    draw_text(image, "I", 2, 2, scale=2)
    mask = text_mask("I", 2) > 0
    text = np.zeros((30, 30), bool)
    text[2 : 2 + mask.shape[0], 2 : 2 + mask.shape[1]] = mask
    shadow = np.zeros((30, 30), bool)
    shadow[4 : 4 + mask.shape[0], 4 : 4 + mask.shape[1]] = mask
    assert (image[text] == 255).all()
    assert (image[shadow & ~text] == 0).all()
    assert (image[~text & ~shadow] == 200).all()


def test_rgba_keeps_alpha():
    image = np.zeros((12, 12, 4), np.uint8)
    image[..., 3] = 77
    draw_text(image, "#", 0, 0)
    assert image[..., :3].any() and (image[..., 3] == 77).all()


@pytest.mark.parametrize("x, y", [(-4, -3), (25, 15), (-100, 0), (0, 100), (28, -8)])
def test_clipping_at_the_borders(x, y):
    image = np.zeros((20, 30, 3), np.uint8)
    draw_text(image, "Clip 0123\nline two", x, y, scale=2)
    big = np.zeros((220, 230, 3), np.uint8)
    draw_text(big, "Clip 0123\nline two", x + 100, y + 100, scale=2)
    assert np.array_equal(image, big[100:120, 100:130])  # the visible part, exactly


def test_rejects_wrong_images():
    with pytest.raises(ValueError):
        draw_text(np.zeros((5, 5), np.uint8), "x", 0, 0)
    with pytest.raises(ValueError):
        draw_text(np.zeros((5, 5, 3), np.float32), "x", 0, 0)


def test_typographic_punctuation_draws_as_the_sign_it_stands_for():
    """Prompts carry curly quotes, dashes and ellipses: none of them is a box, and a caption keeps
    its length."""
    assert np.array_equal(text_mask("a person’s “slow” walk – then — a turn"),
                          text_mask("a person's \"slow\" walk - then - a turn"))
    ellipsis = text_mask("…")
    assert ellipsis.shape == (GLYPH_H, GLYPH_W) and ellipsis[6].sum() == 3 and ellipsis.sum() == 3
