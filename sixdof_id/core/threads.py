"""Independent pieces of one job on the machine's cores, in threads.

numpy's array loops, BLAS and scipy's filters release the GIL, so independent pieces of
work (the cut-off candidates of ``fit``'s model selection, the sample blocks of its
regressor) run side by side in threads, with no copy of their inputs.  Results come back
in the order of the items, so everything after them is as in a serial run.

``SIXDOF_ID_THREADS`` (a positive integer) caps the threads; 1 runs serially.  The default
is :data:`MAX_THREADS`, never more than the machine's cores or the items.
:func:`usable_threads` is the rule of the compiled sample loops (``kernels.native``,
``kernels.compiled``), which split a long record into ranges, each with its own
environment variable.  Imports the standard library only (and ``errors`` for a bad value).
"""

from __future__ import annotations

import os

#: threads at most by default (the reference machine has 2 cores)
MAX_THREADS = 2
THREADS_ENV = "SIXDOF_ID_THREADS"


def thread_count(n_items: int) -> int:
    """Threads for ``n_items`` independent items (module docstring)."""
    raw = os.environ.get(THREADS_ENV, "").strip()
    cap = int(raw) if raw.isdigit() and int(raw) > 0 else MAX_THREADS
    return max(1, min(cap, os.cpu_count() or 1, n_items))


def thread_map(fn, items) -> list:
    """[fn(item) for item in items], evaluated by :func:`thread_count` threads; the first
    exception raised by any item is raised here (after the running items finish)."""
    items = list(items)
    workers = thread_count(len(items))
    if workers == 1:
        return [fn(item) for item in items]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fn, items))


def usable_threads(env: str, n: int, min_per_thread: int) -> int:
    """Threads for a loop over n samples: the positive integer in the environment variable
    ``env`` (ConfigError, one sentence, for another value), else the CPUs this process may
    run on; at most one per ``min_per_thread`` samples, at least one."""
    raw = os.environ.get(env, "").strip()
    if raw:
        if not raw.isdigit() or int(raw) < 1:
            from sixdof_id.errors import ConfigError  # the CLI reports it in one sentence

            raise ConfigError(f"environment variable {env}={raw!r}: expected a positive integer")
        t = int(raw)
    else:
        try:
            t = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):  # not Linux
            t = os.cpu_count() or 1
    return max(1, min(t, n // min_per_thread))
