"""Load a trajectory file of any supported format into :class:`~sixdof_id.samples.Samples`.

The format is chosen by content (``detect.sniff_format``), never by file name.  The wide
CSV of INTERFACES is read directly; Adams exports are read into SI channel tables and then
mapped onto bodies and hinges by the YAML ``data.adams`` section (``adams_map``).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile

from . import DataError


def load_samples(path: str, robot, **kw):
    """Read ``path`` ('-' for stdin) for ``robot``; raises DataError on bad input."""
    if path == "-":
        fd, tmp = tempfile.mkstemp(suffix=".stdin")
        with os.fdopen(fd, "wb") as fh:
            shutil.copyfileobj(sys.stdin.buffer, fh)
        try:
            samples = load_samples(tmp, robot, **kw)
            samples.source = "<stdin>"
            return samples
        finally:
            os.unlink(tmp)
    from .detect import sniff_format

    time_column = (robot.data or {}).get("time", "time")
    try:
        fmt = sniff_format(
            path, time_column=time_column if isinstance(time_column, str) else "time"
        )
    except DataError:
        raise
    except ValueError as exc:
        raise DataError(str(exc)) from None
    if fmt == "wide_csv":
        from .wide_csv import read_for_robot

        return read_for_robot(path, robot, **kw)
    from .adams_map import samples_from_adams

    return samples_from_adams(path, fmt, robot)
