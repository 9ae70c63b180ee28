"""``vrr eye ...``: inspect eyes (presets and eye files)."""

from __future__ import annotations

import argparse
import math

from vrr.cli.options import add_actions, add_command, add_eye, add_pupil, load_eye_arg
from vrr.optics import zernike as zk

__all__ = ["add_parser"]

_MODE_NAMES = {
    (0, 0): "piston", (1, -1): "vertical tilt", (1, 1): "horizontal tilt",
    (2, -2): "oblique astigmatism", (2, 0): "defocus", (2, 2): "astigmatism 0/90",
    (3, -3): "vertical trefoil", (3, -1): "vertical coma", (3, 1): "horizontal coma",
    (3, 3): "oblique trefoil", (4, -4): "oblique quadrafoil", (4, -2): "oblique 2nd astig.",
    (4, 0): "spherical aberration", (4, 2): "2nd astigmatism", (4, 4): "quadrafoil",
    (6, 0): "2nd spherical",
}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers, "eye", help="inspect an eye (preset or eye file)",
        description="Inspect eyes: the bundled presets and TOML/CSV eye files.",
        examples=("vrr eye list", "vrr eye show typical-6mm --pupil 4", "vrr eye show my-eye.toml"),
    )
    inner = add_actions(parser, "eye commands")
    show = add_command(
        inner, "show", help="coefficients, RMS, prescription and image quality of an eye",
        description=(
            "Print an eye's Zernike coefficients (OSA/ANSI, µm), total and higher-order RMS, the "
            "equivalent prescription, pupil sizes, focusing, and its Strehl ratio."
        ),
        examples=("vrr eye show typical-6mm", "vrr eye show myope-2d --pupil 3 --vertex 14"),
        func=_show,
    )
    add_eye(show, positional=True)
    add_pupil(show)
    show.add_argument("--vertex", type=float, default=12.0, metavar="MM",
                      help="vertex distance for the spectacle prescription, mm (default 12)")
    add_command(inner, "list", help="list the bundled eye presets",
                description="List the bundled eye presets with a one-line summary.", func=_list)
    population = add_command(
        inner, "population", help="write N eye files sampled from a normal population",
        description=(
            "Write N eye files (TOML) sampled from the Thibos et al. (2002) statistics of 200 "
            "normal eyes (mean and SD of each Zernike coefficient, 6 mm pupil): independent "
            "normal coefficients, since the table holds no covariance. With --pupil each "
            "sampled eye is rescaled exactly to that smaller pupil. The same seed gives the "
            "same eyes, and eye i is the same for any N."
        ),
        examples=("vrr eye population 100 --seed 1 -o pop/",
                  "vrr eye population 2000 --seed 7 --pupil 4 -o pop4mm/"),
        func=_population,
    )
    population.add_argument("count", type=int, metavar="N", help="number of eyes (>= 1)")
    population.add_argument("--seed", type=int, required=True, metavar="S",
                            help="random seed (an integer >= 0)")
    add_pupil(population, help="pupil of the written eyes, mm, at most 6 (default 6)")
    population.add_argument("-o", "--output", required=True, metavar="DIR",
                            help="folder for the eye files (created if missing)")


