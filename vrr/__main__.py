"""``python -m vrr`` runs the command-line interface."""

from vrr.cli import main

raise SystemExit(main())
