"""Drawing one eye's optics: wavefront map, log PSF, radial and 2-D MTF, through-focus curve.

Orientation: every map is in the patient's view (:mod:`vrr.pointspread`): OSA +x on the
LEFT, +y up; PSF columns increase to the patient's right. The wavefront map's axes are the
pupil's OSA x and y in mm, its horizontal axis running from +x (left) to −x (right).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vrr.figures.eye_numbers import EE_RADIUS_ARCMIN, EyeNumbers
from vrr.figures.metrics import mtf_2d
from vrr.figures.sheet import pyplot, save_figure

__all__ = [
    "draw_wavefront",
    "draw_psf",
    "draw_radial_mtf",
    "draw_mtf_2d",
    "draw_through_focus",
    "eye_figure",
    "eye_plot",
    "PSF_DYNAMIC_RANGE_DECADES",
]

#: Decades of the log PSF maps below their peak.
PSF_DYNAMIC_RANGE_DECADES = 4
_MAP_SAMPLES = 161


def eye_title(numbers: EyeNumbers) -> str:
    eye = numbers.eye
    return (f"{eye.name or 'eye'}, {eye.pupil_diameter_mm:g} mm pupil, "
            f"{numbers.wavelength_nm:g} nm, {eye.focusing} focusing")


def draw_wavefront(axis, numbers: EyeNumbers, *, colorbar: bool = True) -> None:
    """The wavefront (µm) at the first requested defocus, patient's view, pupil axes marked."""
    eye = numbers.eye
    delta = numbers.defocus_dpt[0]
    wavefront = eye.wavefront_at(delta, numbers.wavelength_nm)
    radius = wavefront.pupil_radius_mm
    s = np.linspace(-radius, radius, _MAP_SAMPLES)
    x, y = np.meshgrid(s, s)  # x increases with the column, y with the row
    inside = x * x + y * y <= radius * radius
    opd = np.where(inside, wavefront.opd_um(np.where(inside, x, 0), np.where(inside, y, 0)), np.nan)
    # patient's view: +x on the left, so the columns run from +x to -x; rows from -y (bottom)
    shown = np.ma.masked_invalid(opd[:, ::-1])
    limit = float(np.nanmax(np.abs(opd))) or 1e-3
    image = axis.imshow(shown, origin="lower", extent=(radius, -radius, -radius, radius),
                        cmap="RdBu_r", vmin=-limit, vmax=limit)
    axis.axhline(0.0, color="k", lw=0.5)
    axis.axvline(0.0, color="k", lw=0.5)
    axis.annotate("+x", (0.92 * radius, 0.05 * radius), fontsize=7)
    axis.annotate("+y", (0.05 * radius, 0.88 * radius), fontsize=7)
    axis.set_xlabel("pupil x, mm (OSA; +x on the left)", fontsize=7)
    axis.set_ylabel("pupil y, mm", fontsize=7)
    axis.set_title(f"wavefront at Δ={delta:+g} D, µm\n(patient's view, RMS "
                   f"{wavefront.rms_um:.3g} µm)", fontsize=8)
    axis.tick_params(labelsize=6)
    if colorbar:
        axis.figure.colorbar(image, ax=axis, fraction=0.046, pad=0.04).ax.tick_params(labelsize=6)


def draw_psf(axis, numbers: EyeNumbers, k: int) -> None:
    """PSF ``k`` on a log scale (:data:`PSF_DYNAMIC_RANGE_DECADES` decades), arcmin axes."""
    image = numbers.psfs[k]
    half = 0.5 * image.shape[0] * numbers.pitch_arcmin
    peak = float(image.max())
    floor = peak * 10.0 ** (-PSF_DYNAMIC_RANGE_DECADES)
    axis.imshow(np.log10(np.maximum(image, floor) / peak), origin="upper",
                extent=(-half, half, -half, half), cmap="inferno",
                vmin=-PSF_DYNAMIC_RANGE_DECADES, vmax=0.0, interpolation="nearest")
    axis.set_xlabel("arcmin (patient's right →)", fontsize=7)
    axis.set_ylabel("arcmin (up)", fontsize=7)
    axis.tick_params(labelsize=6)
    axis.set_title(f"PSF at Δ={numbers.defocus_dpt[k]:+g} D ({numbers.methods[k]})\n"
                   f"log10 of peak, EE({EE_RADIUS_ARCMIN:g}′)={numbers.ee[k]:.2f}", fontsize=8)


