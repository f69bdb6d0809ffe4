"""The on-disk cache of the compiled kernels (``sixdof_id.kernels.cache``, issue 17): one
folder per version of the kernel source, found by every process of the user, and the
``auto`` rule of ``fast.jit_module`` that trusts it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sixdof_id.kernels import cache
from sixdof_id.wrench import structured as fast

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def fresh_key(monkeypatch):
    cache.source_key.cache_clear()
    yield
    cache.source_key.cache_clear()


def test_the_key_follows_every_kernel_source(tmp_path, monkeypatch, fresh_key):
    for name in cache.SOURCES:
        shutil.copy(cache._HERE / name, tmp_path / name)
    monkeypatch.setattr(cache, "_HERE", tmp_path)
    first = cache.source_key()
    assert len(first) == 16 and int(first, 16) >= 0
    cache.source_key.cache_clear()
    assert cache.source_key() == first  # the same bytes: the same folder
    for name in ("ops.py", "dot_form.py"):
        path = tmp_path / name
        path.write_bytes(path.read_bytes() + b"\n# changed\n")
        cache.source_key.cache_clear()
        changed = cache.source_key()
        assert changed != first, name
        first = changed


def test_cache_root_precedence(tmp_path, monkeypatch):
    for var in (cache.CACHE_ENV, "NUMBA_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_root() == tmp_path / "home" / ".cache" / "sixdof-id"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == tmp_path / "xdg" / "sixdof-id"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    assert cache.cache_root() == tmp_path / "nb" / "sixdof-id"
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "mine"))
    assert cache.cache_root() == tmp_path / "mine"
    assert cache.cache_dir() == tmp_path / "mine" / cache.source_key()


def test_markers_say_when_every_solve_kernel_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(cache, "_installed", False)  # numba's own locators: no promise
    for name in cache.SOLVE_KERNELS:
        cache.mark_ready(name)
    assert not cache.is_warm()
    monkeypatch.setattr(cache, "_installed", True)
    assert not cache.is_warm()
    for name in cache.SOLVE_KERNELS[:-1]:
        cache.mark_ready(name)
    assert not cache.is_warm()  # one kernel still to compile
    cache.mark_ready(cache.SOLVE_KERNELS[-1])
    assert cache.is_warm()
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "elsewhere"))
    assert not cache.is_warm()


def test_an_unwritable_cache_is_no_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cache.CACHE_ENV, str(blocker))
    monkeypatch.setattr(cache, "_installed", True)
    cache.mark_ready("dot_samples")  # silently nothing
    assert not cache.is_warm()


def test_the_locator_puts_the_kernels_in_the_keyed_folder(tmp_path, monkeypatch):
    pytest.importorskip("numba")
    from numba.core import caching

    from sixdof_id.kernels import dot_form

    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    assert cache.install()
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    locator_cls = impl._locator_classes[0]
    loc = locator_cls.from_function(dot_form.dot_samples, dot_form.__file__)
    assert loc is not None and Path(loc.get_cache_path()) == cache.cache_dir()
    assert loc.get_source_stamp() == cache.source_key()
    assert cache.cache_dir().is_dir()
    # a function of another file keeps numba's own locators
    assert locator_cls.from_function(test_cache_root_precedence, __file__) is None


def _fresh_jit_choice(env_cache: Path, n: int) -> list[str]:
    code = (
        "import sys; from sixdof_id.wrench import structured as fast; "
        f"print(fast.jit_module({n}) is None, 'numba' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k != fast.JIT_ENV}
    env[fast.NATIVE_ENV] = "0"  # the rule for installs without the native kernels
    env[cache.CACHE_ENV] = str(env_cache)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    return out.stdout.split()


def test_a_fresh_process_uses_the_compiled_kernels_once_they_are_cached(tmp_path, monkeypatch):
    """Cold cache: numba is not even imported below JIT_COLD_MIN_SAMPLES; warm cache: the
    compiled kernels from JIT_WARM_MIN_SAMPLES on (loading costs a fraction of a compile)."""
    pytest.importorskip("numba")
    n = fast.JIT_WARM_MIN_SAMPLES
    assert n < fast.JIT_COLD_MIN_SAMPLES
    assert _fresh_jit_choice(tmp_path, n) == ["True", "False"]
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(cache, "_installed", True)
    for name in cache.SOLVE_KERNELS:
        cache.mark_ready(name)
    assert _fresh_jit_choice(tmp_path, n) == ["False", "True"]
    assert _fresh_jit_choice(tmp_path, n - 1) == ["True", "False"]
