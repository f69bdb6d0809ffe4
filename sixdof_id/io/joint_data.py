"""Joint-space recordings: positions, (velocities, accelerations) and torques per joint.

Three inputs, one result (:class:`JointData`, SI, arrays (n_samples, n_joints) in the
joint order of the robot's :class:`~sixdof_id.joint_space.JointTree`):

* a CSV (or Parquet) file with a ``time`` column and, per joint ``{j}``, the columns
  ``{j}.q`` and ``{j}.tau`` and optionally ``{j}.qd`` and ``{j}.qdd``.  A header may carry
  its unit in brackets, ``time [ms]``, ``{j}.q [deg]``, ``{j}.tau [N*mm]``; otherwise SI
  (s, rad or m, N·m or N).  Column order is free, extra columns are ignored;
* the ``.npz`` layout of FloBaRoID's recordings (``times``, ``positions``, ``velocities``,
  ``accelerations``, ``torques``; columns in the URDF's joint order), as it is;
* the six measured groups of the full-wrench layout (``sixdof_id.samples.Samples``), turned
  into hinge angles, rates and actuator torques by :func:`joint_data_from_samples`.

Derivatives (:func:`prepare`): positions and logged velocities are low-passed with a
zero-phase Butterworth filter (``scipy.signal.sosfiltfilt``, order 4) whose cut-off is
chosen from the data (:func:`choose_cutoff`) unless given, then differentiated by central
differences (``numpy.gradient``).  Logged velocities are used when they agree with the
derivative of the positions (RMS difference below 25 % of their RMS); logged accelerations
only when they agree with the derivative of the velocities within 5 % — the check is
stated in the notes either way.  Torques are not filtered.  When the time stamps jitter
but stay within a few sample periods of a uniform clock (a logger stamping samples taken
on a fixed clock), the derivatives use the uniform clock; this is stated too.

Every problem raises :class:`~sixdof_id.io.DataError` with one sentence naming the file
and the column or key.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sixdof_id.io import DataError

#: logged velocities are trusted when RMS(qd_logged − d/dt q) ≤ this × RMS(qd_logged)
VELOCITY_AGREEMENT = 0.25
#: logged accelerations are trusted when RMS(qdd_logged − d/dt qd) ≤ this × RMS(qdd_logged)
ACCELERATION_AGREEMENT = 0.05
#: Butterworth order of the zero-phase low-pass (effective order 8 forwards-backwards)
FILTER_ORDER = 4
#: cut-off rule: the signal ends where the position spectrum falls below the larger of
#: NOISE_MARGIN × the noise floor and DYNAMIC_RANGE × its peak
NOISE_MARGIN = 100.0
DYNAMIC_RANGE = 1e-9
#: time stamps within this many sample periods of a uniform clock count as clock jitter
JITTER_PERIODS = 2.0

_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$")


@dataclass
class JointData:
    """One recording in joint space, SI units.

    time : (n,), s, strictly increasing.  q, qd, qdd, tau : (n, n_joints); rad or m,
    rad/s or m/s, rad/s² or m/s², N·m or N, joints in ``joint_names`` order.  qd / qdd
    may be None before :func:`prepare` when the file has none.  cutoff_hz : the low-pass
    cut-off used (None: no filtering).  notes : what was done, in words.
    """

    time: np.ndarray
    joint_names: tuple[str, ...]
    q: np.ndarray
    tau: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    source: str = "<memory>"
    cutoff_hz: float | None = None
    notes: list[str] = field(default_factory=list)
    derivatives: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return len(self.time)

    def subset(self, mask) -> JointData:
        """The samples where ``mask`` (bool (n,)) holds."""
        pick = lambda x: None if x is None else x[mask]  # noqa: E731
        return JointData(
            self.time[mask],
            self.joint_names,
            self.q[mask],
            self.tau[mask],
            pick(self.qd),
            pick(self.qdd),
            self.source,
            self.cutoff_hz,
            list(self.notes),
            dict(self.derivatives),
        )


# ---------------------------------------------------------------------------------------
# readers
# ---------------------------------------------------------------------------------------
def read_joint_data(path, tree, *, robot=None) -> JointData:
    """Read ``path`` for ``tree`` (a JointTree): ``.npz``, ``.parquet`` or CSV.

    A CSV without ``{joint}.q`` columns is read as the full-wrench wide CSV for ``robot``
    (a YAML robot; required then) and converted by :func:`joint_data_from_samples`.
    Derivatives are not computed here (see :func:`prepare`).
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise DataError(f"{src}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return read_npz(path, tree)
    if suffix in (".parquet", ".pq"):
        frame = _read_parquet(path)
    else:
        frame = _read_csv(path)
    cols = [_split_unit(c)[0] for c in frame.columns]
    if not any(c.endswith(".q") for c in cols) and robot is not None:
        from sixdof_id.io.load import load_samples

        samples = load_samples(src, robot)
        return joint_data_from_samples(robot, samples, tree)
    return _from_frame(frame, tree, src)


def _read_csv(path: Path):
    import pandas as pd

    try:
        return pd.read_csv(path, skipinitialspace=True)
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text CSV file (cannot decode it as UTF-8)") from None
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: the file is empty; expected a header and data rows") from None
    except pd.errors.ParserError as exc:
        msg = " ".join(str(exc).split())
        raise DataError(f"{path}: not a valid CSV ({msg})") from None


def _read_parquet(path: Path):
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise DataError(
            f"{path}: reading Parquet needs pyarrow; install the extra: pip install "
            "'sixdof-id[fast]'"
        ) from None
    try:
        return pq.read_table(path).to_pandas()
    except Exception as exc:  # pyarrow raises ArrowInvalid / OSError with its reason
        raise DataError(f"{path}: not a readable Parquet file ({exc})") from None


def _split_unit(header: str) -> tuple[str, str | None]:
    m = _UNIT_RE.match(str(header))
    if m:
        return m.group("name").strip(), m.group("unit").strip()
    return str(header).strip(), None


def _unit_factor(src, header, unit, kind) -> float:
    if unit is None or unit == "":
        return 1.0
    from sixdof_id.io.units import UnitError, factor

    try:
        return factor(kind, unit)
    except UnitError as exc:
        raise DataError(f"{src}: column {header!r}: {exc}") from None


def _kinds(jtype: str) -> dict[str, str]:
    if jtype == "prismatic":
        return {
            "q": "length",
            "qd": "velocity",
            "qdd": "acceleration",
            "tau": "force",
        }
    return {
        "q": "angle",
        "qd": "angular_velocity",
        "qdd": "angular_acceleration",
        "tau": "moment",
    }


def _numeric(src, header, series) -> np.ndarray:
    import pandas as pd

    vals = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(vals) & ~series.isna().to_numpy()
    if np.any(bad):
        k = int(np.argmax(bad))
        raise DataError(
            f"{src}: column {header!r}, data row {k + 1}: {series.iloc[k]!r} is not a number"
        )
    if not np.all(np.isfinite(vals)):
        k = int(np.argmax(~np.isfinite(vals)))
        raise DataError(
            f"{src}: column {header!r}, data row {k + 1}: {float(vals[k])!r} is not a finite "
            "number; remove or fill the missing samples"
        )
    return vals


def _from_frame(frame, tree, src: str) -> JointData:
    by_name: dict[str, tuple[str, str | None]] = {}
    for c in frame.columns:
        name, unit = _split_unit(c)
        if name in by_name:
            raise DataError(f"{src}: column {name!r} appears twice")
        by_name[name] = (c, unit)
    if "time" not in by_name:
        raise DataError(f"{src}: no 'time' column; expected time plus <joint>.q and <joint>.tau")
    header, unit = by_name["time"]
    time = _numeric(src, header, frame[header]) * _unit_factor(src, header, unit, "time")
    out: dict[str, np.ndarray] = {}
    present = {"qd": True, "qdd": True}
    for key in ("q", "tau", "qd", "qdd"):
        cols = []
        for j, jname in enumerate(tree.joint_names):
            col = f"{jname}.{key}"
            if col not in by_name:
                if key in ("qd", "qdd"):
                    present[key] = False
                    break
                raise DataError(f"{src}: {_missing(col, by_name, tree)}")
            h, u = by_name[col]
            kind = _kinds(tree.joint_types[j])[key]
            cols.append(_numeric(src, h, frame[h]) * _unit_factor(src, h, u, kind))
        if key in ("qd", "qdd") and not present[key]:
            partial = [f"{jn}.{key}" for jn in tree.joint_names if f"{jn}.{key}" in by_name]
            if partial:
                raise DataError(
                    f"{src}: column {partial[0]!r} is given but "
                    f"{_first_missing(tree, key, by_name)!r} is not; give .{key} for every "
                    "joint or for none"
                )
            continue
        out[key] = np.stack(cols, axis=1) if cols else np.zeros((len(time), 0))
    data = JointData(
        time, tuple(tree.joint_names), out["q"], out["tau"], out.get("qd"), out.get("qdd"), src
    )
    _check_time(src, "time", data.time)
    return data


def _first_missing(tree, key, by_name) -> str:
    return next(f"{j}.{key}" for j in tree.joint_names if f"{j}.{key}" not in by_name)


def _missing(col: str, by_name, tree) -> str:
    close = difflib.get_close_matches(col, list(by_name), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    joint = col.rsplit(".", 1)[0]
    return (
        f"no column {col!r}{hint}; the robot has joints {', '.join(tree.joint_names)} and "
        f"each needs .q and .tau (joint {joint!r} is missing)"
    )


def _check_time(src: str, name: str, t: np.ndarray) -> None:
    if len(t) < 3:
        raise DataError(f"{src}: {name}: {len(t)} samples; expected at least 3")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise DataError(
            f"{src}: {name}, data row {k + 2}: time {float(t[k + 1])!r} does not increase "
            f"(previous {float(t[k])!r}); expected strictly increasing times in s"
        )


NPZ_KEYS = {"time": "times", "q": "positions", "qd": "velocities", "qdd": "accelerations"}


def _npz_floats(npz, src: str, name: str) -> np.ndarray:
    """Array ``name`` of an open .npz as float64; DataError naming it where it holds no
    real numbers (text, objects, complex values) or cannot be read."""
    try:
        a = npz[name]
        if a.dtype.kind == "c":  # float() would drop the imaginary parts
            raise TypeError(f"complex dtype {a.dtype}")
        return np.asarray(a, dtype=float)
    except Exception as exc:  # ValueError, TypeError, zipfile.BadZipFile, OSError
        raise DataError(f"{src}: array {name!r}: expected real numbers ({exc})") from None


def read_npz(path, tree) -> JointData:
    """FloBaRoID's ``.npz`` recording: ``times`` (n,), ``positions``, ``velocities``,
    ``accelerations``, ``torques`` (n, n_joints), SI, columns in the tree's joint order."""
    import zipfile

    src = str(path)
    if not zipfile.is_zipfile(path):  # np.load would read it as .npy or try a pickle
        raise DataError(f"{src}: not a .npz file (not a zip archive of arrays)")
    try:
        npz = np.load(path, allow_pickle=False)
    except Exception as exc:  # zipfile.BadZipFile, ValueError, OSError
        raise DataError(f"{src}: not a readable .npz file ({exc})") from None
    with npz:
        keys = set(npz.files)
        for k in ("times", "positions", "torques"):
            if k not in keys:
                raise DataError(
                    f"{src}: no array {k!r}; expected the keys times, positions, torques "
                    f"(and optionally velocities, accelerations), got {', '.join(sorted(keys))}"
                )
        t = _npz_floats(npz, src, "times").reshape(-1)
        arrays = {}
        nj = tree.n_joints
        for key, name in (
            ("q", "positions"),
            ("tau", "torques"),
            ("qd", "velocities"),
            ("qdd", "accelerations"),
        ):
            if name not in keys:
                continue
            a = _npz_floats(npz, src, name)
            if a.shape != (len(t), nj):
                raise DataError(
                    f"{src}: array {name!r} has shape {a.shape}; expected ({len(t)}, {nj}) "
                    f"for {len(t)} times and the {nj} joints {', '.join(tree.joint_names)}"
                )
            if not np.all(np.isfinite(a)):
                r, c = np.argwhere(~np.isfinite(a))[0]
                raise DataError(
                    f"{src}: array {name!r}, sample {r + 1}, joint {tree.joint_names[c]!r}: "
                    f"{float(a[r, c])!r} is not a finite number"
                )
            arrays[key] = a
    if not np.all(np.isfinite(t)):
        raise DataError(f"{src}: array 'times' holds values that are not finite numbers")
    _check_time(src, "times", t)
    return JointData(
        t - t[0],
        tuple(tree.joint_names),
        arrays["q"],
        arrays["tau"],
        arrays.get("qd"),
        arrays.get("qdd"),
        src,
        notes=[f"{Path(src).name}: time stamps shifted to start at 0 (first {t[0]:.6f} s)"],
    )


# ---------------------------------------------------------------------------------------
# full-wrench samples → joint space
# ---------------------------------------------------------------------------------------
def joint_data_from_samples(robot, samples, tree=None) -> JointData:
    """Hinge angles, rates and actuator torques from the six measured groups.

    For hinge j with world axis u_j = A_j·s_c (parent p, ground for the root):
    θ_j from the relative rotation (A_p·(A_p^rest)ᵀ·A_j^rest)ᵀ·A_j = Rot(s_c, θ_j)
    (SPEC §7), unwrapped; θ̇_j = u_j·(ω_j − ω_p); θ̈_j = u_j·(ω̇_j − ω̇_p) (u̇ = ω_p × u is
    orthogonal to u); τ_j = u_j·M_j, the moment of the hinge on its outer body about the
    hinge point.  Exact: no differentiation, no filtering.
    """
    from sixdof_id.quaternion import rotation_from_quaternion
    from sixdof_id.simulate import rest_quaternions

    A = rotation_from_quaternion(samples.quaternion)  # (n, nb, 3, 3), world from body
    rest = rotation_from_quaternion(rest_quaternions(robot))
    n, nb = samples.quaternion.shape[:2]
    theta = np.empty((n, nb))
    thd = np.empty((n, nb))
    thdd = np.empty((n, nb))
    tau = np.empty((n, nb))
    for j, joint in enumerate(robot.joints):
        p = joint.parent_index
        if p < 0:
            Ap, Ap_rest = np.eye(3), np.eye(3)
            wp = wdp = np.zeros(3)
        else:
            Ap, Ap_rest = A[:, p], rest[p]
            wp, wdp = samples.omega[:, p], samples.omegadot[:, p]
        base = Ap @ (Ap_rest.T @ rest[j])
        Rrel = np.swapaxes(base, -1, -2) @ A[:, j]
        s = np.asarray(joint.axis_child, dtype=float)
        vee = 0.5 * np.stack(
            [
                Rrel[:, 2, 1] - Rrel[:, 1, 2],
                Rrel[:, 0, 2] - Rrel[:, 2, 0],
                Rrel[:, 1, 0] - Rrel[:, 0, 1],
            ],
            axis=-1,
        )
        cos = 0.5 * (np.trace(Rrel, axis1=-2, axis2=-1) - 1.0)
        theta[:, j] = np.unwrap(np.arctan2(vee @ s, cos))
        u = A[:, j] @ s
        thd[:, j] = np.einsum("na,na->n", u, samples.omega[:, j] - wp)
        thdd[:, j] = np.einsum("na,na->n", u, samples.omegadot[:, j] - wdp)
        tau[:, j] = np.einsum("na,na->n", u, samples.moment[:, j])
    names = tuple(j.name for j in robot.joints)
    if tree is not None and tuple(tree.joint_names) != names:
        raise DataError(f"{samples.source}: the data's hinges {names} are not the robot's joints")
    return JointData(
        np.asarray(samples.time, dtype=float),
        names,
        theta,
        tau,
        thd,
        thdd,
        samples.source,
        notes=["joint angles, rates and torques from the measured body groups (exact)"],
        derivatives={"qd": "from ω", "qdd": "from ω̇"},
    )


# ---------------------------------------------------------------------------------------
# filtering and differentiation
# ---------------------------------------------------------------------------------------
def uniform_clock(t: np.ndarray) -> tuple[np.ndarray, str | None]:
    """(time base for derivatives, note).  Jittery stamps close to a uniform clock (every
    stamp within ``JITTER_PERIODS`` periods of t0 + k·T, T the median step, and the step's
    spread above 0.1 %) are replaced by that clock; otherwise the stamps are kept."""
    dt = np.diff(t)
    T = float(np.median(dt))
    spread = float(np.std(dt) / T)
    if spread <= 1e-3:
        return t, None
    k = np.arange(len(t))
    # least-squares clock through the stamps
    T_fit, t0 = np.polyfit(k, t, 1)
    clock = t0 + T_fit * k
    dev = float(np.max(np.abs(t - clock)) / T_fit)
    if dev <= JITTER_PERIODS:
        return clock, (
            f"time stamps jitter (step spread {100 * spread:.0f} % of {1e3 * T:.3g} ms) but "
            f"stay within {dev:.2g} periods of a uniform {1 / T_fit:.4g} Hz clock; "
            "derivatives use that clock"
        )
    return t, (
        f"time stamps irregular (step spread {100 * spread:.0f} %, up to {dev:.3g} periods "
        "off a uniform clock); derivatives use the stamps"
    )


def choose_cutoff(x: np.ndarray, fs: float) -> float:
    """Low-pass cut-off (Hz) where the signal of ``x`` (n, k) ends, from its spectrum.

    The Welch power spectrum (Hann, segments of ≈ 2 s) of each linearly detrended column
    has a white noise floor N (the median level over the top quarter of the band); the
    signal ends at the highest frequency where the spectrum is still above
    max(NOISE_MARGIN·N, DYNAMIC_RANGE·peak).  The cut-off is the largest such frequency
    over the columns, at least 4 frequency bins and at most 0.45·fs.
    """
    from scipy import signal

    n = x.shape[0]
    nper = int(min(n, max(64, 2 ** round(math.log2(max(2.0 * fs, 64.0))))))
    f, P = signal.welch(signal.detrend(x, axis=0), fs=fs, axis=0, nperseg=nper)
    top = f >= 0.75 * f[-1]
    floor = np.median(P[top], axis=0)
    thresh = np.maximum(NOISE_MARGIN * floor, DYNAMIC_RANGE * P.max(axis=0))
    above = P > thresh
    ends = [
        f[np.nonzero(above[:, c])[0].max()] if above[:, c].any() else f[1]
        for c in range(x.shape[1])
    ]
    return float(np.clip(max(ends), 4 * f[1], 0.45 * fs))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def prepare(data: JointData, cutoff: float | None = None, *, filter_=True) -> JointData:
    """Fill q̇ and q̈ (module docstring): zero-phase low-pass, then central differences.

    cutoff : Hz, or None to choose it from the positions (:func:`choose_cutoff`).
    filter_ : False to skip filtering (exact data, e.g. simulated).  Returns a new
    :class:`JointData` with ``cutoff_hz``, ``notes`` and ``derivatives`` filled in.
    """
    from scipy import signal

    notes = list(data.notes)
    deriv = dict(data.derivatives)
    if data.qd is not None and data.qdd is not None and not filter_:
        return JointData(
            data.time, data.joint_names, data.q, data.tau, data.qd, data.qdd, data.source,
            None, notes, deriv,
        )  # fmt: skip
    t, note = uniform_clock(data.time)
    if note:
        notes.append(note)
    fs = 1.0 / float(np.median(np.diff(t)))
    src = data.qd if data.qd is not None else data.q
    if filter_:
        fc = float(cutoff) if cutoff is not None else choose_cutoff(src, fs)
        if not (0 < fc < 0.5 * fs):
            raise DataError(
                f"{data.source}: low-pass cut-off {fc:g} Hz is outside (0, {0.5 * fs:g}) Hz, "
                "the band of this recording"
            )
        sos = signal.butter(FILTER_ORDER, fc, fs=fs, output="sos")
        padlen = min(3 * (2 * len(sos) + 1), data.n_samples - 1)

        def lp(x):
            return signal.sosfiltfilt(sos, x, axis=0, padlen=padlen)

        how = "chosen from the spectrum" if cutoff is None else "given"
        notes.append(
            f"zero-phase Butterworth low-pass (order {FILTER_ORDER}, forwards-backwards), "
            f"cut-off {fc:.3g} Hz ({how}), then central differences"
        )
    else:
        fc = None

        def lp(x):
            return x

    qf = lp(data.q)
    chain, of = [qf], "positions"  # q, q̇, q̈: each logged or the derivative of the one before
    for key, what, tol, derived_how, fmt, rejected in _DERIVATIVES:
        derived = np.gradient(chain[-1], t, axis=0)
        chosen, deriv[key] = _logged_or_derived(
            getattr(data, key), derived, lp, notes, tol=tol, what=what, of=of,
            derived_how=derived_how, fmt=fmt, rejected=rejected,
        )  # fmt: skip
        chain.append(chosen)
        of = what
    _, qd, qdd = chain
    return JointData(
        data.time, data.joint_names, qf, data.tau, qd, qdd, data.source, fc, notes, deriv
    )


#: the derivatives :func:`prepare` fills, in order: (field, what they are, the relative RMS
#: tolerance of a logged one against the derivative of the signal before, how the derived
#: one is obtained, the format of a rejected one's disagreement in %, what the note adds)
_DERIVATIVES = (
    ("qd", "velocities", VELOCITY_AGREEMENT, "d/dt of the filtered positions", "{:.0f}",
     " (over {limit}: wrong units or another signal?); derived ones used"),
    ("qdd", "accelerations", ACCELERATION_AGREEMENT, "d/dt of the velocities", "{:.1f}",
     " (over {limit}); not trusted, derived ones used"),
)  # fmt: skip


def _logged_or_derived(logged, derived, lp, notes, *, tol, what, of, derived_how, fmt, rejected):
    """The logged signal (low-passed by ``lp``) where it agrees with ``derived``, the
    derivative of the ``of`` signal, to ``tol`` relative RMS, else ``derived``; the choice
    is said in ``notes``.  Returns (signal, how it was obtained)."""
    if logged is None:
        return derived, derived_how
    lf = lp(logged)
    dis = _rms(lf - derived) / max(_rms(lf), np.finfo(float).tiny)
    if dis <= tol:
        notes.append(
            f"logged {what} agree with the derivative of the {of} to "
            f"{100 * dis:.1f} % RMS; used (filtered)"
        )
        return lf, "logged (filtered)"
    limit = f"{100 * tol:.0f} %"
    notes.append(
        f"logged {what} differ from the derivative of the {of} by "
        f"{fmt.format(100 * dis)} % RMS" + rejected.format(limit=limit)
    )
    return derived, derived_how


def check_units(data: JointData, tree) -> None:
    """Positions far outside the joint limits (beyond 1.5× the range about its middle) mean
    wrong units (degrees in a rad column?): one sentence naming the joint."""
    for j, name in enumerate(tree.joint_names):
        lo, hi = tree.q_min[j], tree.q_max[j]
        if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
            continue
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        k = int(np.argmax(np.abs(data.q[:, j] - mid)))
        if abs(data.q[k, j] - mid) > 1.5 * half:
            unit = "m" if tree.joint_types[j] == "prismatic" else "rad"
            raise DataError(
                f"{data.source}: joint {name!r} reaches q = {data.q[k, j]:.4g} {unit}, "
                f"far outside its limits [{lo:.4g}, {hi:.4g}] {unit}; wrong units? (a CSV "
                f"header may state them, e.g. '{name}.q [deg]')"
            )
