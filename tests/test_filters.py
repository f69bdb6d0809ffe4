"""``kernels.filters`` against ``scipy.signal`` (issue 17: the same filters without its
0.9 s import): the Butterworth sections, the zero-phase filter with and without the odd
extension, the linear detrend and Welch's density, on seeded random signals, to rounding
(1e-12 of each output's largest magnitude unless stated)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from sixdof_id.kernels import filters


def _close(a, b, rtol=1e-12):
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * max(np.abs(b).max(), 1e-300))


@pytest.mark.parametrize("order", [2, 4, 6, 8])
@pytest.mark.parametrize("ratio", [0.001, 0.02, 0.2, 0.45])
def test_butter_lowpass_equals_scipy(order, ratio):
    fs = 500.0
    got = filters.butter_lowpass(order, ratio * fs, fs)
    want = signal.butter(order, ratio * fs, fs=fs, output="sos")
    assert got.shape == want.shape
    _close(got, want, 1e-13)
    _close(filters.sosfilt_zi(got), signal.sosfilt_zi(want), 1e-12)


def test_butter_lowpass_refuses_what_it_does_not_design():
    with pytest.raises(ValueError, match="even order"):
        filters.butter_lowpass(3, 10.0, 100.0)
    with pytest.raises(ValueError, match="between 0 and fs/2"):
        filters.butter_lowpass(4, 60.0, 100.0)


@pytest.mark.parametrize("padtype,padlen", [("odd", None), ("odd", 7), (None, None)])
@pytest.mark.parametrize("shape", [(400,), (1000, 3), (257, 1)])
def test_sosfiltfilt_equals_scipy(padtype, padlen, shape):
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.standard_normal(shape), axis=0)
    sos = signal.butter(4, 12.0, fs=200.0, output="sos")
    got = filters.sosfiltfilt(sos, x, padlen=padlen, padtype=padtype)
    want = signal.sosfiltfilt(sos, x, axis=0, padtype=padtype, padlen=padlen)
    assert got.shape == want.shape
    _close(got, want)


def test_sosfiltfilt_short_input_and_refusal():
    sos = signal.butter(4, 5.0, fs=100.0, output="sos")
    x = np.array([[1.0, 2.0], [0.5, 1.5], [0.25, 3.0]])
    _close(filters.sosfiltfilt(sos, x, padlen=2), signal.sosfiltfilt(sos, x, axis=0, padlen=2))
    with pytest.raises(ValueError, match="greater than padlen, which is 15"):
        filters.sosfiltfilt(sos, np.ones(15))  # 3·(2·2 + 1) taps, scipy's default edge
    with pytest.raises(ValueError, match="greater than padlen, which is 15"):
        signal.sosfiltfilt(sos, np.ones(15))


def test_sosfiltfilt_without_native_is_scipys(monkeypatch):
    monkeypatch.setenv("SIXDOF_ID_NATIVE", "0")
    x = np.sin(np.linspace(0, 20, 500))
    sos = signal.butter(4, 3.0, fs=50.0, output="sos")
    np.testing.assert_array_equal(filters.sosfiltfilt(sos, x), signal.sosfiltfilt(sos, x, axis=0))


def test_detrend_and_welch_equal_scipy():
    rng = np.random.default_rng(11)
    n, fs = 3001, 250.0
    t = np.arange(n) / fs
    x = np.stack([np.sin(2 * np.pi * 3 * t) + 0.3 * t, rng.standard_normal(n)], axis=1)
    _close(filters.detrend_linear(x), signal.detrend(x, axis=0))
    for nper in (64, 256, 511, 3001):
        f, P = filters.welch_density(x, fs, nper)
        fw, Pw = signal.welch(x, fs=fs, axis=0, nperseg=nper)
        _close(f, fw, 1e-15)
        _close(P, Pw)


def test_fit_does_not_import_scipy_signal(tmp_path):
    """The default ``fit`` path (filtering, the cut-off's spectrum) leaves scipy.signal
    unimported where the native kernels are built: its import is most of a short fit's
    time.  (With SIXDOF_ID_NATIVE=0 the filter is scipy's own.)"""
    import subprocess
    import sys

    from native_util import native_skip_reason

    if native_skip_reason() is not None:
        pytest.skip(f"{native_skip_reason()}: the filter is scipy.signal's")

    code = (
        "import sys\n"
        "from sixdof_id.io import joint_data as jd\n"
        "import numpy as np\n"
        "t = np.arange(2000) / 500.0\n"
        "q = np.stack([np.sin(2 * t), np.cos(3 * t)], axis=1)\n"
        "d = jd.JointData(t, ['a', 'b'], q, np.zeros_like(q), None, None, 'x')\n"
        "jd.prepare(d)\n"
        "print('scipy.signal' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split()[-1] == "False"
