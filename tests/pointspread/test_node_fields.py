"""A set's wavelengths on their own fields (``vrr.pointspread.node_fields``).

A node whose blur is set by its geometric spread is computed on its own, smaller field and
embedded in the set's; it is kept only if its own field leaves at most
``OWN_FIELD_MAX_OUTSIDE`` of its light outside. Checked here against the engine's PSF of the
same wavelength on the set's whole field, where that light is counted pixel by pixel (not by
Parseval over the pupil, as the engine measures it), and the set against the set computed with
every node on the shared field, as it was before.
"""

from __future__ import annotations

import numpy as np
import pytest

import vrr
from vrr.pointspread import psf
from vrr.pointspread.focus_nodes import eye_nodes
from vrr.pointspread.node_fields import OWN_FIELD_MAX_OUTSIDE, embed

#: A keratoconus-like eye (−1.5 µm vertical coma over 6 mm, as the preset): the geometric
#: spread sets each node's field, and at +3 D the nodes' spreads differ by ~20 %.
CONE = vrr.Eye(vrr.Wavefront({7: -1.5, 5: 0.6, 12: -0.3}, 6.0, 555.0), chromatic="luminance")
#: A clear 4 mm chromatic eye near focus: its fields are set by the diffraction halo.
CLEAR = vrr.Eye(vrr.Wavefront({}, 4.0, 555.0), chromatic="luminance")
#: The set is a weighted sum of the engine's PSFs on the fields it reports: round-off only.
SUM_TOL = 1e-12
#: The light a node's own field leaves outside, counted on the shared field, is at most the
#: acceptance bound plus what the Parseval measurement and the pixel count differ by (the
#: pixel integration's filter spreads ~1e-5 of the light over the field's edge).
COUNT_SLACK = 5e-5


def _set(eye: vrr.Eye, defocus: float, **options):
    kernels, infos = vrr.psf_rgb(eye, defocus_dpt=defocus, n_wavelengths=1, cache=False,
                                 return_info=True, **options)
    wavelengths, weights = (row[0] for row in eye_nodes(eye, defocus, 1, 1))
    assert [info.wavelength_nm for info in infos[0]] == [float(lam) for lam in wavelengths]
    return kernels[0], infos[0], weights


def _shared(eye: vrr.Eye, defocus: float, infos, weights, n: int) -> np.ndarray:
    total = sum(w * psf(eye, defocus_dpt=defocus, wavelength_nm=info.wavelength_nm,
                        size_px=n, cache=False) for info, w in zip(infos, weights, strict=True))
    return total / total.sum()


def test_spread_set_nodes_on_own_fields_lose_at_most_the_bound() -> None:
    kernel, infos, weights = _set(CONE, 3.0)
    n = kernel.shape[0]
    own = [info for info in infos if info.size_px < n]
    assert own, "no node took its own field: the case no longer exercises it"
    images = []
    for info in infos:
        image = psf(CONE, defocus_dpt=3.0, wavelength_nm=info.wavelength_nm,
                    size_px=info.size_px, cache=False)
        images.append(embed(image, n))
        if info.size_px < n:
            assert info.energy_outside <= OWN_FIELD_MAX_OUTSIDE
            full = psf(CONE, defocus_dpt=3.0, wavelength_nm=info.wavelength_nm, size_px=n,
                       cache=False)
            lo = (n - info.size_px) // 2
            inside = full[lo : lo + info.size_px, lo : lo + info.size_px].sum()
            assert 0.0 < 1.0 - inside <= OWN_FIELD_MAX_OUTSIDE + COUNT_SLACK
    expected = np.tensordot(weights, np.array(images), 1)
    assert np.abs(kernel - expected / expected.sum()).max() < SUM_TOL
    # the set against every node on the shared field: at most twice the bound in L1
    shared = _shared(CONE, 3.0, infos, weights, n)
    assert np.abs(kernel - shared).sum() <= 2.0 * OWN_FIELD_MAX_OUTSIDE
    assert abs(kernel.max() / shared.max() - 1.0) < 2.0 * OWN_FIELD_MAX_OUTSIDE


def test_halo_set_keeps_every_node_on_the_shared_field() -> None:
    kernel, infos, weights = _set(CLEAR, 0.0)
    n = kernel.shape[0]
    assert {info.size_px for info in infos} == {n}
    assert np.abs(kernel - _shared(CLEAR, 0.0, infos, weights, n)).max() < SUM_TOL


def test_a_given_size_is_every_nodes_field() -> None:
    kernel, infos, _ = _set(CONE, 3.0, size_px=61)
    assert kernel.shape == (61, 61) and {info.size_px for info in infos} == {61}


def test_embed_centres_and_refuses_a_larger_psf() -> None:
    image = np.arange(9.0).reshape(3, 3)
    out = embed(image, 7)
    assert out.shape == (7, 7) and out[3, 3] == image[1, 1] and out.sum() == image.sum()
    assert embed(image, 3) is image
    with pytest.raises(ValueError, match="does not fit"):
        embed(out, 5)
