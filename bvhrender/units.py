"""One scale for clips in different units (a metres capture beside a centimetres one): the
factor that brings a clip to the first clip's units, by the unit each figure's height suggests
(``info.guess_units``) where both suggest a known one, else by the figures' heights.

Pure arithmetic: ``Scene`` multiplies each clip's positions by its factor, so everything drawn,
and every distance given (``--distance``, ``--floor``), is in the first clip's units.
"""

from __future__ import annotations

from .info import guess_units

METRES = {"metres": 1.0, "inches": 0.0254, "centimetres": 0.01, "millimetres": 0.001}
_SAME = 2.0  # heights within this ratio are one unit (a child beside an adult), not two


def factor(first_height: float, height: float) -> tuple[float, str | None]:
    """The factor taking a figure ``height`` tall to the units of one ``first_height`` tall, and
    how it was found (None: no rescale, the clips share a unit)."""
    a, b = guess_units(first_height), guess_units(height)
    if a == b:
        return 1.0, None
    if a in METRES and b in METRES:
        return METRES[b] / METRES[a], f"{b} to {a}"
    ratio = first_height / height if height > 0 and first_height > 0 else 1.0
    if 1 / _SAME < ratio < _SAME:
        return 1.0, None
    return ratio, "by figure height"
