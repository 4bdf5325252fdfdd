"""``python -m perimctl`` runs the command-line interface."""

import sys

from perimctl.cli import main

sys.exit(main())
