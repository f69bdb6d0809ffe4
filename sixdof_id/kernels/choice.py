"""Whether the native (C) kernels are used: the ``SIXDOF_ID_NATIVE`` switch (issue 17).

:func:`native_module` is asked by ``wrench.structured.select_backend`` (the solve kernels),
``wrench.solve`` (the JSON writer) and :mod:`sixdof_id.kernels.filters` (the IIR
recursion).  Imports the standard library only; the native module itself is imported on
the first call.
"""

from __future__ import annotations

import os

#: environment variable: ``0`` turns the native kernels off (the numpy backend and scipy
#: run instead), ``1`` requires them (ImportError where they were not built), ``auto`` or
#: unset uses them where they were built
NATIVE_ENV = "SIXDOF_ID_NATIVE"
#: the spellings of the switches (also ``SIXDOF_ID_JIT``'s): False, True or None (auto)
MODES = {"0": False, "off": False, "false": False, "no": False,
         "1": True, "on": True, "true": True, "yes": True, "auto": None, "": None}  # fmt: skip
_native_error: ImportError | None = None


def mode(env: str):
    """False, True or None (auto) from the environment variable ``env``; ConfigError (one
    sentence) for another value."""
    raw = os.environ.get(env, "auto")
    value = MODES.get(raw.strip().lower(), "invalid")
    if value == "invalid":
        from sixdof_id.errors import ConfigError  # the CLI reports it in one sentence

        raise ConfigError(f"environment variable {env}={raw!r}: expected 0, 1 or auto")
    return value


def native_module():
    """:mod:`sixdof_id.kernels.native` (the C kernels built at install), or None where it
    was not built or :data:`NATIVE_ENV` is ``0``; ImportError where it is ``1`` and they
    are missing."""
    global _native_error
    wanted = mode(NATIVE_ENV)
    if wanted is False:
        return None
    if _native_error is None:
        try:
            from sixdof_id.kernels import native as module

            return module
        except ImportError as exc:  # not built (no C compiler at install)
            _native_error = exc
    if wanted:
        raise ImportError(f"the native kernels were not built ({_native_error})")
    return None
