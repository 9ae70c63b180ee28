"""An EXR's frame as a person sees it: its layers simulated with its margin, the frame returned.

``vrr simulate`` and every ``vrr sweep`` frame call :func:`simulate_frame`, so a sweep frame is
the command's frame to the bit. The arrays :func:`vrr.read_layers` returns cover the EXR's data
window (the frame plus the overscan margin ``vrr render`` adds); the margin is passed to
:func:`vrr.simulate` as ``overscan_px``, so it is blurred with the frame, the border warning
counts from the data window's edge, and the engine works only within blur reach of the frame.
Simulating the whole data window and cropping afterwards is *not* the same: where the
background hidden behind a blurred occluder is filled (no behind layer), the fill is computed
over a different window, which moved frame pixels by up to 0.07 (linear) on the road.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from vrr.io.exr_file import ExrWindow
from vrr.optics.eye import Eye

__all__ = ["simulate_frame"]


def simulate_frame(
    layers: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]],
    window: ExrWindow,
    eye: Eye,
    *,
    focus_distance_m: float,
    **options,
) -> npt.NDArray[np.float32]:
    """What ``eye`` sees of the frame of an EXR read by ``vrr.read_layers(path, with_window=True)``.

    Parameters
    ----------
    layers : list of (rgb, depth_m)
        The data window's layers, front to back (the first is the visible surface, the rest are
        passed as ``behind``; pass ``layers[:1]`` to ignore them).
    window : vrr.io.exr.ExrWindow
        Where the frame (display window) lies in the arrays.
    eye : vrr.Eye
        The eye.
    focus_distance_m : float
        Where it tries to focus, m.
    **options
        Any other :func:`vrr.simulate` keyword (``pitch_arcmin``, ``step_dpt``, ``max_dpt``, ...)
        except ``behind`` and ``overscan_px``, which come from ``layers`` and ``window``.

    Returns
    -------
    (window.height, window.width, 3) float32
        The frame, linear HDR.
    """
    from vrr.layered.pipeline import simulate

    for name in ("behind", "overscan_px"):
        if name in options:
            raise ValueError(f"simulate_frame takes {name} from layers and window; got {name}=")
    rgb, depth = layers[0]
    margin = window.overscan_px
    result = simulate(rgb, depth, eye, focus_distance_m=focus_distance_m,
                      behind=list(layers[1:]), overscan_px=margin, **options)
    # simulate returns the data window less ``margin`` on every side; the frame sits in it at
    # (y, x) - margin (a margin wider on some sides than others is kept there)
    return result[window.y - margin : window.y - margin + window.height,
                  window.x - margin : window.x - margin + window.width]
