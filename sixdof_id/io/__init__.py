"""Readers and writers of trajectory data: wide CSV, Adams exports, units, resampling.

Kept light: importing this package imports neither pandas nor numpy.
"""


class DataError(ValueError):
    """Bad input data.  The message is one sentence naming the file, the line or column,
    and what was expected."""


def require_file(path) -> None:
    """Raise :class:`DataError` unless ``path`` (a :class:`pathlib.Path`) is an existing
    file: ``PATH: no such file`` or ``PATH: not a file``."""
    if not path.exists():
        raise DataError(f"{path}: no such file")
    if not path.is_file():
        raise DataError(f"{path}: not a file")


class OptionError(ValueError):
    """A bad option value (``--times``, ``--filter`` …): one sentence naming the option and
    what was expected."""
