"""Argument checks shared by vrr's public entry points.

Each returns the value as a Python float (or raises ``ValueError`` naming the parameter, the bad
value and what is allowed), so callers validate and convert in one line.
"""

from __future__ import annotations

import math

__all__ = ["finite", "positive", "non_negative"]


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
