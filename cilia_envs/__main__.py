"""``python -m cilia_envs`` runs the command-line interface."""

from cilia_envs.cli import main

raise SystemExit(main())
