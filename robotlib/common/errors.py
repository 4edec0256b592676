"""The project's one error hierarchy: what reaches a user, and with which exit code.

`ImitationError` is the base of every error this project raises on purpose; `BadInput` is input
a user or a file got wrong (front ends print it in one line and exit 2); `RuntimeFailure` a job
that could not finish although its input was fine (exit 1). `exit_code` is the one rule for
every command's exit code (its docstring says it). It lives in the base layer
`robotlib.common`, which every package may import and which imports nothing of ours, so that
all raise and catch the same classes without an import cycle.
"""


class ImitationError(Exception):
    """Base class of the errors this project raises on purpose."""


class BadInput(ImitationError, ValueError):
    """Input that is wrong, not a bug: reported in one line, exit code 2."""


class RuntimeFailure(ImitationError, RuntimeError):
    """The job could not finish although its input was fine (exit code 1)."""


#: Exit codes of the command-line front ends.
EXIT_BAD_INPUT = 2
EXIT_FAILED = 1


def exit_code(exc: BaseException) -> int:
    """The exit code a command ends with on ``exc``.

    The one rule for every command's exit code (`robotlib` and `station` both use it): bad
    input 2, a permission the user's paths lack 2 as well (the user named a file or folder
    this account cannot read or write: input to fix, like a missing file), any other failure 1.
    """
    if isinstance(exc, BadInput | PermissionError):
        return EXIT_BAD_INPUT
    return EXIT_FAILED


__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "BadInput", "ImitationError", "RuntimeFailure",
           "exit_code"]
