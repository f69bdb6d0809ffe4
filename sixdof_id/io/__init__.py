"""Readers and writers of trajectory data: wide CSV, Adams exports, units, resampling.

Kept light: importing this package imports neither pandas nor numpy.
"""


class DataError(ValueError):
    """Bad input data.  The message is one sentence naming the file, the line or column,
    and what was expected."""


class OptionError(ValueError):
    """A bad option value (``--times``, ``--filter`` …): one sentence naming the option and
    what was expected."""
