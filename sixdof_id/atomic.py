"""Atomic file output: a temporary file in the target's directory, then ``os.replace``.

A reader never sees a half-written result, and an interrupted run leaves the previous file
intact.  The temporary file gets the permissions ``open(path, "w")`` would give (0o666 less
the umask; ``tempfile.mkstemp`` would give 0o600).
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import TextIO


def write_atomic(path, write: Callable[[TextIO], None] | str, *, fsync: bool = False) -> None:
    """Write to ``path`` atomically.

    write : the text itself, or a callable that writes to the open text stream it is given.
    fsync : flush the data to disk before the rename (for results users keep).
    """
    path = Path(path)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            if callable(write):
                write(fh)
            else:
                fh.write(write)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
