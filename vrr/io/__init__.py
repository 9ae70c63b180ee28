"""Files: EXR colour + depth (vrr's scene input), sRGB PNG, small CSV tables, atomic writes.

:mod:`~vrr.io.exr` reads OpenEXR colour + depth (+ depth-peeled layers, overscan; Blender
multilayer and multipart files too) and re-exports :func:`write_exr` from
:mod:`~vrr.io.exr_write`; it finds layers and channels with :mod:`~vrr.io.exr_channels`, turns
depth into metres of z-depth with :mod:`~vrr.io.exr_depth`, and calls OpenEXR only through
:mod:`~vrr.io.exr_file` (headers first, clear errors for unreadable files);
:mod:`~vrr.io.png` encodes linear HDR to sRGB PNG (night scenes in cd/m² through the global
tone curve of :mod:`~vrr.io.tonemap`), :mod:`~vrr.io.csv_table` reads the CSV tables
aberrometers and wavefront sensors export, and :mod:`~vrr.io.atomic` makes every write atomic
(a failed run never leaves a half-written file), CSV tables of rows included.
"""

from vrr.io.atomic import atomic_path, write_csv_rows
from vrr.io.csv_table import CsvTable, read_csv_table
from vrr.io.exr import (
    ExrPlan,
    ExrWindow,
    read_exr,
    read_exr_attributes,
    read_exr_plan,
    read_exr_targets,
    read_exr_window,
    read_layers,
    write_exr,
)
from vrr.io.png import read_png, to_display, write_png

__all__ = [
    "atomic_path",
    "write_csv_rows",
    "read_exr",
    "read_layers",
    "write_exr",
    "read_exr_window",
    "read_exr_targets",
    "read_exr_attributes",
    "read_exr_plan",
    "ExrPlan",
    "ExrWindow",
    "write_png",
    "read_png",
    "to_display",
    "read_csv_table",
    "CsvTable",
]
