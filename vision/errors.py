"""The project's one user-facing error type.

`BadInput` is raised for input a user or a file got wrong (a frame of the wrong size, a corrupt
table, an unknown joint name). Command-line front ends turn it into a one-line message and exit
code 2. It lives in `vision`, the lowest layer, so that every package can raise and catch it.
"""


class BadInput(ValueError):
    """Input that is wrong, not a bug: reported in one line, exit code 2."""
