"""The library's own exceptions; the command line turns them into one line and exit status 2."""
from __future__ import annotations

__all__ = ["KineticError", "SceneError", "SolverError"]


class KineticError(ValueError):
    """Base of the library's input errors. The message is one line."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class SceneError(KineticError):
    """Invalid scene input. The message is one line naming field, value and allowed range."""


class SolverError(KineticError):
    """A method cannot treat this scene (the message says why and what to do instead)."""
