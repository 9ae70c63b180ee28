"""Argument checks shared by vrr's public entry points.

Each returns the value as a Python float (or raises ``ValueError`` naming the parameter, the bad
value and what is allowed), so callers validate and convert in one line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ["finite", "positive", "non_negative", "parse_focus"]


def finite(value: object, name: str) -> float:
    """``value`` as a finite float; strings and booleans are not numbers here."""
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def positive(value: object, name: str) -> float:
    """``value`` as a finite float > 0."""
    number = finite(value, name)
    if number <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def non_negative(value: object, name: str) -> float:
    """``value`` as a finite float >= 0."""
    number = finite(value, name)
    if number < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return number


def parse_focus(text: str, targets: Mapping[str, float], *, name: str = "--focus") -> float:
    """A focus distance in metres from ``"0.45"``, ``"inf"`` or a named target.

    Parameters
    ----------
    text : str
        Metres, ``inf``/``infinity``, or a key of ``targets`` (e.g. ``20/160``).
    targets : mapping
        Named targets of the scene or EXR, name -> distance in metres.
    name : str
        The option or field named in error messages.
    """
    key = text.strip()
    if key in targets:
        return float(targets[key])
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
    return value
