"""A global tone mapping for HDR scenes in physical units (night scenes with lamps and veils).

``tone="photographic"`` of :func:`vrr.io.png.to_display`: Reinhard et al.'s (2002, "Photographic
tone reproduction for digital images", SIGGRAPH) global operator on luminance, with a stated
adapting luminance ``L_a`` (cd/m²)::

    L_s = (key / L_a) · L          key = 0.18 (a mid-grey at L_a shows as 18 % of white)
    L_d = L_s / (1 + L_s)          colours scaled by L_d / L, so hues are kept

One curve for the whole image (global): a veil of a tenth of ``L_a`` shows at about 2 % of
white over a darker background, so a veil around a lamp stays visible and nothing local
flattens it away; light sources compress smoothly towards white instead of clipping. ``L_a``
is stated: given, or the log-average luminance of the image (Reinhard's choice), which the
caller prints. The same ``L_a`` over several images keeps them comparable (the night figure
uses the unblurred scene's).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from vrr.checks import positive
from vrr.optics.pupil_size import luminance_cd_m2

__all__ = ["photographic", "log_average_cd_m2", "KEY", "NIGHT_ADAPTING_CD_M2"]

#: Reinhard's key: the display value of the adapting luminance.
KEY = 0.18
#: The stated adapting luminance for scenes in cd/m² (``vrr simulate``'s default, the night
#: figure's): lit road surfaces under class M road lighting are 0.5-2 cd/m². A log-average would
#: follow the 0.003 cd/m² night sky and turn every veil white.
NIGHT_ADAPTING_CD_M2 = 1.0
#: Floor of the log-average (cd/m²), so a black pixel does not send it to zero.
_FLOOR_CD_M2 = 1e-4


def log_average_cd_m2(rgb: npt.ArrayLike) -> float:
    """Reinhard's log-average luminance ``exp(mean(ln(max(Y, 1e-4))))``, cd/m²."""
    y = luminance_cd_m2(rgb)
    return float(np.exp(np.mean(np.log(np.maximum(y, _FLOOR_CD_M2)))))


def photographic(rgb: npt.ArrayLike, adapting_cd_m2: float, *,
                 key: float = KEY) -> npt.NDArray[np.float64]:
    """Linear HDR ``(H, W, 3)`` (cd/m²) → display-linear values (module notes).

    The luminance maps into ``[0, 1)``; a saturated colour's strongest channel may exceed 1,
    which the sRGB encoding then holds at white.
    """
    image = np.maximum(np.asarray(rgb, dtype=np.float64), 0.0)
    scale = positive(key, "key") / positive(adapting_cd_m2, "adapting_cd_m2")
    y = luminance_cd_m2(image)
    ys = scale * y
    ratio = np.divide(ys / (1.0 + ys), y, out=np.zeros_like(y), where=y > 0.0)
    return image * ratio[..., None]
