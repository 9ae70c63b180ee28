"""``vrr demo`` is ``vrr figure all`` at the small size (``--quick``: tiny) and says where to look.

Making the figures themselves is tested in ``tests/figures/test_figures.py`` (at the tiny
size); here only that the alias asks for exactly that, and reports every sheet.
"""

from __future__ import annotations

from pathlib import Path

import vrr.figures
from vrr.cli import main
from vrr.figures import FIGURES, FigureRun


def fake_run(calls):
    def make_figures(names, out, *, size, **options):
        calls.append((names, Path(out), size, options))
        return FigureRun(files={name: [Path(out) / f"{name}.png"] for name in FIGURES})

    return make_figures


def test_demo_makes_every_figure_at_the_small_size_and_lists_them(tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(vrr.figures, "make_figures", fake_run(calls))
    assert main(["demo", "-o", str(tmp_path / "d")]) == 0
    assert main(["demo", "--quick", "-o", str(tmp_path / "q")]) == 0
    assert [(c[0], c[1].name, c[2]) for c in calls] == [("all", "d", "small"), ("all", "q", "tiny")]
    out = capsys.readouterr().out
    for name in FIGURES:
        assert f"{name}.png" in out
    assert "not neural processing" in out


def test_demo_refuses_a_file_as_its_folder(tmp_path, capsys):
    file = tmp_path / "x"
    file.write_text("keep")
    assert main(["demo", "-o", str(file)]) == 2
    assert "must be a folder" in capsys.readouterr().err and file.read_text() == "keep"