def _list(args: argparse.Namespace) -> int:
    import tomllib

    from vrr.resources import preset_names, presets_dir

    names = preset_names()
    width = max(14, *(len(name) for name in names))
    for name in names:
        data = tomllib.loads((presets_dir() / f"{name}.toml").read_text(encoding="utf-8"))
        print(f"{name:{width}s} {data.get('description', '')}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from vrr.optics.strehl import marechal_strehl, strehl_ratio

    eye = load_eye_arg(args)
    measured = eye.wavefront
    viewing = eye.viewing_wavefront
    print(f"eye: {eye.name or args.eye}")
    print(f"measured pupil {measured.pupil_diameter_mm:g} mm at {measured.wavelength_nm:g} nm; "
          f"viewing pupil {eye.pupil_diameter_mm:g} mm")
    focusing = eye.focusing
    if focusing == "natural":
        focusing += f" (accommodation amplitude {eye.amplitude_dpt:.2f} D"
        focusing += f", age {eye.age_years:g})" if eye.age_years is not None else ")"
    print(f"focusing: {focusing}; chromatic: {eye.chromatic}; "
          f"Stiles-Crawford rho: {eye.stiles_crawford_rho:g} mm^-2")
    print(_scatter_line(eye))
    print()
    header = f"{'j':>3} {'n':>2} {'m':>3}  {'mode':22s} {'measured um':>12} {'viewing um':>11}"
    print(header)
    print("-" * len(header))
    size = max(measured.coefficients_um.size, viewing.coefficients_um.size)
    for j in range(size):
        n, m = zk.ansi_to_nm(j)
        a = measured.coefficient(n, m)
        b = viewing.coefficient(n, m)
        if j == 0 or (a == 0.0 and abs(b) < 5e-7):
            continue  # piston changes nothing an eye sees
        print(f"{j:3d} {n:2d} {m:3d}  {_MODE_NAMES.get((n, m), ''):22s} {a:12.4f} {b:11.4f}")
    print()
    for label, w in (("measured", measured), ("viewing", viewing)):
        m_dpt, j0, j45 = w.power_vector()
        try:
            sphere, cylinder, axis = w.to_prescription(args.vertex)
            rx = f"Rx {sphere:+.2f} / {cylinder:+.2f} x {axis:.0f} at {args.vertex:g} mm"
        except ValueError:
            # a refraction so strong that no lens at --vertex corrects it: say so, go on
            rx = f"no spectacle lens at --vertex {args.vertex:g} mm corrects it"
        print(f"{label:8s} RMS {w.rms_um:.4f} um, higher-order RMS {w.higher_order_rms_um:.4f} "
              f"um; {rx} (M {m_dpt:+.3f}, J0 {j0:+.3f}, J45 {j45:+.3f} D)")
    if eye.focusing == "natural":
        far = eye.in_focus_distance_m(math.inf)
        near = eye.in_focus_distance_m(1e-3)
        print(f"sharp range: {_distance(near)} to {_distance(far)}")
    rho = eye.stiles_crawford_rho
    cases = [("in focus (c(2,0) nulled)", eye.wavefront_at(0.0))]
    if eye.focusing == "natural":
        cases.append(("looking at infinity", eye.wavefront_at(eye.defocus_dpt(math.inf, math.inf))))
    for label, w in cases:
        strehl = strehl_ratio(w, stiles_crawford_rho=rho)
        print(f"Strehl ratio {label}, {w.wavelength_nm:g} nm: {strehl:.4f} (exact pupil integral; "
              f"Marechal estimate {marechal_strehl(w.rms_um, w.wavelength_nm):.4f})")
    return 0


def _population(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from vrr.optics.eyefile import write_eye_file
    from vrr.optics.population import THIBOS2002_PUPIL_MM, sample_population

    wavefronts = sample_population(args.count, seed=args.seed, pupil_diameter_mm=args.pupil)
    folder = Path(args.output)
    digits = len(str(args.count))
    names = [f"eye{i:0{digits}d}" for i in range(1, args.count + 1)]
    if folder.is_dir():
        # a sweep over the folder would take every eye file in it, ours or not
        others = sorted(p.name for p in folder.iterdir()
                        if p.suffix.lower() in (".toml", ".csv") and p.stem not in set(names))
        if others:
            raise ValueError(f"-o folder {str(folder)!r} already holds other eye files "
                             f"({', '.join(others[:3])}{', ...' if len(others) > 3 else ''}); "
                             "give an empty or new folder")
    folder.mkdir(parents=True, exist_ok=True)
    pupil = wavefronts[0].pupil_diameter_mm
    for i, (name, wavefront) in enumerate(zip(names, wavefronts, strict=True), start=1):
        description = (f"eye {i} of {args.count}, seed {args.seed}, sampled from Thibos et al. "
                       f"2002 (JOSA A 19:2329) at {THIBOS2002_PUPIL_MM:g} mm, independent normal "
                       f"coefficients" + (f"; rescaled to {pupil:g} mm" if pupil != 6.0 else ""))
        write_eye_file(wavefront, folder / f"{name}.toml", name=name, description=description)
    print(f"wrote {args.count} eye files ({pupil:g} mm pupil) to {folder}", file=sys.stderr)
    return 0


def _scatter_line(eye) -> str:
    """One line on the eye's intraocular scatter (CIE 146 GSF, :mod:`vrr.optics.scatter`)."""
    glare = eye.glare_spread
    if glare is None:
        return "scatter: none (the eye states no age_years or straylight_log_s)"
    measured = eye.straylight_log_s is not None
    source = "measured" if measured else f"CIE norm at age {eye.age_years:g}"
    return (f"scatter: straylight log s {glare.straylight_log_s:.2f} ({source}), pigmentation "
            f"{glare.pigmentation:g}; scattered fraction beyond 0.1 deg "
            f"{glare.scattered_fraction:.1%} (CIE 146 General GSF)")


def _distance(distance_m: float) -> str:
    return "infinity" if math.isinf(distance_m) else f"{distance_m:.3g} m"
