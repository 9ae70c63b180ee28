"""Atomic output: all or nothing, with ordinary permissions."""

from __future__ import annotations

import csv
import os
import stat

import pytest

from vrr.io.atomic import atomic_path, write_csv_rows


def test_success_renames_with_plain_permissions(tmp_path):
    target = tmp_path / "out.txt"
    with atomic_path(target) as temp:
        assert temp.parent == tmp_path and temp.suffix == ".txt"
        temp.write_text("done")
    assert target.read_text() == "done"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as temp:
            temp.write_text("half")
            raise RuntimeError("crash")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_empty_output_is_an_error(tmp_path):
    with pytest.raises(OSError, match="no data"):
        with atomic_path(tmp_path / "x.png"):
            pass
    assert list(tmp_path.iterdir()) == []


def test_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        with atomic_path(tmp_path / "nope" / "x.txt"):
            pass


def test_outputs_are_checked_for_format_and_folder(tmp_path):
    from vrr.io.atomic import check_output

    assert check_output(tmp_path / "a.png", (".png",)) == tmp_path / "a.png"
    with pytest.raises(ValueError, match=r"output must end in \.exr, got .*a\.png"):
        check_output(tmp_path / "a.png", (".exr",))
    with pytest.raises(ValueError, match="is a folder"):
        check_output(tmp_path, (".exr",))
    with pytest.raises(FileNotFoundError):
        check_output(tmp_path / "nope" / "a.exr", (".exr",))
    with pytest.raises(ValueError, match="must end in"), atomic_path(tmp_path / "a.txt", (".png",)):
        pass
    assert list(tmp_path.iterdir()) == []


def test_csv_rows_read_back_with_every_column_in_first_seen_order(tmp_path):
    rows = [{"case": "a", "psnr_db": 40.5}, {"case": "b", "seconds": 1.25, "psnr_db": 38.0}]
    path = write_csv_rows(tmp_path / "t.csv", rows)
    with open(path, newline="") as handle:
        back = list(csv.DictReader(handle))
    assert list(back[0]) == ["case", "psnr_db", "seconds"]
    assert back == [{"case": "a", "psnr_db": "40.5", "seconds": ""},
                    {"case": "b", "psnr_db": "38.0", "seconds": "1.25"}]


def test_csv_rows_with_a_column_left_out_write_nothing(tmp_path):
    (tmp_path / "t.csv").write_text("old\n")
    with pytest.raises(ValueError, match="seconds"):
        write_csv_rows(tmp_path / "t.csv", [{"case": "a", "seconds": 1.0}], fields=["case"])
    assert (tmp_path / "t.csv").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]
    with pytest.raises(ValueError, match="no columns"):
        write_csv_rows(tmp_path / "u.csv", [])
