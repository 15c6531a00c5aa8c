"""The error a user sees as one line: the field or file, then the reason."""


class UserError(Exception):
    """Bad input from a user (scenario file, command line). ``str(err)`` is the one-line message."""


class Terminated(BaseException):
    """SIGTERM arrived during a run (what ``timeout``, containers and schedulers send): the run ends as on
    Ctrl-C, its finished frames kept, with ``end_reason = "terminated"``. A BaseException, like
    KeyboardInterrupt, so that no ``except Exception`` on the way swallows it."""
