"""prototype"""

from __future__ import annotations

import numpy as np
from scipy import signal

from .samples import GROUPS, Samples

MAD_TO_SIGMA = 1.482602218505602


def _continuous(q):
    flips = np.einsum("nbi,nbi->nb", q[1:], q[:-1]) < 0.0
    sign = np.concatenate([np.ones((1,) + q.shape[1:2]), np.where(np.cumsum(flips, 0) % 2, -1.0, 1.0)])
    return q * sign[..., None], sign


def _with(samples, arrays):
    return Samples(
        np.array(samples.time, float, copy=True),
        list(samples.body_names),
        *(arrays[g] for g in GROUPS),
        interpolated=np.array(samples.interpolated, bool, copy=True),
        source=samples.source,
        notes=list(samples.notes),
    )


def add_noise(samples, rel=0.01, seed=0):
    rng = np.random.default_rng(seed)
    out = {}
    for g in GROUPS:
        a = np.asarray(getattr(samples, g), float)
        rms = np.sqrt(np.mean(a**2, axis=0))
        out[g] = a + rng.standard_normal(a.shape) * (rel * rms)
    q = out["quaternion"]
    out["quaternion"] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return _with(samples, out)


def estimate_noise(samples):
    out = {}
    for g in GROUPS:
        a = np.asarray(getattr(samples, g), float)
        if g == "quaternion":
            a, _ = _continuous(a)
        d = np.diff(a, 3, axis=0)
        med = np.median(d, axis=0)
        out[g] = MAD_TO_SIGMA * np.median(np.abs(d - med), axis=0) / np.sqrt(20.0)
    return out


def sample_rate(samples):
    t = np.asarray(samples.time, float)
    dt = np.diff(t)
    h = np.median(dt)
    if not np.all(np.abs(dt - h) <= 1e-3 * h):
        raise ValueError("not uniform")
    return 1.0 / h


def lowpass(samples, cutoff_hz, order=4, padlen=None):
    rate = sample_rate(samples)
    sos = signal.butter(order, cutoff_hz, fs=rate, output="sos")
    out = {}
    for g in GROUPS:
        a = np.asarray(getattr(samples, g), float)
        if g == "quaternion":
            a, sign = _continuous(a)
            f = signal.sosfiltfilt(sos, a, axis=0, padlen=padlen)
            f /= np.linalg.norm(f, axis=-1, keepdims=True)
            out[g] = f * sign[..., None]
        else:
            out[g] = signal.sosfiltfilt(sos, a, axis=0, padlen=padlen)
    return _with(samples, out)


def dof_factor_for_filter(rate, cutoff_hz, order=4):
    sos = signal.butter(order, cutoff_hz, fs=rate, output="sos")
    w, h = signal.sosfreqz(sos, worN=1 << 16)
    frac = np.trapezoid(np.abs(h) ** 4, w) / np.pi
    return 1.0 / frac
