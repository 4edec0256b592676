"""Errors that reach a user: `BadInput` (exit 2) and `RuntimeFailure` (exit 1)."""

from vision.errors import BadInput


class RuntimeFailure(RuntimeError):
    """The job could not finish although its input was fine (exit code 1)."""


__all__ = ["BadInput", "RuntimeFailure"]
