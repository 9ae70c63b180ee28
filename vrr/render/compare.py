"""Speed and agreement of the ``vrr_eye`` sensor against Mitsuba's ``thinlens`` (a benchmark).

Run by ``vrr render SCENE --compare-thinlens``: renders the same scene, pose and field with
``thinlens`` (aperture radius = pupil radius, focus distance = f), ``vrr_eye`` without
aberrations, and ``vrr_eye`` with an eye preset, at equal spp; reports the median wall time of
``repeats`` round-robin renders after one warm-up (kernel compilation excluded) and the PSNR of the
unaberrated eye against thinlens. Writes a CSV table and a PNG bar plot.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from vrr.quality import psnr_db

__all__ = ["compare_thinlens"]


def compare_thinlens(
    scene_path: str,
    *,
    width: int = 320,
    height: int = 240,
    pitch_arcmin: float = 0.5,
    spp: int = 64,
    pupil_diameter_mm: float = 3.0,
    focus_distance_m: float = 0.3,
    eye: str = "typical-6mm",
    repeats: int = 5,
    variant: str = "auto",
    out: str | None = "out/bench",
) -> list[dict]:
    """Time thinlens vs vrr_eye renders; returns one row per sensor (see module notes)."""
    import drjit as dr
    import mitsuba as mi

    from vrr.render.camera import fov_x_for_pitch_deg, sensor_dict
    from vrr.render.camera import pose as scene_pose
    from vrr.render.scene import load_scene
    from vrr.render.variant import use_variant

    variant_name = use_variant(variant)
    scene = load_scene(scene_path)
    pose, _, near = scene_pose(scene)
    fov_x = fov_x_for_pitch_deg(width, pitch_arcmin)
    base = sensor_dict(pose, width, height, fov_x, near, spp, None)
    thin = dict(base, type="thinlens", aperture_radius=0.5e-3 * pupil_diameter_mm,
                focus_distance=focus_distance_m)
    eye_plain = dict(base, type="vrr_eye", pupil_diameter_mm=pupil_diameter_mm,
                     focus_distance_m=focus_distance_m)
    eye_aberrated = dict(eye_plain, eye=eye)
    integrator = scene.integrator() or mi.load_dict({"type": "path"})
    sensors = {
        name: mi.load_dict(description)
        for name, description in (("thinlens", thin), ("vrr_eye", eye_plain),
                                  (f"vrr_eye {eye}", eye_aberrated))
    }
    images = {}
    for name, sensor in sensors.items():  # warm-up: compiles each kernel once
        image = mi.render(scene, sensor=sensor, integrator=integrator, seed=0)
        dr.eval(image)
        dr.sync_thread()
        images[name] = np.array(image, dtype=np.float64)
    # round-robin repeats, so drifting machine load hits every sensor alike
    times: dict[str, list[float]] = {name: [] for name in sensors}
    for k in range(repeats):
        for name, sensor in sensors.items():
            start = time.perf_counter()
            frame = mi.render(scene, sensor=sensor, integrator=integrator, seed=k + 1)
            dr.eval(frame)
            dr.sync_thread()
            times[name].append(time.perf_counter() - start)
    rows = [{"sensor": name, "variant": variant_name, "width": width, "height": height,
             "spp": spp, "seconds": float(np.median(times[name]))} for name in sensors]
    for row in rows:
        row["relative_time"] = row["seconds"] / rows[0]["seconds"]
        row["psnr_vs_thinlens_db"] = psnr_db(images["thinlens"], images[row["sensor"]])
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / "render_eye_vs_thinlens.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3))
        ax.bar([r["sensor"] for r in rows], [r["seconds"] for r in rows])
        ax.set_ylabel("seconds per render")
        ax.set_title(f"{width}x{height}, {spp} spp, {variant_name}")
        fig.tight_layout()
        fig.savefig(folder / "render_eye_vs_thinlens.png", dpi=100)
        plt.close(fig)
    return rows
