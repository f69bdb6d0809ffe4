"""Joint-space recordings: positions, (velocities, accelerations) and torques per joint.

Three inputs, one result (:class:`JointData`, SI, arrays (n_samples, n_joints) in the
joint order of the robot's :class:`~sixdof_id.models.joint_tree.JointTree`):

* a CSV (or Parquet) file with a ``time`` column and, per joint ``{j}``, the columns
  ``{j}.q`` and ``{j}.tau`` and optionally ``{j}.qd`` and ``{j}.qdd``.  A header may carry
  its unit in brackets, ``time [ms]``, ``{j}.q [deg]``, ``{j}.tau [N*mm]``; otherwise SI
  (s, rad or m, N·m or N).  Column order is free, extra columns are ignored;
* the ``.npz`` layout of FloBaRoID's recordings (``times``, ``positions``, ``velocities``,
  ``accelerations``, ``torques``; columns in the URDF's joint order), as it is;
* the six measured groups of the full-wrench layout (``sixdof_id.models.samples.Samples``), turned
  into hinge angles, rates and actuator torques by :func:`joint_data_from_samples`.

Derivatives (:func:`prepare`): positions and logged velocities are low-passed with a
zero-phase Butterworth filter (order 4; ``kernels.filters.sosfiltfilt``, scipy.signal's
without its import) whose cut-off is chosen from the data (:func:`choose_cutoff`) unless
given, then differentiated by central differences (``numpy.gradient``).  Logged velocities
are used when they agree with the derivative of the positions (RMS difference below 25 % of
their RMS); logged accelerations only when they agree with the derivative of the velocities
within 5 % — the check is stated in the notes either way.  Torques are not
filtered.  Irregular time stamps are tested against a uniform clock (:func:`time_base`: the
logged velocities decide) and, when true, the filter and the differences run on a uniform
grid resampled from them (:func:`prepare`); the filter's edge transient is absorbed by a
cubic extension of the record (:func:`lowpass_padded`), so every sample is kept.  Each step
is stated in the notes.

Every problem raises :class:`~sixdof_id.io.DataError` with one sentence naming the file
and the column or key.
"""

from __future__ import annotations

import difflib
import math
import re
from pathlib import Path

import numpy as np

from sixdof_id.io import DataError
from sixdof_id.models.recording import JointData  # noqa: F401  (re-exported)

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
#: stamps whose step spread (std / median) is at most this are regular
REGULAR_SPREAD = 1e-3
#: the zero-phase filter's edge transient: the filter runs over an extension of
#: EDGE_PAD_PERIODS / fc at each end (``lowpass_padded``: a cubic continues value, slope
#: and curvature).
#: The slowest pole pair of the order-4 Butterworth decays with the time constant
#: 1 / (2π·fc·cos(3π/8)) = 0.42 / fc, so 2 / fc is 4.8 time constants (e^-4.8 < 1 %): the
#: transient dies in the padding, not in the record, and no sample is dropped (scipy's
#: default of 15 samples is far shorter than the transient at a low cut-off)
EDGE_PAD_PERIODS = 2.0

_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$")


# ---------------------------------------------------------------------------------------
# readers
# ---------------------------------------------------------------------------------------
def read_joint_data(path, tree, *, robot=None, topic=None) -> JointData:
    """Read ``path`` for ``tree`` (a JointTree): ``.npz``, ``.parquet``, CSV, or a ROS bag /
    MCAP file (``io.rosbag``: its JointState ``topic``, or the only one).

    A CSV without ``{joint}.q`` columns is read as the full-wrench wide CSV for ``robot``
    (a YAML robot; required then) and converted by :func:`joint_data_from_samples`.
    Derivatives are not computed here (see :func:`prepare`).
    """
    from sixdof_id.io import rosbag

    path = Path(path)
    src = str(path)
    if rosbag.is_bag(path):
        return rosbag.read_bag(path, tree, topic)
    if path.is_dir():
        raise DataError(f"{src}: a directory, not a recording (a ROS 2 bag holds metadata.yaml)")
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


