"""Image and file input/output (EXR colour + depth, PNG, atomic writes)."""

from vrr.io.atomic import atomic_path
from vrr.io.exr import (
    ExrWindow,
    read_exr,
    read_exr_attributes,
    read_exr_targets,
    read_exr_window,
    read_layers,
    write_exr,
)

__all__ = [
    "atomic_path",
    "read_exr",
    "read_layers",
    "write_exr",
    "read_exr_window",
    "read_exr_targets",
    "read_exr_attributes",
    "ExrWindow",
]
