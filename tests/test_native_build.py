"""Where this machine can compile C for Python, the install built the native kernels and
they load (a missing or stale build is a failure here, not a silent fallback to numpy)."""

from __future__ import annotations

import pytest
from native_util import build_tools


def test_the_native_kernels_are_built_where_they_can_be():
    why = build_tools()
    if why is not None:
        pytest.skip(f"this machine cannot build them ({why}); the numpy kernels run")
    import sixdof_id.kernels.native  # noqa: F401  (ImportError: not built, or stale)
