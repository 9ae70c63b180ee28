"""One memory guard for all of vrr: work is estimated and refused before anything is allocated.

Every large computation (a PSF, a layered simulation) estimates its peak working memory and
calls :func:`require` first. The budget is :data:`MEMORY_FRACTION` of the memory the operating
system says is available now (``psutil.virtual_memory().available``), or the number of GiB in
the environment variable :data:`ENV_BUDGET_GB` (``VRR_MEMORY_GB=4``): set it where several
vrr processes share one machine, or to refuse big work early on a large one.

A refusal is a :class:`MemoryBudgetError`, which is both a ``MemoryError`` (what happened) and a
``ValueError`` (the arguments ask for too much: the command line prints it as one line), and
its message gives the size, the budget and what to change.
"""

from __future__ import annotations

import os

__all__ = [
    "ENV_BUDGET_GB",
    "MEMORY_FRACTION",
    "MemoryBudgetError",
    "available_bytes",
    "budget_bytes",
    "require",
]

#: Fraction of the available memory one computation may plan to use.
MEMORY_FRACTION = 0.8
#: Environment variable that sets the budget in GiB instead.
ENV_BUDGET_GB = "VRR_MEMORY_GB"

_GIB = float(1 << 30)


class MemoryBudgetError(MemoryError, ValueError):
    """The planned work needs more memory than the budget (:func:`budget_bytes`)."""


def available_bytes() -> int:
    """Memory the operating system can give without swapping, bytes (psutil)."""
    import psutil  # a well-kept, cross-platform reading of MemAvailable and its kin

    return int(psutil.virtual_memory().available)


def budget_bytes() -> float:
    """The memory one computation may use: ``$VRR_MEMORY_GB`` GiB, else 80 % of what is free.

    Raises
    ------
    ValueError
        If ``VRR_MEMORY_GB`` is set but is not a number > 0.
    """
    text = os.environ.get(ENV_BUDGET_GB, "").strip()
    if text:
        try:
            gib = float(text)
        except ValueError:
            gib = float("nan")
        if not gib > 0.0 or gib == float("inf"):
            raise ValueError(f"{ENV_BUDGET_GB} must be a number of GiB > 0, got {text!r}")
        return gib * _GIB
    return MEMORY_FRACTION * available_bytes()


def require(bytes_needed: float, what: str, advice: str) -> None:
    """Refuse work that would need more than :func:`budget_bytes`, before allocating it.

    Parameters
    ----------
    bytes_needed : float
        Estimated peak working memory of the work, bytes.
    what : str
        The work, for the message (``"this PSF (fft, 2001 px field x 3 sub-samples)"``).
    advice : str
        What the user can change to need less (``"use a smaller image"``).

    Raises
    ------
    MemoryBudgetError
        With the size, the budget and ``advice``.
    """
    budget = budget_bytes()
    if bytes_needed > budget:
        source = (
            f"{ENV_BUDGET_GB}" if os.environ.get(ENV_BUDGET_GB, "").strip()
            else f"{MEMORY_FRACTION:.0%} of the memory available now"
        )
        raise MemoryBudgetError(
            f"{what} needs about {bytes_needed / _GIB:.1f} GiB of working memory, more than "
            f"the {budget / _GIB:.1f} GiB budget ({source}); {advice}"
        )
