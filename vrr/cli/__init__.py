"""The ``vrr`` command line: one module per command, the shared options written once.

``vrr eye`` (:mod:`~vrr.cli.eye`), ``vrr render`` (:mod:`~vrr.cli.render`), ``vrr simulate``
(:mod:`~vrr.cli.simulate`), ``vrr sweep`` (:mod:`~vrr.cli.sweep`), ``vrr psf``
(:mod:`~vrr.cli.psf`), ``vrr figure`` (:mod:`~vrr.cli.figure`), ``vrr hs`` (:mod:`~vrr.cli.hs`),
``vrr bench`` (:mod:`~vrr.cli.bench`), ``vrr demo`` (:mod:`~vrr.cli.demo`, the main job) and
``vrr cache`` (:mod:`~vrr.cli.cache`);
:mod:`~vrr.cli.options` holds ``--eye`` (with ``--chromatic``), ``--pupil``, ``--focus`` and ``-o``,
and
:mod:`~vrr.cli.parser` builds the parser and dispatches.
"""

from vrr.cli.parser import COMMANDS, build_parser, main

__all__ = ["COMMANDS", "build_parser", "main"]