def logged_joints(paths, topic=None) -> set[str] | None:
    """The joint names with a ``{joint}.q`` column in every CSV / Parquet file of
    ``paths`` (headers only; units in brackets allowed) or in the JointState ``topic`` of
    every ROS bag / MCAP file, or None when a file has no such columns (a ``.npz`` in the
    model's joint order, a full-wrench CSV).  Files that cannot be read are left to
    :func:`read_joint_data`'s errors (None)."""
    from sixdof_id.io import rosbag

    common = None
    for p in paths:
        path = Path(p)
        if rosbag.is_bag(path):
            try:
                names = rosbag.topic_joint_names(path, topic)
            except DataError:
                return None
            common = names if common is None else common & names
            continue
        if not path.is_file() or path.suffix.lower() == ".npz":
            return None
        try:
            if path.suffix.lower() in (".parquet", ".pq"):
                import pyarrow.parquet as pq

                cols = list(pq.read_schema(path).names)
            else:
                import pandas as pd

                cols = list(pd.read_csv(path, nrows=0, skipinitialspace=True).columns)
        except Exception:  # any reader failure: read_joint_data names it later
            return None
        names = {n[:-2] for n in (_split_unit(c)[0] for c in cols) if n.endswith(".q")}
        if not names:
            return None
        common = names if common is None else common & names
    return common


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


def _scaled(src: str, header: str, values: np.ndarray, scale: float) -> np.ndarray:
    """values × scale (to SI), after refusing a value whose SI magnitude exceeds
    ``units.MAX_SI_MAGNITUDE`` (nothing is multiplied before: no overflow, no warning)."""
    from sixdof_id.io.units import first_too_large, too_large_message

    bad = first_too_large([(header, values, scale)])
    if bad is not None:
        i, name, raw, si = bad
        raise DataError(f"{src}: column {name!r}, data row {i + 1}: " + too_large_message(raw, si))
    return values * scale if scale != 1.0 else values


def _check_magnitude(src: str, what: str, a: np.ndarray, joint_names) -> None:
    """A DataError naming the sample (and joint) of the first value of ``a`` (n,) or
    (n, nj), SI, beyond ``units.MAX_SI_MAGNITUDE``."""
    from sixdof_id.io.units import MAX_SI_MAGNITUDE, too_large_message

    bad = np.abs(a) > MAX_SI_MAGNITUDE
    if bad.any():
        idx = np.argwhere(bad)[0]
        where = f"sample {idx[0] + 1}" + (f", joint {joint_names[idx[1]]!r}" if a.ndim > 1 else "")
        v = float(a[tuple(idx)])
        raise DataError(f"{src}: {what}, {where}: " + too_large_message(v, v))


def _is_stamp_dtype(dtype) -> bool:
    """datetime64 (naive or with a time zone) or timedelta64, any unit."""
    return getattr(dtype, "kind", None) in ("M", "m")


def _stamps_to_seconds(src: str, what: str, stamps) -> np.ndarray:
    """Time stamps (datetime64 / timedelta64 of any unit, a pandas Series or array, time
    zone or not) → float seconds since the first stamp, exactly in integer nanoseconds
    before the one conversion to float.  NaT is refused naming the row."""
    import pandas as pd

    s = pd.Series(stamps)
    if isinstance(s.dtype, pd.DatetimeTZDtype):
        s = s.dt.tz_convert("UTC").dt.tz_localize(None)
    if s.isna().any():
        k = int(np.argmax(s.isna().to_numpy()))
        raise DataError(f"{src}: {what}, data row {k + 1}: missing time stamp (NaT)")
    ns = s.to_numpy().astype("datetime64[ns]" if s.dtype.kind == "M" else "timedelta64[ns]")
    ticks = ns.view(np.int64)
    return (ticks - ticks[0]).astype(float) * 1e-9 if len(ticks) else ticks.astype(float)


