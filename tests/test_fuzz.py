"""Property tests of every file reader (hypothesis): random and mutated valid files give a result
without NaN or a documented error (ValueError), never another exception, a crash or a hang.

The same contract (:func:`vrr.fuzz.check`) is what the atheris fuzzer drives for 10^5 inputs
per reader (``python -m vrr.fuzz READER -atheris_runs=100000``); here a modest number of
examples per reader keeps each test to a few seconds.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vrr import fuzz

READERS = sorted(fuzz.READERS)
#: hypothesis settings: ~50 files per property; a deadline well above one read (~1-5 ms,
#: 300 ms for the first EXR import) so that only a hang fails it.
FAST = settings(max_examples=50, deadline=2000, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A scratch folder, with the memory budget of the fuzzer (mutated sizes are refused)."""
    monkeypatch.setenv("VRR_MEMORY_GB", str(fuzz.FUZZ_MEMORY_GB))
    return tmp_path


@pytest.mark.parametrize("reader", READERS)
def test_seed_files_are_read(reader, folder):
    """The mutations start from valid files: each seed is read without error."""
    seeds = fuzz.seeds(reader)
    assert seeds
    for data in seeds:
        path = folder / f"seed{fuzz.READERS[reader].suffix}"
        path.write_bytes(data)
        fuzz.READERS[reader].read(path)  # raises if a seed is not valid


def test_the_contract_catches_undocumented_errors_and_nan(folder, monkeypatch):
    """check() passes ValueError and lets anything else through (else these tests are vacuous)."""
    def broken(path):
        raise KeyError("boom")

    monkeypatch.setitem(fuzz.READERS, "broken", fuzz.Reader(".bin", broken))
    with pytest.raises(KeyError):
        fuzz.check("broken", b"x", folder)
    monkeypatch.setitem(fuzz.READERS, "nan", fuzz.Reader(".bin", lambda p: [float("nan")]))
    with pytest.raises(AssertionError, match="NaN"):
        fuzz.check("nan", b"x", folder)
    monkeypatch.setitem(fuzz.READERS, "refuses", fuzz.Reader(".bin", lambda p: int("x")))
    fuzz.check("refuses", b"x", folder)  # ValueError is documented


@pytest.mark.parametrize("reader", READERS)
@FAST
@given(data=st.binary(max_size=4096))
def test_random_bytes(reader, folder, data):
    fuzz.check(reader, data, folder)


def _mutate(seed: bytes, edits) -> bytes:
    data = bytearray(seed)
    for kind, position, value in edits:
        at = position % (len(data) + 1)
        if kind == "flip" and data:
            data[at % len(data)] ^= 1 << (value % 8)
        elif kind == "set" and data:
            data[at % len(data)] = value
        elif kind == "insert":
            data[at:at] = bytes([value]) * (1 + value % 7)
        elif kind == "delete":
            del data[at : at + 1 + value % 16]
        elif kind == "truncate":
            del data[at:]
    return bytes(data)


EDITS = st.lists(st.tuples(st.sampled_from(["flip", "set", "insert", "delete", "truncate"]),
                           st.integers(0, 1 << 20), st.integers(0, 255)), min_size=1, max_size=8)


@pytest.mark.parametrize("reader", READERS)
@FAST
@given(choice=st.integers(0, 7), edits=EDITS)
def test_mutated_valid_files(reader, folder, choice, edits):
    seeds = fuzz.seeds(reader)
    fuzz.check(reader, _mutate(seeds[choice % len(seeds)], edits), folder)


#: Text that parsers of TOML and CSV have to take apart: numbers of every kind, separators.
TOKENS = st.sampled_from([
    "0", "1", "-2.5", "1e308", "1e-320", "nan", "inf", "-inf", "NaN", "4", "12", "99999",
    ",", ", ", "=", " = ", "\n", "#", "# pupil_diameter_mm = ", "# wavelength_nm = ", "[", "]",
    "{", "}", '"', "'", "j", "coefficient_um", "mean_um", "x_mm", "y_mm", "slope_x", "slope_y",
    "weight", "pupil_diameter_mm", "wavelength_nm", "coefficients_um", "[wavefront]",
    "[prescription]", "[eye]", "sphere_dpt", "cylinder_dpt", "axis_deg", "focusing",
    '"natural"', "chromatic", "true", "age_years", "stiles_crawford_rho", "\u00e9", "\x00",
])


@pytest.mark.parametrize("reader", ["eye-toml", "eye-csv", "slope-csv"])
@FAST
@given(choice=st.integers(0, 7), tokens=st.lists(TOKENS, max_size=40), at=st.integers(0, 1 << 16))
def test_text_files_with_tokens_spliced_in(reader, folder, choice, tokens, at):
    seeds = fuzz.seeds(reader)
    text = seeds[choice % len(seeds)]
    at %= len(text) + 1
    fuzz.check(reader, text[:at] + "".join(tokens).encode("utf-8") + text[at:], folder)


def test_fuzz_command_names_its_readers(capsys):
    assert fuzz.main([]) == 2 and fuzz.main(["no-such-reader"]) == 2
    err = capsys.readouterr().err
    assert "usage: python -m vrr.fuzz {exr,eye-toml,eye-csv,slope-csv,spot-image}" in err
