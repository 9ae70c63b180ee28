"""Unit conversions vrr makes at its boundaries, each constant written once.

Angles are carried in radians inside the numerics and in arcminutes at the interfaces
(``pitch_arcmin``): one pixel of the RAYS calibration is 0.5′, 120 px per degree.
"""

from __future__ import annotations

import math

__all__ = ["ARCMIN_RAD"]

#: Radians per arcminute.
ARCMIN_RAD = math.pi / (180.0 * 60.0)
