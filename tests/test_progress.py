"""Progress on stderr: tqdm on a terminal, plain lines elsewhere, nothing when asked."""

from __future__ import annotations

import io

from vrr import progress


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_plain_lines_come_at_most_every_interval_and_end_with_the_total():
    clock, out = Clock(), io.StringIO()
    with progress.PlainProgress(40, "vrr simulate: planes", "plane", file=out, interval_s=5.0,
                                clock=clock) as bar:
        for _ in range(40):
            clock.now += 0.5  # 20 s of work in 40 steps
            bar.update()
    lines = out.getvalue().splitlines()
    # a line at 5, 10, 15 and 20 s, the last already the total (so no closing repeat of it)
    assert lines[0] == "vrr simulate: planes: 10/40 plane (25%), 5.0 s"
    assert len(lines) == 4 and lines[-1].startswith("vrr simulate: planes: 40/40 plane (100%)")


def test_a_last_line_already_printed_is_not_printed_again():
    # issue 24, 15: "samples: 64/64 spp (100%)" came twice when the last update printed it
    clock, out = Clock(), io.StringIO()
    with progress.PlainProgress(4, "samples", "spp", file=out, interval_s=1.0,
                                clock=clock) as bar:
        for _ in range(4):
            clock.now += 1.0
            bar.update()
    lines = out.getvalue().splitlines()
    assert len(lines) == 4 and lines[-1].startswith("samples: 4/4 spp (100%)")


def test_short_work_stays_silent():
    clock, out = Clock(), io.StringIO()
    with progress.PlainProgress(3, "x", "it", file=out, clock=clock) as bar:
        bar.update(3)
    assert out.getvalue() == ""


def test_choice_of_display(capsys, monkeypatch):
    assert isinstance(progress.progress_bar(5, "x"), progress.PlainProgress)  # stderr captured
    with progress.progress_bar(5, "x", enabled=False) as bar:
        bar.update(5)
    from tqdm.auto import tqdm

    monkeypatch.setattr(progress, "_is_terminal", lambda stream: True)
    bar = progress.progress_bar(5, "x")
    assert isinstance(bar, tqdm)
    bar.close()
    assert isinstance(progress.progress_bar(5, "x", enabled=True), tqdm)
