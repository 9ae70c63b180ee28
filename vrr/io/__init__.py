"""Image and file input/output (EXR colour + depth, PNG, atomic writes)."""

from vrr.io.atomic import atomic_path

__all__ = ["atomic_path"]