def _time_column(src: str, header: str, unit: str | None, series) -> tuple[np.ndarray, str | None]:
    """The ``time`` column in s: numbers (× the header's unit), or time stamps
    (Parquet timestamp / duration of any unit, pandas datetime64 / timedelta64; in a CSV,
    ISO 8601 date-times) as seconds since the first stamp, without a unit in the header.
    Returns (seconds, note or None)."""
    import pandas as pd

    note = None
    if not (_is_stamp_dtype(series.dtype) or pd.api.types.is_numeric_dtype(series.dtype)):
        first = series.dropna()
        if len(first) and isinstance(first.iloc[0], str) and not _looks_numeric(first.iloc[0]):
            try:
                series = pd.to_datetime(series, format="ISO8601", utc=True)
            except (ValueError, TypeError, OverflowError):
                pass  # not date-times: _numeric names the first bad row
    if _is_stamp_dtype(series.dtype):
        if unit:
            raise DataError(
                f"{src}: column {header!r} holds time stamps ({series.dtype}); a unit in the "
                "header applies to numbers only: remove it"
            )
        first = series.iloc[0] if len(series) else None
        note = (
            f"{Path(src).name}: time stamps ({series.dtype}) taken as seconds since the first "
            f"({first})"
        )
        return _stamps_to_seconds(src, f"column {header!r}", series), note
    scale = _unit_factor(src, header, unit, "time")
    return _scaled(src, header, _numeric(src, header, series), scale), None


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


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
    time, time_note = _time_column(src, header, unit, frame[header])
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
            cols.append(_scaled(src, h, _numeric(src, h, frame[h]), _unit_factor(src, h, u, kind)))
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
        time, tuple(tree.joint_names), out["q"], out["tau"], out.get("qd"), out.get("qdd"), src,
        notes=[time_note] if time_note else [],
    )  # fmt: skip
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
    real numbers (text, objects, complex values) or cannot be read.  Time stamps
    (datetime64, timedelta64) become seconds from the first (:func:`_stamps_to_seconds`)."""
    try:
        a = npz[name]
        if a.dtype.kind == "c":  # float() would drop the imaginary parts
            raise TypeError(f"complex dtype {a.dtype}")
        if a.dtype.kind in "mM":
            return _stamps_to_seconds(src, f"array {name!r}", a.reshape(-1))
        return np.asarray(a, dtype=float)
    except DataError:
        raise
    except Exception as exc:  # ValueError, TypeError, zipfile.BadZipFile, OSError
        raise DataError(f"{src}: array {name!r}: expected real numbers ({exc})") from None


#: the .npz arrays :func:`read_npz` loads: (field, member name)
_NPZ_ARRAYS = (
    ("q", "positions"),
    ("tau", "torques"),
    ("qd", "velocities"),
    ("qdd", "accelerations"),
)


def _npz_headers(src: str, path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """The declared (shape, dtype) of the arrays :func:`read_npz` needs, read from each
    member's ``.npy`` header (``numpy.lib.format``) without decompressing its data, and
    checked against the zip's declared uncompressed size (header + shape × itemsize): a
    zip bomb, a truncated or padded member, an object (pickled) array or a header that is
    not an array's is one sentence before anything is loaded."""
    import zipfile

    from numpy.lib import format as npformat

    out = {}
    with zipfile.ZipFile(path) as zf:
        for name in ("times", *(n for _, n in _NPZ_ARRAYS)):
            member = f"{name}.npy"
            try:
                info = zf.getinfo(member)
            except KeyError:
                continue
            try:
                with zf.open(info) as fp:
                    version = npformat.read_magic(fp)
                    if version == (1, 0):
                        shape, fortran, dtype = npformat.read_array_header_1_0(fp)
                    else:
                        shape, fortran, dtype = npformat.read_array_header_2_0(fp)
                    header_bytes = fp.tell()
            except Exception as exc:  # ValueError (not a .npy), BadZipFile, zlib.error
                raise DataError(
                    f"{src}: array {name!r}: not a readable .npy member "
                    f"({' '.join(str(exc).split())[:200]})"
                ) from None
            if dtype.hasobject:
                raise DataError(
                    f"{src}: array {name!r}: expected real numbers; it holds Python objects "
                    "(a pickle, never loaded)"
                )
            count = math.prod(shape)
            if info.file_size != header_bytes + count * dtype.itemsize:
                raise DataError(
                    f"{src}: array {name!r} declares shape {shape} of {dtype} "
                    f"({count * dtype.itemsize} bytes) but its zip member holds "
                    f"{info.file_size - header_bytes} bytes of data; the file is damaged"
                )
            out[name] = (tuple(int(k) for k in shape), dtype)
    return out


