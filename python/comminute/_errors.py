"""The package's one exception type, and the translation of the extension module's errors."""

import functools

from . import _core


class ComminuteError(Exception):
    """A comminute command refused its input (``exit_status`` 2) or failed (1).

    ``str(error)`` is the message the ``comminute`` command prints: it names the file, field or
    flag and the offending value.
    """

    def __init__(self, message: str, exit_status: int = 2):
        super().__init__(message)
        self.message = message
        self.exit_status = exit_status


def translated(fn):
    """Calls ``fn``, raising the extension's errors as :class:`ComminuteError`."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except _core.ComminuteError as e:
            message, status = e.args if len(e.args) == 2 else (str(e), 1)
            raise ComminuteError(message, int(status)) from None

    return wrapper
