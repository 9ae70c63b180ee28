"""``vrr eye show`` and ``vrr eye list``: the numbers a clinician reads."""

from __future__ import annotations

from vrr.cli import main


def test_eye_show_prints_the_numbers(capsys):
    assert main(["eye", "show", "typical-6mm"]) == 0
    out = capsys.readouterr().out
    assert "spherical aberration" in out and "0.0940" in out
    assert "higher-order RMS 0.1057 um" in out
    assert "Strehl ratio" in out and "Rx" in out


def test_eye_show_with_smaller_pupil(capsys):
    assert main(["eye", "show", "myope-2d", "--pupil", "3"]) == 0
    assert "viewing pupil 3 mm" in capsys.readouterr().out


def test_eye_list_names_every_preset(capsys):
    from vrr.resources import preset_names

    assert main(["eye", "list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == preset_names()


def test_a_closed_pipe_ends_quietly():
    """``vrr eye show NAME | head -1``: no BrokenPipeError traceback, a SIGPIPE-like status."""
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first line
    process = subprocess.run([sys.executable, "-m", "vrr", "eye", "show", "myope-2d"],
                             stdout=write, stderr=subprocess.PIPE, text=True, timeout=60)
    os.close(write)
    assert process.stderr == "" and process.returncode == 141