def _check_npz_sizes(src: str, headers: dict, nj: int, joint_names) -> None:
    """Refuse, before loading, arrays whose declared shapes do not fit the ``times`` and
    the joints, and a record whose float64 arrays would exceed the memory budget."""
    from sixdof_id.core.memory import memory_budget

    if "times" not in headers:
        return
    n = math.prod(headers["times"][0])
    for _, name in _NPZ_ARRAYS:
        if name in headers and headers[name][0] != (n, nj):
            raise DataError(
                f"{src}: array {name!r} has shape {headers[name][0]}; expected ({n}, {nj}) "
                f"for {n} times and the {nj} joints {', '.join(joint_names)}"
            )
    need = 8 * n * (1 + nj * sum(name in headers for _, name in _NPZ_ARRAYS))
    budget = memory_budget()
    if need > budget:
        raise DataError(
            f"{src}: {n} samples of {nj} joints need {need / 2**20:.4g} MiB as float64, "
            f"more than the memory budget of {budget / 2**20:.4g} MiB "
            "(SIXDOF_ID_MEMORY_BUDGET); split the recording"
        )


def read_npz(path, tree) -> JointData:
    """FloBaRoID's ``.npz`` recording: ``times`` (n,), ``positions``, ``velocities``,
    ``accelerations``, ``torques`` (n, n_joints), SI, columns in the tree's joint order.

    Every member's header is read and checked first (:func:`_npz_headers`,
    :func:`_check_npz_sizes`): shapes, dtypes and sizes are known before any array is
    decompressed, so a zip bomb costs nothing."""
    import zipfile

    src = str(path)
    if not zipfile.is_zipfile(path):  # np.load would read it as .npy or try a pickle
        raise DataError(f"{src}: not a .npz file (not a zip archive of arrays)")
    try:
        headers = _npz_headers(src, path)
        _check_npz_sizes(src, headers, tree.n_joints, tree.joint_names)
        npz = np.load(path, allow_pickle=False)
    except DataError:
        raise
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
        for key, name in _NPZ_ARRAYS:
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
            _check_magnitude(src, f"array {name!r}", a, tree.joint_names)
            arrays[key] = a
    if not np.all(np.isfinite(t)):
        raise DataError(f"{src}: array 'times' holds values that are not finite numbers")
    _check_magnitude(src, "array 'times'", t, ())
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
    from sixdof_id.core.rotations import rotation_from_quaternion
    from sixdof_id.generator.simulate import rest_quaternions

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
    """(least-squares uniform clock through the stamps, note), or (t, None) for stamps
    whose step spread is at most 0.1 % (regular already).  Whether the clock or the stamps
    are the true sample times is decided by :func:`time_base` from the data."""
    dt = np.diff(t)
    T = float(np.median(dt))
    spread = float(np.std(dt) / T)
    if spread <= REGULAR_SPREAD:
        return t, None
    k = np.arange(len(t))
    T_fit, t0 = np.polyfit(k, t, 1)
    clock = t0 + T_fit * k
    dev = float(np.max(np.abs(t - clock)) / T_fit)
    return clock, (
        f"time stamps irregular (step spread {100 * spread:.0f} % of {1e3 * T:.3g} ms, "
        f"steps {1e3 * dt.min():.3g}–{1e3 * dt.max():.3g} ms, up to {dev:.3g} periods off a "
        f"uniform {1 / T_fit:.4g} Hz clock)"
    )


