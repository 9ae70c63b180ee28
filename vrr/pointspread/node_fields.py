"""The fields of one :func:`~vrr.pointspread.psf_rgb` set's wavelengths, and the PSFs on them.

A set's wavelength nodes are summed on one field, the largest any of them plans for (the
chromatic defocus and the diffraction halo both change with ``λ``). A wave PSF's cost grows
as its field's area (the pupil samples and the transform are sized by the field,
:func:`vrr.pointspread.wave.plan_wave`), so on that shared field a node whose own blur is
smaller pays for the largest. :func:`node_psfs` computes such a node on its own automatic
field and embeds it, centred and zero-padded, in the shared one when

* its field is set by its geometric spread: the halo margin is at most
  :data:`OWN_FIELD_MAX_HALO_SHARE` of its planned radius
  (:func:`~vrr.pointspread.engine.planned_halo_share`). Where the halo sets the field (a
  small blur), the light between its own field's edge and the shared one's is its halo's,
  0.5-0.8 % of it at the default tolerance, and the set would lose it;
* and the light its own field leaves outside, measured (Parseval over the pupil), is at most
  :data:`OWN_FIELD_MAX_OUTSIDE`; else the node is computed again on the shared field.

So each node taken on its own field loses at most :data:`OWN_FIELD_MAX_OUTSIDE` of its light,
and the set, renormalised, differs from the shared-field set by at most twice that in L1
(``Σ w_k · 2 outside_k``, the weights summing to 1). Every other node, and every node when
``size_px`` is given, is computed on the shared field, grown (all of them again) until none
leaves more than the tolerance outside, as before.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from vrr.pointspread.engine import (
    MAX_GROWTH,
    grown_field_px,
    planned_field_px,
    planned_halo_share,
)
from vrr.pointspread.request import PSFInfo, PSFRequest

__all__ = ["node_psfs", "embed", "fit", "OWN_FIELD_MAX_HALO_SHARE", "OWN_FIELD_MAX_OUTSIDE"]

#: A node is tried on its own field only when its planned halo margin is at most this share of
#: its planned radius (measured at the default tolerance: keratoconus 0.1-0.15, leaving
#: 0.08-0.12 % outside its own field; the 4 mm emmetrope and typical 6 mm eye near focus
#: 0.25-1, leaving 0.3-0.8 %, most of which the shared field holds).
OWN_FIELD_MAX_HALO_SHARE = 0.2
#: ... and kept only if it leaves at most this fraction of its light outside its own field:
#: the set then moves by at most twice this in L1 (measured on keratoconus, 0-2 D: 4e-4).
OWN_FIELD_MAX_OUTSIDE = 1.5e-3

Compute = Callable[[PSFRequest], tuple[np.ndarray, PSFInfo]]


def node_psfs(requests: Sequence[PSFRequest], compute: Compute
              ) -> list[tuple[np.ndarray, PSFInfo]]:
    """Each request's PSF and info, all on one field (the module notes say which on their own).

    Parameters
    ----------
    requests : sequence of PSFRequest
        A set's wavelength nodes, all with the same ``size_px`` and tolerance.
    compute : callable
        Evaluates one request (:func:`vrr.pointspread.compute_psf`, uncached).

    Returns
    -------
    list of (ndarray, PSFInfo)
        In the order of ``requests``; every image ``(n, n)`` float64 with the set's side ``n``
        (``size_px`` if given), each summing to 1; ``info.size_px`` is the field the node was
        computed on.
    """
    if requests[0].size_px is not None:
        return [compute(request) for request in requests]
    planned = [planned_field_px(request) for request in requests]
    field = max(planned)
    done: dict[int, tuple[np.ndarray, PSFInfo]] = {}
    for i, (request, own) in enumerate(zip(requests, planned, strict=True)):
        if own < field and planned_halo_share(request) <= OWN_FIELD_MAX_HALO_SHARE:
            image, info = compute(request.replace(size_px=own))
            if info.energy_outside <= OWN_FIELD_MAX_OUTSIDE:
                done[i] = image, info
    shared = [i for i in range(len(requests)) if i not in done]
    tol = requests[0].tolerance
    for attempt in range(MAX_GROWTH + 1):
        results = [compute(requests[i].replace(size_px=field)) for i in shared]
        worst = max(info.energy_outside for _, info in results)
        if worst <= tol or attempt == MAX_GROWTH:
            break
        field = grown_field_px(field, worst, tol)
    done.update(zip(shared, results, strict=True))
    return [(embed(done[i][0], field), done[i][1]) for i in range(len(requests))]


def embed(image: np.ndarray, n: int) -> np.ndarray:
    """``image`` (odd side ``<= n``) centred in an ``n × n`` field of zeros (itself if ``n``)."""
    m = image.shape[-1]
    if m > n:
        raise ValueError(f"a {m} px PSF does not fit in a {n} px field")
    return fit(image, n)


def fit(image: np.ndarray, n: int) -> np.ndarray:
    """``image`` (odd sides, any leading axes) centred in an ``n × n`` field: the central
    ``n × n`` of a larger one (a view), a smaller one zero-padded, itself if its side is ``n``."""
    m = image.shape[-1]
    if m >= n:
        lo = (m - n) // 2
        return image if m == n else image[..., lo : lo + n, lo : lo + n]
    out = np.zeros((*image.shape[:-2], n, n), dtype=image.dtype)
    lo = (n - m) // 2
    out[..., lo : lo + m, lo : lo + m] = image
    return out
