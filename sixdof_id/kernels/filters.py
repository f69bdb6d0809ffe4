"""Low-pass filtering and spectra of joint signals, without importing ``scipy.signal``.

``scipy.signal`` takes about 0.9 s to import (scipy 1.17: its array-API wrappers parse the
docstrings of every function, and it imports ``scipy.stats``), more than the rest of a
``fit`` on 30,000 samples (issue 17).  ``fit`` needs four of its functions, rebuilt here
with numpy and the native recursion, and tested against scipy to rounding
(tests/test_filters.py):

* :func:`butter_lowpass` — ``signal.butter(order, fc, fs=fs, output="sos")`` for an even
  order: the analog prototype's poles −exp(iπm/2N), prewarped to 2·fs·tan(π·fc/fs) with
  fs normalized to 2, the bilinear transform, and scipy's pairing (the conjugate pairs
  farthest from the unit circle first, every section's zeros at −1, the gain on the
  first section);
* :func:`sosfiltfilt` — ``signal.sosfiltfilt`` (forwards, then backwards, each from the
  steady state of a step scaled by the first sample, ``sosfilt_zi``; odd extension or
  none): the recursion in C (``kernels.native.sosfilt``, the same operations as scipy's);
  without the native kernels, scipy's own function;
* :func:`detrend_linear` — ``signal.detrend(x, axis=0)``: the least-squares line of each
  column removed;
* :func:`welch_density` — ``signal.welch(x, fs, axis=0, nperseg)``: periodic Hann
  window, half overlap, each segment's mean removed, the one-sided density (V²/Hz)
  averaged over the segments.

Arrays are (n_samples, n_columns) with the samples along axis 0; frequencies in Hz.
Imports numpy (and the native kernels or scipy.signal on the first filtering).
"""

from __future__ import annotations

import numpy as np


