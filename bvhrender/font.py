"""A built-in 5x9 bitmap font for frame labels, so no system font is ever needed.

Each glyph is 5 pixels wide and 9 tall: rows 0-6 above the baseline (capitals and digits),
rows 7-8 for descenders. Glyphs sit in 6x10 cells (one blank column and row between them).
Latin-1 is covered (printable ASCII 32-126 and 160-255, so captions in most Western European
languages read right), and so is the typographic punctuation prompts are full of (curly quotes,
dashes, the ellipsis); a letter built on a Latin-1 one (ř, ő, ą) or like one (ł) draws as that
letter, and any other character as a hollow box. Accented letters are built from their base
letter and an accent: a capital squeezed to five rows under a one-row accent, a small letter
under a two-row one.
"""

from __future__ import annotations

import unicodedata

import numpy as np

GLYPH_W, GLYPH_H = 5, 9
ADVANCE, LINE_HEIGHT = GLYPH_W + 1, GLYPH_H + 1

# One 9-character word per glyph, in code order from the space (32). Each character is one row,
# top first: a base-32 digit whose five bits are the row's pixels, most significant bit leftmost.
_TABLE = (
    "000000000 444440400 aaa000000 aavavaa00 4fke5u400 op248j300 cik8lid00 448000000 "  #  !"#$%&'
    "248884200 842224800 04lel4000 044v44000 00000cc48 000v00000 00000cc00 01248g000 "  # ()*+,-./
    "ehjlphe00 4c4444e00 eh1248v00 v2421he00 26aiv2200 vgu11he00 68guhhe00 v12488800 "  # 01234567
    "ehhehhe00 ehhf12c00 0cc0cc000 0cc0cc480 248g84200 00v0v0000 842124800 eh1240400 "  # 89:;<=>?
    "eh1dlle00 ehhvhhh00 uhhuhhu00 ehggghe00 sihhhis00 vgguggv00 vgguggg00 ehgnhhf00 "  # @ABCDEFG
    "hhhvhhh00 e44444e00 72222ic00 hikokih00 ggggggv00 hrllhhh00 hhpljhh00 ehhhhhe00 "  # HIJKLMNO
    "uhhuggg00 ehhhlid00 uhhukih00 fgge11u00 v44444400 hhhhhhe00 hhhhha400 hhhllla00 "  # PQRSTUVW
    "hha4ahh00 hha444400 v1248gv00 e88888e00 0g8421000 e22222e00 4ah000000 0000000v0 "  # XYZ[\]^_
    "842000000 00e1fhf00 ggmphhu00 00egghe00 11djhhf00 00ehvge00 698s88800 00fhhhf1e "  # `abcdefg
    "ggmphhh00 40c444e00 2062222ic ggikoki00 c44444e00 00qllll00 00mphhh00 00ehhhe00 "  # hijklmno
    "00uhhhugg 00fhhhf11 00mpggg00 00fge1u00 88s889600 00hhhjd00 00hhha400 00hhlla00 "  # pqrstuvw
    "00ha4ah00 00hhhhf1e 00v248v00 344844300 444444400 o44244o00 008l20000 "  # xyz{|}~
)
_UNKNOWN = "vhhhhhv00"  # a hollow box

# Latin-1 signs and letters with no base letter to build on, 160-255, in the same encoding.
_SIGNS = {
    "\u00a0": "000000000", "¡": "040444440", "¢": "04fkkf400", "£": "698s88v00", "¤": "0heaeh000",
    "¥": "hhav4v400", "¦": "444044400", "§": "fgehe1u00", "¨": "a00000000", "©": "ehnlnhe00",
    "ª": "e1fhf0v00", "«": "005aka500", "¬": "0000v1000", "\u00ad": "000v00000", "®": "ehtrlhe00",
    "¯": "v00000000", "°": "4a4000000", "±": "04v40v000", "²": "c24e00000", "³": "c2c2c0000",
    "´": "240000000", "µ": "00hhhjdgg", "¶": "fttd55500", "·": "000400000", "¸": "000000048",
    "¹": "4c4e00000", "º": "ehhe0v000", "»": "00ka5ak00", "¼": "ghi49j710", "½": "ghi4b1270",
    "¾": "o9q49j710", "¿": "04048ghe0", "Æ": "fkkukkn00", "Ð": "sihthis00", "×": "0ha4ah000",
    "Ø": "fjlllpu00", "Þ": "guhhugg00", "ß": "ehhihhmg0", "æ": "00a5fkb00", "ð": "k8k2fhe00",
    "÷": "040v04000", "ø": "00fjlpu00", "þ": "gguhhhugg",
}
# Accents: (one row over a capital, two rows over a small letter).
_ACCENTS = {
    "grave": ("8", "84"), "acute": ("2", "24"), "circumflex": ("e", "4a"), "tilde": ("b", "dm"),
    "diaeresis": ("a", "0a"), "ring": ("4", "ea"), "cedilla": None,
}
_ACCENTED = {
    "grave": "ÀÈÌÒÙàèìòù", "acute": "ÁÉÍÓÚÝáéíóúý", "circumflex": "ÂÊÎÔÛâêîôû", "tilde": "ÃÑÕãñõ",
    "diaeresis": "ÄËÏÖÜäëïöüÿ", "ring": "Åå", "cedilla": "Çç",
}
_CAPITAL_ROWS = (0, 1, 3, 4, 6)  # the rows of a capital kept under an accent