def time_base(t: np.ndarray, q: np.ndarray, qd: np.ndarray | None):
    """Which times the samples were taken at: ``(times, regular, note)``.

    Regular stamps (step spread ≤ ``REGULAR_SPREAD``) are kept.  For irregular stamps two
    hypotheses are tested: the stamps are the true sample times, or the samples were taken
    on a uniform clock and stamped with jitter (the least-squares clock through the
    stamps, :func:`uniform_clock`).  With logged velocities the hypothesis under which
    they agree better with the central-difference derivative of the positions (relative
    RMS) wins; without them the stamps are kept (nothing says they are wrong).  ``regular``
    tells whether the returned times are uniform.
    """
    clock, note = uniform_clock(t)
    if note is None:
        return t, True, None
    if qd is None:
        return t, False, note + "; no logged velocities to test a uniform clock: stamps kept"

    def dis(times):
        d = np.gradient(q, times, axis=0)
        return _rms(qd - d) / max(_rms(qd), np.finfo(float).tiny)

    e_true, e_clock = dis(t), dis(clock)
    said = (
        f"; the logged velocities agree with d/dt of the positions to {100 * e_true:.2g} % "
        f"RMS on the stamps and {100 * e_clock:.2g} % on the uniform clock"
    )
    if e_clock < e_true:
        return clock, True, note + said + ": jitter of a uniform clock, which is used"
    return t, False, note + said + ": the stamps are true and kept"


