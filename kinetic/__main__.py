"""``python -m kinetic`` runs the command-line interface (kinetic.cli)."""
import sys

from .cli import main

sys.exit(main())
