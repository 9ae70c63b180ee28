"""``vrr eye population``: eyes sampled from the Thibos et al. (2002) table, rescaled exactly."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from vrr.cli import main
from vrr.optics import load_eye
from vrr.optics.population import (
    THIBOS2002_FILE,
    sample_population,
    thibos2002_statistics,
)
from vrr.resources import data_dir

N_EYES = 2000
#: Sampling-error bound, in standard errors. The sample mean of N normal draws has standard
#: error sd/sqrt(N); the sample SD has sd/sqrt(2(N-1)) (large-N normal theory). 25 coefficients
#: x 2 statistics = 50 comparisons; P(|z| > 4) = 6.3e-5 each, so a correct sampler fails this
#: with probability ~3e-3 for a random seed (and never for the fixed one), while a sampler off
#: by a tenth of an SD in any mean (4.5 SE at N = 2000) or using the variance for the SD fails.
Z_TOL = 4.0


def table_rows() -> list[dict[str, str]]:
    """The packaged table read with the csv module alone (independent of vrr's reader)."""
    text = (data_dir() / THIBOS2002_FILE).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    return list(csv.DictReader(lines))


def test_the_packaged_table_names_its_source_and_reads_back():
    text = (data_dir() / THIBOS2002_FILE).read_text(encoding="utf-8")
    assert "Thibos" in text and "19:2329" in text
    js, means, sds = thibos2002_statistics()
    rows = table_rows()
    assert js.tolist() == [int(r["ansi_j"]) for r in rows] == list(range(3, 28))
    assert means.tolist() == [float(r["mean_um"]) for r in rows]
    assert sds.tolist() == [float(r["sd_um"]) for r in rows]


def test_population_of_2000_reproduces_the_table_within_sampling_error(tmp_path):
    folder = tmp_path / "pop"
    assert main(["eye", "population", str(N_EYES), "--seed", "20261215", "-o", str(folder)]) == 0
    files = sorted(folder.glob("*.toml"))
    assert len(files) == N_EYES
    eyes = [load_eye(path) for path in files]
    assert {eye.wavefront.pupil_diameter_mm for eye in eyes} == {6.0}
    for row in table_rows():
        j, mean, sd = int(row["ansi_j"]), float(row["mean_um"]), float(row["sd_um"])
        values = np.array([eye.wavefront.coefficients_um[j] for eye in eyes])
        mean_z = (values.mean() - mean) / (sd / math.sqrt(N_EYES))
        sd_z = (values.std(ddof=1) - sd) / (sd / math.sqrt(2 * (N_EYES - 1)))
        assert abs(mean_z) < Z_TOL, (j, values.mean(), mean)
        assert abs(sd_z) < Z_TOL, (j, values.std(ddof=1), sd)
    for eye in eyes[:5]:
        assert not np.any(eye.wavefront.coefficients_um[:3])  # piston and tilt are not reported


def test_a_smaller_pupil_is_the_same_surface_seen_through_it(tmp_path, rng):
    assert main(["eye", "population", "5", "--seed", "3", "-o", str(tmp_path / "p6")]) == 0
    assert main(["eye", "population", "5", "--seed", "3", "--pupil", "4",
                 "-o", str(tmp_path / "p4")]) == 0
    radius = rng.uniform(0.0, 2.0, 200)
    angle = rng.uniform(0.0, 2 * math.pi, 200)
    x, y = radius * np.cos(angle), radius * np.sin(angle)
    for name in ("eye1", "eye5"):
        big = load_eye(tmp_path / "p6" / f"{name}.toml").wavefront
        small = load_eye(tmp_path / "p4" / f"{name}.toml").wavefront
        assert small.pupil_diameter_mm == 4.0
        # the 4 mm file describes exactly the 6 mm surface over the inner 4 mm disk
        np.testing.assert_allclose(small.opd_um(x, y), big.opd_um(x, y), rtol=0, atol=1e-12)
        assert small.higher_order_rms_um < big.higher_order_rms_um


def test_eye_i_does_not_depend_on_n_and_the_seed_matters():
    few = sample_population(3, seed=9)
    many = sample_population(50, seed=9)
    assert few == many[:3]
    assert sample_population(3, seed=10) != few


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["0", "--seed", "1"], "count must be an integer >= 1"),
        (["3", "--seed", "-1"], "seed must be an integer >= 0"),
        (["3", "--seed", "1", "--pupil", "7"], "at most 6"),
    ],
)
def test_bad_arguments_are_one_line_errors_and_write_nothing(tmp_path, capsys, argv, message):
    folder = tmp_path / "pop"
    assert main(["eye", "population", *argv, "-o", str(folder)]) == 2
    assert message in capsys.readouterr().err
    assert not folder.exists()


def test_a_folder_with_other_eye_files_is_refused(tmp_path, capsys):
    (tmp_path / "patient.toml").write_text("name = 'x'\n", encoding="utf-8")
    assert main(["eye", "population", "2", "--seed", "1", "-o", str(tmp_path)]) == 2
    assert "already holds other eye files (patient.toml)" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["patient.toml"]
