"""The error a user sees as one line: the field or file, then the reason."""


class UserError(Exception):
    """Bad input from a user (scenario file, command line). ``str(err)`` is the one-line message."""