def _decode(words: list[str]) -> np.ndarray:
    """Base-32 row words to a (len(words), 9, 5) float32 array of 0/1 coverage."""
    rows = np.array([[int(c, 32) for c in w] for w in words], dtype=np.uint8)
    bits = (rows[..., None] >> np.arange(GLYPH_W - 1, -1, -1, dtype=np.uint8)) & 1
    return bits.astype(np.float32)


def _accented(letter: str, accent: str, ascii_words: list[str]) -> str:
    """The glyph word of ``letter`` (an accented Latin-1 letter) from its base and its accent."""
    base = unicodedata.normalize("NFD", letter)[0]
    word = ascii_words[ord(base) - 32]
    if accent == "cedilla":
        return word[:7] + "48"
    over = _ACCENTS[accent]
    if base.isupper():
        return over[0] + "0" + "".join(word[r] for r in _CAPITAL_ROWS) + word[7:]
    return over[1] + word[2:]


def _latin1_words(ascii_words: list[str]) -> list[str]:
    """Glyph words for 160..255, in code order."""
    made = dict(_SIGNS)
    for accent, letters in _ACCENTED.items():
        made.update({c: _accented(c, accent, ascii_words) for c in letters})
    return [made[chr(code)] for code in range(160, 256)]


# Typographic punctuation (what a word processor or a language model writes for quotes and
# dashes) drawn as the ASCII sign it stands for, and the ellipsis as three dots in one cell, so
# that a caption keeps its length.
_LOOKALIKES = dict(zip("‘’‚‛“”„‟‐‑‒–—―−łŁđĐıħĦ", "'','\"\"\"\"-------lLdÐihH"))
_ELLIPSIS = "000000l00"

# Index 0..94 is ASCII 32..126, 95..190 is 160..255, 191 the ellipsis and 192 the box for
# everything else.
_ASCII = _TABLE.split()
_GLYPHS = _decode(_ASCII + _latin1_words(_ASCII) + [_ELLIPSIS, _UNKNOWN])
assert _GLYPHS.shape == (193, GLYPH_H, GLYPH_W)
_ELLIPSIS_INDEX, _BOX = 191, 192


def _glyph_index(char: str, decomposed: bool = False) -> int:
    """The glyph of ``char``; a letter beyond Latin-1 built on one it covers (Dvořák's ř, Łódź's
    ź) draws as that letter, not as a box (the accent goes)."""
    code = ord(_LOOKALIKES.get(char, char))
    if 32 <= code <= 126:
        return code - 32
    if 160 <= code <= 255:
        return code - 160 + 95
    if char == "…":
        return _ELLIPSIS_INDEX
    base = unicodedata.normalize("NFKD", char)[:1]
    return _BOX if decomposed or base in ("", char) else _glyph_index(base, True)


def _line_mask(line: str) -> np.ndarray:
    """One line at scale 1: glyphs side by side with a blank column between them."""
    if not line:
        return np.zeros((GLYPH_H, 0), np.float32)
    codes = np.array([_glyph_index(c) for c in line])
    cells = np.zeros((len(line), GLYPH_H, ADVANCE), np.float32)
    cells[:, :, :GLYPH_W] = _GLYPHS[codes]
    return cells.transpose(1, 0, 2).reshape(GLYPH_H, -1)[:, :-1]


def text_mask(text: str, scale: int = 1) -> np.ndarray:
    """Coverage (0..1) of ``text`` as an (h, w) float32 array; ``\\n`` starts a new line.

    Each font pixel becomes a ``scale`` x ``scale`` block. Width is that of the longest line;
    a line is 9 pixels tall (descenders included) with one blank row between lines.
    """
    if scale < 1:
        raise ValueError(f"scale must be at least 1, not {scale}")
    lines = [_line_mask(line) for line in text.split("\n")]
    width = max(m.shape[1] for m in lines)
    mask = np.zeros((len(lines) * LINE_HEIGHT - 1, width), np.float32)
    for i, m in enumerate(lines):
        mask[i * LINE_HEIGHT : i * LINE_HEIGHT + GLYPH_H, : m.shape[1]] = m
    if scale > 1:
        mask = mask.repeat(scale, axis=0).repeat(scale, axis=1)
    return mask


def _blend(image: np.ndarray, alpha: np.ndarray, x: int, y: int, color: np.ndarray) -> None:
    """Mix ``color`` into ``image``'s RGB at (x, y) by ``alpha``, clipped to the image."""
    h, w = image.shape[:2]
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + alpha.shape[1], w), min(y + alpha.shape[0], h)
    if x0 >= x1 or y0 >= y1:
        return
    a = alpha[y0 - y : y1 - y, x0 - x : x1 - x, None]
    region = image[y0:y1, x0:x1, :3]
    region[...] = np.rint(region * (1.0 - a) + color * a).astype(np.uint8)


def draw_text(
    image: np.ndarray,
    text: str,
    x: int,
    y: int,
    color: tuple[int, int, int] = (255, 255, 255),
    scale: int = 1,
    shadow: bool = True,
) -> None:
    """Draw ``text`` in place on an (H, W, 3|4) uint8 image with its top-left corner at (x, y).

    Anything outside the image is clipped, so labels may run off an edge. ``shadow`` first
    draws the text in black one font pixel down and right, which keeps it legible on any
    background. An alpha channel, if present, is left as it is.
    """
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
        raise ValueError(f"draw_text needs an (H, W, 3|4) uint8 image, not {image.dtype} {image.shape}")
    mask = text_mask(text, scale)
    if shadow:
        _blend(image, mask, x + scale, y + scale, np.zeros(3, np.float32))
    _blend(image, mask, x, y, np.asarray(color, np.float32))
