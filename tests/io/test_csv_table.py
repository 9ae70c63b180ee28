"""The shared CSV reader: comments kept, header detected, line numbers, quoting, clear errors."""

from __future__ import annotations

import pytest

from tests.helpers import write_text
from vrr.io.csv_table import is_number, read_csv_table


def test_comments_header_rows_and_line_numbers(tmp_path):
    path = write_text(tmp_path, '# pupil = 6\n\nJ , Value\n4,"0.1"\n# late comment\n7,-2e-3\n',
                      "t.csv")
    table = read_csv_table(path, what="coefficient", columns="j,value")
    assert table.comments == ((1, "pupil = 6"), (5, "late comment"))
    assert table.header == ("j", "value")
    assert table.rows == ((4, ("4", "0.1")), (6, ("7", "-2e-3")))
    assert table.column(("x", "value")) == 1 and table.column(("x",)) is None
    assert table.number(6, "-2e-3", "value") == -2e-3


def test_without_header(tmp_path):
    table = read_csv_table(write_text(tmp_path, "1,2\n3,4\n", "t.csv"), what="x", columns="a,b")
    assert table.header is None and [line for line, _ in table.rows] == [1, 2]
    assert table.column(("a",)) is None


@pytest.mark.parametrize("cell, words", [("abc", "must be a number, got 'abc'"),
                                         ("inf", "must be finite, got 'inf'")])
def test_number_errors_name_file_line_and_column(tmp_path, cell, words):
    table = read_csv_table(write_text(tmp_path, "1,2\n", "t.csv"), what="x", columns="a,b")
    with pytest.raises(ValueError, match=f"t.csv: line 3: b {words}"):
        table.number(3, cell, "b")


def test_empty_missing_and_binary_files(tmp_path):
    with pytest.raises(ValueError, match="no slope rows \\(expected 'x,y' lines\\)"):
        read_csv_table(write_text(tmp_path, "# nothing\n\n", "e.csv"), what="slope", columns="x,y")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_csv_table(tmp_path / "missing.csv", what="x", columns="a")
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="not a text CSV file"):
        read_csv_table(binary, what="x", columns="a")


def test_is_number():
    assert all(map(is_number, ["4", "-0.1", "1e-3", "nan"]))
    assert not any(map(is_number, ["j", "", "1,2"]))