def choose_cutoff(x: np.ndarray, fs: float) -> float:
    """Low-pass cut-off (Hz) where the signal of ``x`` (n, k) ends, from its spectrum.

    The Welch power spectrum (Hann, segments of ≈ 2 s) of each linearly detrended column
    has a white noise floor N (the median level over the top quarter of the band); the
    signal ends at the highest frequency where the spectrum is still above
    max(NOISE_MARGIN·N, DYNAMIC_RANGE·peak).  The cut-off is the largest such frequency
    over the columns, at least 4 frequency bins and at most 0.45·fs.
    """
    from sixdof_id.kernels.filters import detrend_linear, welch_density

    n = x.shape[0]
    nper = int(min(n, max(64, 2 ** round(math.log2(max(2.0 * fs, 64.0))))))
    f, P = welch_density(detrend_linear(x), fs, nper)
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

    Time base (:func:`time_base`): irregular stamps that are the true sample times are,
    for filtering, resampled onto a uniform grid over the same span at the median rate or
    a little above (cubic splines through q and the logged q̇, q̈); the Butterworth filter
    and the central differences run there, and the filtered q and its derivatives are
    brought back to the stamps by cubic splines, so the fit uses the measured torques at
    their own times (never interpolated).  Without filtering the central differences use
    the stamps themselves (second order on a non-uniform grid).  The filter starts and
    ends in a cubic extension of ``EDGE_PAD_PERIODS / fc`` (:func:`lowpass_padded`; its
    transient decays there), so every sample is kept: a validation record is predicted at
    all its samples, as a user's own script scores it, and the cross-validation of the
    cut-off sees the ends of the records.  Every step is stated in the notes.
    """
    from sixdof_id.kernels.filters import butter_lowpass

    notes = list(data.notes)
    deriv = dict(data.derivatives)
    if data.qd is not None and data.qdd is not None and not filter_:
        return JointData(
            data.time, data.joint_names, data.q, data.tau, data.qd, data.qdd, data.source,
            None, notes, deriv,
        )  # fmt: skip
    t, regular, note = time_base(data.time, data.q, data.qd)
    if note:
        notes.append(note)
    logged = {"q": data.q, "qd": data.qd, "qdd": data.qdd}
    back = None  # grid → stamps
    if filter_ and not regular:
        from scipy.interpolate import CubicSpline  # only here: 0.4 s to import

        span = float(t[-1] - t[0])
        n_grid = int(math.ceil(span / float(np.median(np.diff(t))))) + 1
        grid = t[0] + span * np.arange(n_grid) / (n_grid - 1)
        logged = {
            k: None if x is None else CubicSpline(t, x, axis=0)(grid) for k, x in logged.items()
        }
        stamps = t

        def back(x):
            return CubicSpline(grid, x, axis=0)(stamps)

        notes.append(
            f"resampled onto a uniform {(n_grid - 1) / span:.4g} Hz grid (cubic splines) for "
            "filtering and differentiation; the results are interpolated back to the stamps "
            "(cubic splines), where the measured torques are used as logged"
        )
        t = grid
    fs = 1.0 / float(np.median(np.diff(t)))
    src = logged["qd"] if logged["qd"] is not None else logged["q"]
    if filter_:
        fc = float(cutoff) if cutoff is not None else choose_cutoff(src, fs)
        if not (0 < fc < 0.5 * fs):
            raise DataError(
                f"{data.source}: low-pass cut-off {fc:g} Hz is outside (0, {0.5 * fs:g}) Hz, "
                "the band of this recording"
            )
        sos = butter_lowpass(FILTER_ORDER, fc, fs)
        padlen = int(math.ceil(EDGE_PAD_PERIODS * fs / fc))

        def lp(x):
            return lowpass_padded(sos, x, padlen, int(math.ceil(fs / fc)))

        how = "chosen from the spectrum" if cutoff is None else "given"
        notes.append(
            f"zero-phase Butterworth low-pass (order {FILTER_ORDER}, forwards-backwards), "
            f"cut-off {fc:.3g} Hz ({how}), padded at each end by a cubic extension of "
            f"{EDGE_PAD_PERIODS:g}/fc = {1e3 * padlen / fs:.4g} ms where the filter's edge "
            "transient decays (no sample dropped), then central differences"
        )
    else:
        fc = None

        def lp(x):
            return x

    qf = lp(logged["q"])
    chain, of = [qf], "positions"  # q, q̇, q̈: each logged or the derivative of the one before
    for key, what, tol, derived_how, fmt, rejected in _DERIVATIVES:
        derived = np.gradient(chain[-1], t, axis=0, edge_order=2)
        chosen, deriv[key] = _logged_or_derived(
            logged[key], derived, lp, notes, tol=tol, what=what, of=of,
            derived_how=derived_how, fmt=fmt, rejected=rejected,
        )  # fmt: skip
        chain.append(chosen)
        of = what
    if back is not None:
        chain = [back(x) for x in chain]
    q_out, qd, qdd = chain
    out = JointData(
        data.time, data.joint_names, q_out, data.tau, qd, qdd, data.source, fc, notes, deriv
    )
    return out


def lowpass_padded(sos, x: np.ndarray, padlen: int, window: int) -> np.ndarray:
    """Zero-phase ``sosfiltfilt`` of x (n, k), uniformly sampled, over a record extended at
    each end by ``padlen`` samples of the cubic least-squares fit to its first (last)
    ``window`` samples, then cut back to n.

    The cubic continues the value, the slope and the curvature through the ends, so the
    filter's edge transient decays in the extension.  scipy's odd extension keeps the slope
    but flips the curvature: on seeded multisines (0.2–2.5 Hz, 200 Hz, 10 Hz cut-off) the
    RMS error of q̈ over the first and last 40 ms was 67 % of the RMS q̈ (median), against
    8 % with the cubic over one period of the cut-off extended by two; a quadratic, a
    longer window or a shorter extension did worse (``tests/test_joint_data.py``).
    """
    from sixdof_id.kernels.filters import sosfiltfilt

    x = np.asarray(x, dtype=float)
    n = len(x)
    m = int(min(max(window, 4), n))
    if n < 4:
        return sosfiltfilt(sos, x, padlen=n - 1)
    k = np.arange(1, padlen + 1, dtype=float)
    u = np.arange(m, dtype=float)
    head = np.polyfit(u, x[:m], 3)  # (4, k) in the sample index from the first sample
    tail = np.polyfit(u, x[n - m :][::-1], 3)  # from the last sample, backwards
    V = np.vander(-k, 4)  # (padlen, 4): indices before the first (after the last) sample
    pre = (V @ head.reshape(4, -1)).reshape((padlen,) + x.shape[1:])[::-1]
    post = (V @ tail.reshape(4, -1)).reshape((padlen,) + x.shape[1:])
    y = sosfiltfilt(sos, np.concatenate([pre, x, post]), padtype=None)
    return y[padlen : padlen + n]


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
