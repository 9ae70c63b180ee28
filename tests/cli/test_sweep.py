"""``vrr sweep``: the command's options, dry run and one-line errors (no cluster is started)."""

from __future__ import annotations

import pytest

from tests.helpers import write_text
from tests.sweeps.conftest import SA_EYE, SPEC, write_tiny_input
from vrr.cli import main
from vrr.sweeps import sweep


@pytest.fixture
def spec(tmp_path, rng):
    write_tiny_input(tmp_path / "tiny.exr", rng)
    write_text(tmp_path, SA_EYE, "sa.toml")
    return write_text(tmp_path, SPEC, "spec.toml")


def test_dry_run_lists_every_frame_and_writes_nothing(spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "-o", str(out), "--dry-run"]) == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert len(lines) == 6 and all(line.startswith("pending") for line in lines)
    assert "pending  frames/tiny/sa/3mm/near.exr" in lines
    assert "6 frames: 6 to make, 0 to copy" in captured.err
    assert not out.exists()


@pytest.mark.parametrize(
    ("spec_text", "message"),
    [
        (SPEC + "step_dpt = 0.5\n", "unknown key 'step_dpt'"),
        (SPEC.replace('"near"', '"nowhere"'), "focus 'nowhere' for input tiny.exr must be"),
        # the SA eye's higher orders are measured over 6 mm only (the emmetrope may open wider)
        (SPEC.replace("[3.0]", "[7.0]"), "pupil_diameter_mm 7 is larger than the measured "
                                         "pupil 6 mm; higher-order aberrations"),
    ],
)
def test_bad_specs_are_one_line_errors_before_any_work(spec, tmp_path, capsys, spec_text, message):
    bad = write_text(spec.parent, spec_text, "bad.toml")
    out = tmp_path / "out"
    assert main(["sweep", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vrr: error: ") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_workers_and_a_scheduler_exclude_each_other(spec, tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["sweep", str(spec), "-o", str(tmp_path), "--workers", "2",
              "--scheduler", "tcp://127.0.0.1:8786"])
    assert "not allowed with argument" in capsys.readouterr().err
    with pytest.raises(ValueError, match="workers applies only to the embedded cluster"):
        sweep(spec, tmp_path, "tcp://127.0.0.1:8786", workers=2)
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        sweep(spec, tmp_path, workers=0)
