"""Argument checks shared by vrr's public entry points: each written once, with one wording.

Each validator returns the value converted (a Python ``float``, ``int`` or ``str``) or raises
``ValueError`` naming the parameter, the bad value and what is allowed, so a caller validates
and converts in one line::

    pupil = positive(pupil_diameter_mm, "pupil_diameter_mm")
    size = integer(size_px, "size_px", minimum=1, odd=True)

Strings and booleans are never numbers here: ``"0.5"`` is refused by :func:`finite`, ``True`` by
:func:`integer` (a command line converts its text before calling vrr).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping

import numpy as np

__all__ = [
    "finite",
    "positive",
    "non_negative",
    "at_least",
    "fraction",
    "integer",
    "one_of",
    "boolean",
    "parse_focus",
    "pupil_diameter",
    "focus_distance",
    "pixel_pitch",
    "PUPIL_RANGE_MM",
    "NEAREST_FOCUS_M",
    "MAX_PITCH_ARCMIN",
    "MAX_FRAME_PX",
    "MAX_LAYERS",
]

#: Pupil diameters vrr takes, mm. A human pupil spans about 2 mm in bright light to 8 mm dark
#: adapted in the young (Watson & Yellott 2012, J. Vis. 12(10):12, 1.5-9 mm over their data);
#: outside 1-10 mm a value is a unit slip (metres, micrometres) or no eye at all.
PUPIL_RANGE_MM = (1.0, 10.0)
#: Nearest distance an eye can be asked to focus at, m: 20 D, beyond the largest amplitude of
#: accommodation of any age (Hofstetter's maximum 25 - 0.4 age is 25 D at birth, 18.5 - 0.3 age
#: the average: 15.5 D at 10); nearer, the blur planes' PSFs outgrow any image.
NEAREST_FOCUS_M = 0.05
#: Coarsest pixel pitch vrr takes, arcmin: a 10′ pixel already holds a whole stroke of a 20/200
#: letter, and vrr's PSFs and planes are sized for the eye's resolution (0.5′, RAYS).
MAX_PITCH_ARCMIN = 10.0
#: Largest frame side vrr renders, px: twice an 8K display's 7680 px (at 0.5′ a 16384 px frame
#: already spans 137°, past where the eye sees at 0.5′ by far).
MAX_FRAME_PX = 16384
#: Most depth-peeled layers vrr renders: each is a whole render pass as long as the first, and a
#: pixel rarely has more than two or three surfaces that blur can reveal.
MAX_LAYERS = 8


def _as_float(value: object, name: str) -> float:
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None


def finite(value: object, name: str) -> float:
    """``value`` as a finite float; strings and booleans are not numbers here."""
    number = _as_float(value, name)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def positive(value: object, name: str, *, allow_inf: bool = False) -> float:
    """``value`` as a float > 0: finite, or also ``inf`` with ``allow_inf`` (a distance)."""
    if allow_inf:
        number = _as_float(value, name)
        if not number > 0.0:  # also refuses NaN
            raise ValueError(f"{name} must be > 0 (inf allowed), got {value!r}")
        return number
    number = finite(value, name)
    if number <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def pupil_diameter(value: object, name: str) -> float:
    """``value`` as a pupil diameter in mm within :data:`PUPIL_RANGE_MM` (a human pupil)."""
    number = positive(value, name)
    low, high = PUPIL_RANGE_MM
    if not low <= number <= high:
        raise ValueError(f"{name} must be a human pupil diameter in [{low:g}, {high:g}] mm, "
                         f"got {value!r}")
    return number


def focus_distance(value: object, name: str) -> float:
    """``value`` as a focus distance in metres: at least :data:`NEAREST_FOCUS_M`, or ``inf``."""
    number = positive(value, name, allow_inf=True)
    if number < NEAREST_FOCUS_M:
        raise ValueError(
            f"{name} must be at least {NEAREST_FOCUS_M:g} m ({1 / NEAREST_FOCUS_M:g} D, more "
            f"than any eye accommodates) or inf, got {value!r}")
    return number


def pixel_pitch(value: object, name: str) -> float:
    """``value`` as a pixel pitch in arcmin, > 0 and at most :data:`MAX_PITCH_ARCMIN`."""
    number = positive(value, name)
    if number > MAX_PITCH_ARCMIN:
        raise ValueError(f"{name} must be at most {MAX_PITCH_ARCMIN:g} arcmin (a pixel the size "
                         f"of a 20/200 letter's stroke), got {value!r}")
    return number


def non_negative(value: object, name: str) -> float:
    """``value`` as a finite float >= 0."""
    return at_least(value, name, 0.0)


def at_least(value: object, name: str, minimum: float) -> float:
    """``value`` as a finite float >= ``minimum``."""
    number = finite(value, name)
    if number < minimum:
        raise ValueError(f"{name} must be a finite number >= {minimum:g}, got {value!r}")
    return number


def fraction(value: object, name: str, *, closed_low: bool = True) -> float:
    """``value`` as a float in ``[0, 1)`` (``(0, 1)`` with ``closed_low=False``)."""
    number = finite(value, name)
    if not (number >= 0.0 if closed_low else number > 0.0) or number >= 1.0:
        interval = "[0, 1)" if closed_low else "(0, 1)"
        raise ValueError(f"{name} must lie in {interval}, got {value!r}")
    return number


def integer(
    value: object,
    name: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    odd: bool = False,
) -> int:
    """``value`` as an int (Python or numpy integer, not bool) within the given bounds."""
    wanted = "an odd integer" if odd else "an integer"
    if minimum is not None and maximum is not None:
        wanted += f" in [{minimum}, {maximum}]"
    elif minimum is not None:
        wanted += f" >= {minimum}"
    elif maximum is not None:
        wanted += f" <= {maximum}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be {wanted}, got {value!r}")
    number = int(value)
    if (
        (minimum is not None and number < minimum)
        or (maximum is not None and number > maximum)
        or (odd and number % 2 == 0)
    ):
        raise ValueError(f"{name} must be {wanted}, got {value!r}")
    return number


def one_of(value: object, name: str, allowed: Collection[str]) -> str:
    """``value`` if it is one of ``allowed`` (strings), else a ``ValueError`` listing them."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def boolean(value: object, name: str) -> bool:
    """``value`` if it is a bool (``True``/``False``; numpy's too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def parse_focus(text: str, targets: Mapping[str, float], *, name: str = "--focus",
                focus: bool = True) -> float:
    """A focus distance in metres from ``"0.45"``, ``"inf"`` or a named target.

    Parameters
    ----------
    text : str
        Metres, ``inf``/``infinity``, or a key of ``targets`` (e.g. ``20/160``).
    targets : mapping
        Named targets of the scene or EXR, name -> distance in metres.
    name : str
        The option or field named in error messages.
    focus : bool, default True
        Where an eye focuses: at least :data:`NEAREST_FOCUS_M` (:func:`focus_distance`);
        ``False`` for an object's distance (any distance > 0).

    Examples
    --------
    >>> parse_focus("20/160", {"20/160": 0.45})
    0.45
    >>> parse_focus("inf", {})
    inf
    """
    key = text.strip()
    if key in targets:
        return focus_distance(targets[key], f"{name} {key}") if focus else float(targets[key])
    if key.lower() in ("inf", "infinity"):
        return math.inf
    try:
        value = float(key)
    except ValueError:
        known = ", ".join(targets) or "none"
        raise ValueError(
            f"{name} must be a distance in metres, 'inf' or a target name ({known}); got {text!r}"
        ) from None
    if not value > 0.0:  # also refuses NaN
        raise ValueError(f"{name} must be > 0 metres, got {text!r}")
    return focus_distance(value, name) if focus else value
