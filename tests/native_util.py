"""Whether the tests can use the native kernels, and why not (issue 17).

The extension is optional at install: where the machine has no C compiler or no Python
headers, ``pip install`` builds none and the numpy kernels run.  The tests of the native
kernels then skip, saying so; where both are there, the extension must have been built
(``test_native_build.py`` fails otherwise), and ``SIXDOF_ID_NATIVE=0`` turns the native
kernels off for a whole run (their tests skip).
"""

from __future__ import annotations

import os
import shutil
import sysconfig
from pathlib import Path


def build_tools() -> str | None:
    """Why this machine cannot build the extension (None: it can)."""
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        return "no C compiler"
    if not (Path(sysconfig.get_paths()["include"]) / "Python.h").is_file():
        return "no Python headers (Python.h)"
    return None


def native_skip_reason() -> str | None:
    """Why the native kernels are not tested in this run (None: they are)."""
    if os.environ.get("SIXDOF_ID_NATIVE", "").strip() == "0":
        return "SIXDOF_ID_NATIVE=0: the native kernels are off"
    try:
        import sixdof_id.kernels._native  # noqa: F401
    except ImportError:
        why = build_tools()
        if why is not None:
            return f"the native kernels were not built here ({why})"
    return None
