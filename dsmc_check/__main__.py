"""``python -m dsmc_check run ...`` (same as the ``dsmc-check`` console script)."""
import sys

from .cli import main

sys.exit(main())