# ---------------------------------------------------------------------------------------
# design
# ---------------------------------------------------------------------------------------
def butter_lowpass(order: int, cutoff: float, fs: float) -> np.ndarray:
    """Second-order sections (order/2, 6) of the digital Butterworth low-pass of even
    ``order`` with −3 dB at ``cutoff`` Hz for the sample rate ``fs`` Hz (0 < cutoff < fs/2),
    as ``scipy.signal.butter(order, cutoff, fs=fs, output="sos")``."""
    order = int(order)
    if order < 2 or order % 2:
        raise ValueError(f"butter_lowpass needs an even order ≥ 2, got {order}")
    wn = 2.0 * float(cutoff) / float(fs)
    if not 0.0 < wn < 1.0:
        raise ValueError(f"the cut-off {cutoff} Hz must lie between 0 and fs/2 = {fs / 2} Hz")
    m = np.arange(-order + 1, order, 2)
    p = -np.exp(1j * np.pi * m / (2 * order))  # the analog prototype (buttap)
    warped = 4.0 * np.tan(np.pi * wn / 2.0)  # 2·fs·tan(π·wn/fs) with fs = 2
    p = warped * p  # lp2lp_zpk
    k = warped**order
    fs2 = 4.0
    k = k * np.real(1.0 / np.prod(fs2 - p))  # bilinear_zpk, no finite zeros
    pz = (fs2 + p) / (fs2 - p)
    upper = pz[pz.imag > 0]
    upper = upper[np.argsort(-np.abs(1.0 - np.abs(upper)), kind="stable")]
    sos = np.zeros((order // 2, 6))
    sos[:, 0:3] = (1.0, 2.0, 1.0)
    sos[:, 3] = 1.0
    sos[:, 4] = -2.0 * upper.real
    sos[:, 5] = upper.real**2 + upper.imag**2
    sos[0, 0:3] *= k
    return sos


def _lfilter_zi(b, a) -> np.ndarray:
    """The steady state of one section for a unit step (``signal.lfilter_zi``, a0 = 1)."""
    IminusA = np.array([[1.0 + a[1], -1.0], [a[2], 1.0]])
    B = np.array([b[1] - a[1] * b[0], b[2] - a[2] * b[0]])
    return np.linalg.solve(IminusA, B)


def sosfilt_zi(sos) -> np.ndarray:
    """(nsec, 2): the initial states of a unit step's steady state (``signal.sosfilt_zi``)."""
    sos = np.asarray(sos, dtype=float)
    zi = np.empty((len(sos), 2))
    scale = 1.0
    for s, row in enumerate(sos):
        zi[s] = scale * _lfilter_zi(row[:3], row[3:])
        scale *= row[:3].sum() / row[3:].sum()
    return zi


# ---------------------------------------------------------------------------------------
# zero-phase filtering
# ---------------------------------------------------------------------------------------
def _odd_ext(x: np.ndarray, n: int) -> np.ndarray:
    left = 2.0 * x[0] - x[n:0:-1]
    right = 2.0 * x[-1] - x[-2 : -(n + 2) : -1]
    return np.concatenate([left, x, right])


def sosfiltfilt(sos, x, padlen: int | None = None, padtype: str | None = "odd") -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x, axis=0, padtype=padtype, padlen=padlen)`` for x
    (n,) or (n, m), ``padtype`` ``"odd"`` or None (no extension)."""
    from sixdof_id.kernels.choice import native_module

    native = native_module()
    if native is None:
        from scipy import signal

        return signal.sosfiltfilt(sos, x, axis=0, padtype=padtype, padlen=padlen)
    if padtype not in ("odd", None):
        raise ValueError(f"padtype must be 'odd' or None, got {padtype!r}")
    sos = np.ascontiguousarray(sos, dtype=float)
    x = np.asarray(x, dtype=float)
    shape = x.shape
    x2 = x.reshape(shape[0], -1)
    ntaps = 2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    edge = 0 if padtype is None else (3 * ntaps if padlen is None else int(padlen))
    if shape[0] <= edge:
        raise ValueError(
            f"The length of the input vector x must be greater than padlen, which is {edge}."
        )
    ext = _odd_ext(x2, edge) if edge > 0 else x2
    zi = sosfilt_zi(sos)  # (nsec, 2)
    state = np.ascontiguousarray(zi[None] * ext[0][:, None, None])  # (m, nsec, 2)
    y = native.sosfilt(sos, ext, state)
    state = np.ascontiguousarray(zi[None] * y[-1][:, None, None])
    y = native.sosfilt(sos, y[::-1], state)[::-1]
    if edge > 0:
        y = y[edge:-edge]
    return np.ascontiguousarray(y).reshape(shape)


# ---------------------------------------------------------------------------------------
# spectra
# ---------------------------------------------------------------------------------------
def detrend_linear(x) -> np.ndarray:
    """x (n, m) less the least-squares line of each column (``signal.detrend(x, axis=0)``)."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    A = np.ones((n, 2))
    A[:, 0] = np.arange(1, n + 1) / n
    coef, *_ = np.linalg.lstsq(A, x.reshape(n, -1), rcond=None)
    return (x.reshape(n, -1) - A @ coef).reshape(x.shape)


def welch_density(x, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """(f (nperseg//2 + 1,) Hz, P (len(f), m) units²/Hz): ``signal.welch(x, fs=fs, axis=0,
    nperseg=nperseg)`` for x (n, m), nperseg ≤ n."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    nperseg = int(nperseg)
    if not 0 < nperseg <= n:
        raise ValueError(f"nperseg must lie in 1..{n}, got {nperseg}")
    step = nperseg - nperseg // 2
    nseg = (n - nperseg // 2) // step
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)  # periodic Hann
    scale = 1.0 / (fs * (win * win).sum())
    starts = np.arange(nseg) * step
    seg = x[starts[:, None] + np.arange(nperseg)[None, :]]  # (nseg, nperseg, m)
    seg = seg - seg.mean(axis=1, keepdims=True)
    spec = np.fft.rfft(seg * win[None, :, None], axis=1)
    P = (spec.real**2 + spec.imag**2) * scale
    if nperseg % 2:
        P[:, 1:] *= 2.0
    else:
        P[:, 1:-1] *= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fs), P.mean(axis=0)
