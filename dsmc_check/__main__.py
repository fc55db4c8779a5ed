"""``python -m dsmc_check run ...`` (same as the ``dsmc-check`` console script)."""
import signal
import sys


def _start_up_interrupt(signum, frame):
    """Ctrl-C before the command line has installed its own policy: exit 1, no traceback."""
    sys.stderr.write("\ninterrupted during start-up; nothing written\n")
    raise SystemExit(1)


if __name__ == "__main__":  # not when a replica process (spawn) imports this module
    signal.signal(signal.SIGINT, _start_up_interrupt)
    from .cli import main
    sys.exit(main())