def draw_radial_mtf(axis, numbers: EyeNumbers) -> None:
    """Radial (azimuthal mean) MTF at each defocus, with the diffraction limit, c/deg."""
    f = numbers.mtf_frequency_cpd
    axis.plot(f, numbers.diffraction_mtf, "k--", lw=1,
              label=f"diffraction limit (cutoff {numbers.cutoff_cpd:.0f} c/deg)")
    for delta, curve in zip(numbers.defocus_dpt, numbers.mtfs, strict=True):
        axis.plot(f, curve, lw=1.2, label=f"Δ={delta:+g} D")
    axis.set_xlim(0, float(f[-1]))
    axis.set_ylim(0, 1.02)
    axis.set_xlabel("cycles/degree (to Nyquist)", fontsize=7)
    axis.set_ylabel("MTF (radial mean)", fontsize=7)
    axis.tick_params(labelsize=6)
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=6)
    axis.set_title("radial MTF (pixels included)", fontsize=8)


def draw_mtf_2d(axis, numbers: EyeNumbers, k: int = 0) -> None:
    """The 2-D MTF of PSF ``k`` to the Nyquist frequency, with the diffraction cutoff circle."""
    frequencies, mtf = mtf_2d(numbers.psfs[k], numbers.pitch_arcmin)
    top = float(np.abs(frequencies).max())
    axis.imshow(mtf, origin="lower", extent=(frequencies[0], frequencies[-1],
                                             frequencies[0], frequencies[-1]),
                cmap="viridis", vmin=0.0, vmax=1.0)
    if numbers.cutoff_cpd < top:
        t = np.linspace(0, 2 * np.pi, 200)
        axis.plot(numbers.cutoff_cpd * np.cos(t), numbers.cutoff_cpd * np.sin(t), "w--", lw=0.8)
    axis.set_xlabel("f_x, c/deg", fontsize=7)
    axis.set_ylabel("f_y, c/deg", fontsize=7)
    axis.tick_params(labelsize=6)
    cutoff = f"cutoff {numbers.cutoff_cpd:.0f} c/deg" + (
        " (beyond Nyquist)" if numbers.cutoff_cpd >= top else ", dashed")
    axis.set_title(f"2-D MTF at Δ={numbers.defocus_dpt[k]:+g} D\n{cutoff}", fontsize=8)


def draw_through_focus(axis, numbers: EyeNumbers) -> None:
    """Strehl ratio through focus, the requested defocus values marked with their EE(1′)."""
    axis.plot(numbers.through_focus_dpt, numbers.strehl, "C0-", lw=1.2, label="Strehl")
    axis.set_xlabel("defocus Δ, D", fontsize=7)
    axis.set_ylabel("Strehl ratio", fontsize=7, color="C0")
    axis.set_ylim(0, 1.02)
    axis.tick_params(labelsize=6)
    axis.grid(True, alpha=0.3)
    twin = axis.twinx()
    twin.plot(numbers.defocus_dpt, numbers.ee, "C3o", ms=4, label=f"EE({EE_RADIUS_ARCMIN:g}′)")
    twin.set_ylim(0, 1.02)
    twin.set_ylabel(f"EE({EE_RADIUS_ARCMIN:g}′)", fontsize=7, color="C3")
    twin.tick_params(labelsize=6)
    axis.set_title("through focus", fontsize=8)


def eye_figure(numbers: EyeNumbers, path: Path) -> Path:
    """``vrr psf``'s figure: wavefront, each PSF, radial and 2-D MTF, through-focus curve."""
    return save_figure(eye_plot(numbers), path)


def eye_plot(numbers: EyeNumbers):
    """The matplotlib figure of :func:`eye_figure`, laid out (no panel's text on another's)."""
    plt = pyplot()
    k = len(numbers.psfs)
    columns = max(4, k + 1)
    # constrained layout sizes the gap between the rows from the text in it (the PSF maps'
    # axis labels above, the two-line 2-D MTF title below); tight_layout let them overlap
    figure = plt.figure(figsize=(3.2 * columns, 6.8), layout="constrained")
    grid = figure.add_gridspec(2, columns)
    draw_wavefront(figure.add_subplot(grid[0, 0]), numbers)
    for i in range(k):
        draw_psf(figure.add_subplot(grid[0, i + 1]), numbers, i)
    draw_radial_mtf(figure.add_subplot(grid[1, 0:2]), numbers)
    draw_mtf_2d(figure.add_subplot(grid[1, 2]), numbers)
    draw_through_focus(figure.add_subplot(grid[1, 3:]), numbers)
    figure.suptitle(f"vrr psf: {eye_title(numbers)}, {numbers.pitch_arcmin:g}′ pixels "
                    "(patient's view: OSA +x on the left, +y up)", fontsize=10)
    return figure
