"""The `solve` job as a library call: samples in, plain data out (SPEC §5–6, INTERFACES).

``solve(robot, samples, ...)`` selects the sample times, identifies the parameters,
computes λ and the hinge constraint wrenches at every chosen sample, runs the closing check
(forward solve of Eq. 66) and the data check, and returns a :class:`SolveResult` whose
:meth:`~SolveResult.to_dict` is exactly the JSON of INTERFACES.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# the memory budget of one pass in memory (a record beyond it streams): ``core.memory``
from sixdof_id.core.memory import MEMORY_BUDGET, MEMORY_BUDGET_ENV, memory_budget  # noqa: F401
from sixdof_id.core.numeric import finite_or_none as _finite
from sixdof_id.core.numeric import nanmax_or_none as _nanmax
from sixdof_id.equations.constraints import rank_report
from sixdof_id.equations.dynamics import constraint_wrenches
from sixdof_id.models.state import state_from_samples
from sixdof_id.options import DEFAULT_ENGINE, SolveOptions, merged, split_options
from sixdof_id.wrench.identify import (
    Identification,
    identify,
    identify_from_statistics,
    regressors,
    structural_analysis,
)

#: relative data residual ‖Φ_q·q̈ − ζ‖ above which the data do not fit the model
DATA_RESIDUAL_RTOL = 1e-6
#: relative residual of the multiplier solve above which λ cannot balance the dynamics
MULTIPLIER_RESIDUAL_RTOL = 1e-6


@dataclass
class SolveResult:
    """Everything `solve` computed.  Arrays are per chosen sample (n,)."""

    robot: object
    times: np.ndarray
    interpolated: np.ndarray
    identification: Identification
    form: str
    lam: np.ndarray  # (n, 6·nh), NaN where not valid
    lam_valid: np.ndarray  # (n,) bool
    force: np.ndarray  # (n, nh, 3) constraint force on B_j, N, world
    moment: np.ndarray  # (n, nh, 3) ideal constraint moment about O_j, N·m, world
    phi_q_rank: np.ndarray  # (n,)
    deficient_rows: list[str]
    multiplier_residual: np.ndarray  # (n,) relative
    data_residual: np.ndarray  # (n,) absolute ‖Φ_q·q̈ − ζ‖
    data_residual_rel: np.ndarray  # (n,)
    closing_error: np.ndarray  # (n,) ‖q̈_fwd − q̈‖/‖q̈‖
    closing_substitutes: list[str]
    source: str = "<memory>"
    notes: list[str] = field(default_factory=list)
    data_rtol: float = DATA_RESIDUAL_RTOL

    # ---- verdicts -----------------------------------------------------------------------
    @property
    def data_fits(self) -> bool:
        return bool(np.all(self.data_residual_rel <= self.data_rtol))

    def diagnostics(self) -> dict:
        nh = len(self.robot.joints)
        d = {
            "constraint_form": self.form,
            "phi_q_rank": int(self.phi_q_rank.min()),
            "phi_q_rows": 6 * nh,
            "phi_q_rank_deficient_rows": list(self.deficient_rows),
            "data_residual": float(self.data_residual.max()),
            "data_residual_rel": float(self.data_residual_rel.max()),
            "data_fits_model": self.data_fits,
            "data_residual_tolerance": self.data_rtol,
            "multiplier_residual": _nanmax(self.multiplier_residual),
            "multipliers_valid": bool(self.lam_valid.all()),
            "closing_check_rel_error": _nanmax(self.closing_error),
            "closing_check_substitutes": list(self.closing_substitutes),
            "method": self.identification.method,
            "n_samples": int(len(self.times)),
            "interpolated_times": [float(t) for t in self.times[self.interpolated]],
            "conditioning": [
                {
                    "body": self.robot.bodies[b].name,
                    "group": group,
                    "cond": _finite(reg.cond),
                    "rank": int(reg.rank),
                    "n_rows": int(reg.n_rows),
                    "dof": int(reg.dof),
                }
                for (b, group), reg in self.identification.regressions.items()
                if not (self.identification.method == "paper" and group == "mass")
            ],
            "notes": list(self.notes),
        }
        return d

    def _records(self, i0: int, i1: int):
        """The multiplier and wrench records of samples i0..i1 (INTERFACES key order)."""
        names = [b.name for b in self.robot.bodies]
        hinges = [j.name for j in self.robot.joints]
        child = [j.child_index for j in self.robot.joints]
        nh = len(hinges)
        lam = self.lam[i0:i1].reshape(i1 - i0, nh, 6).tolist()
        F = self.force[i0:i1].tolist()
        M = self.moment[i0:i1].tolist()
        mult, wr = [], []
        for i, t in enumerate(self.times[i0:i1].tolist()):
            for j in range(nh):
                body = names[child[j]]
                mult += [
                    {"time": t, "body": body, "index": k + 1, "value": _clean(v)}
                    for k, v in enumerate(lam[i][j])
                ]
                f, m = F[i][j], M[i][j]
                wr.append(
                    {
                        "time": t,
                        "hinge": hinges[j],
                        "FX": _clean(f[0]),
                        "FY": _clean(f[1]),
                        "FZ": _clean(f[2]),
                        "MX": _clean(m[0]),
                        "MY": _clean(m[1]),
                        "MZ": _clean(m[2]),
                    }
                )
        return mult, wr

    def to_dict(self, sample_limit: int | None = None) -> dict:
        """The JSON object of INTERFACES ("Results").

        sample_limit : keep the per-sample records (multipliers, constraint wrenches) of the
        first ``sample_limit`` samples only — for the table renderings of long records.
        """
        n = len(self.lam)  # == len(self.times) unless a stream kept only the first samples
        mult, wr = self._records(0, n if sample_limit is None else min(n, sample_limit))
        return {
            "sample_times": [float(t) for t in self.times],
            "parameters": [e.record() for e in self.identification.estimates],
            "multipliers": mult,
            "constraint_wrenches": wr,
            "diagnostics": self.diagnostics(),
        }

    def write_json(self, fh, block: int = 4096) -> None:
        """Write :meth:`to_dict` as JSON to the text stream ``fh``, block by block.

        The same object as ``json.dump(self.to_dict(), fh)`` (same keys, key order and
        values; nulls where ``to_dict`` has None), written by a vectorized writer: one
        record per line, ``block`` samples at a time, so memory does not grow with the
        number of samples.  Numbers are the shortest round-trip representation
        (:func:`json_tokens`), formatted in bulk: every sample's records are one fixed byte
        template whose number slots are filled with the numbers in one pass by the native
        writer (``kernels.native.json_records``) or, without it, by numpy with NUL-padded
        numbers whose padding is then dropped (no padding is written).  A thread writes
        each block while the next is formatted (:class:`_BackgroundWriter`).
        """
        import json

        n = len(self.times)
        if len(self.lam) < n:
            raise ValueError("this result kept λ of the first samples only; no full JSON")
        with _BackgroundWriter(_text_writer(fh)) as writer:
            out = writer.put
            names = [b.name for b in self.robot.bodies]
            hinges = [j.name for j in self.robot.joints]
            nh = len(hinges)
            child = [names[j.child_index] for j in self.robot.joints]
            out('{\n"sample_times": ')
            out(json_array(self.times))
            out(',\n"parameters": ')
            out(json.dumps([e.record() for e in self.identification.estimates], indent=1))
            mult = _RecordTemplate(
                [
                    ["{", '"time": ', None, ", ", f'"body": {json.dumps(child[j])}, ',
                     f'"index": {k + 1}, ', '"value": ', 6 * j + k, "}"]
                    for j in range(nh)
                    for k in range(6)
                ]
            )  # fmt: skip
            keys = ("FX", "FY", "FZ", "MX", "MY", "MZ")
            wren = _RecordTemplate(
                [
                    ["{", '"time": ', None, ", ", f'"hinge": {json.dumps(hinges[j])}']
                    + [x for k, key in enumerate(keys) for x in (f', "{key}": ', 6 * j + k)]
                    + ["}"]
                    for j in range(nh)
                ]
            )
            native = _native_json()
            for key, template, values in (
                ("multipliers", mult, lambda i0, i1: self.lam[i0:i1]),
                (
                    "constraint_wrenches",
                    wren,
                    lambda i0, i1: np.concatenate(
                        [self.force[i0:i1], self.moment[i0:i1]], axis=2
                    ).reshape(i1 - i0, 6 * nh),
                ),
            ):
                out(f',\n"{key}": [')
                for i0 in range(0, n, block):
                    i1 = min(n, i0 + block)
                    if native is not None:
                        buf = writer.buffer()
                        text, buf = template.fill_native(
                            native, self.times[i0:i1], values(i0, i1), buf
                        )
                    else:
                        buf = None
                        text = template.fill(_tokens(self.times[i0:i1]), _tokens(values(i0, i1)))
                    out(text[1:] if i0 == 0 else text, buf)  # no separator before the first
                    del text
                out("\n]")
            out(',\n"diagnostics": ')
            out(json.dumps(self.diagnostics(), indent=1, allow_nan=False))
            out("\n}\n")


#: the longest shortest-repr of a double (``-2.2250738585072014e-308``): the width of
#: :func:`json_tokens`
TOKEN_WIDTH = 24


def json_tokens(values) -> np.ndarray:
    """JSON numbers of the float array ``values``: uint8 (…, TOKEN_WIDTH), space-padded.

    Each number is the shortest text that reads back as the same double (what
    ``json.dumps`` writes, up to the spelling of exponents), and ``null`` for NaN and
    ±inf (where ``to_dict`` has None).  orjson formats them (≈10⁷ numbers/s); without it,
    Python's ``repr`` does (≈10⁶/s).
    """
    u8 = _tokens(values, TOKEN_WIDTH)
    u8[u8 == 0] = 32  # NUL padding → spaces (JSON whitespace)
    return u8


def _tokens(values, width: int = 1) -> np.ndarray:
    """:func:`json_tokens` padded with NUL bytes (which no JSON text contains) to the
    width of the longest token of ``values`` (at least ``width``): uint8 (…, w), so that
    :meth:`_RecordTemplate.fill` can drop the padding in one pass.

    With orjson, no Python object per number: orjson writes ``[x0,x1,…]`` in one call,
    every comma becomes w NUL bytes (one ``bytes.replace``), and the w bytes from each
    number's start, one row of a sliding window, are the number and its padding.
    """
    v = np.ascontiguousarray(values, dtype=np.float64)
    flat = v.reshape(-1)
    if flat.size == 0:
        return np.zeros((*v.shape, width), np.uint8)
    try:
        import orjson
    except ImportError:  # stdlib: same numbers, slower
        tokens = [repr(x).encode() if math.isfinite(x) else b"null" for x in flat.tolist()]
        w = max(width, max(map(len, tokens)))
        fixed = np.array(tokens, dtype=f"S{w}")
        return fixed.view(np.uint8).reshape(*v.shape, w).copy()
    from numpy.lib.stride_tricks import sliding_window_view

    text = orjson.dumps(flat, option=orjson.OPT_SERIALIZE_NUMPY)  # b"[x0,x1,…]"
    seps = np.empty(flat.size + 1, np.intp)  # "[", the commas and "]" of text
    seps[0], seps[-1] = 0, len(text) - 1
    seps[1:-1] = np.flatnonzero(np.frombuffer(text, np.uint8) == ord(","))
    w = max(width, int(np.diff(seps).max()) - 1)  # the longest number
    spaced = text[1:-1].replace(b",", b"\0" * w) + b"\0" * w
    # where each number starts in text[1:-1], each comma before it now w bytes
    starts = seps[:-1] + np.arange(flat.size) * (w - 1)
    windows = sliding_window_view(np.frombuffer(spaced, np.uint8), w)
    return windows[starts].reshape(*v.shape, w)


def json_array(values) -> str:
    """A float array as a compact JSON list (same numbers as :func:`json_tokens`)."""
    v = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
    try:
        import orjson

        return orjson.dumps(v, option=orjson.OPT_SERIALIZE_NUMPY).decode("ascii")
    except ImportError:
        import json

        return json.dumps([x if math.isfinite(x) else None for x in v.tolist()])


class _RecordTemplate:
    """The bytes of one sample's JSON records, with slots for the time and the values.

    records : per record a list of pieces: text, None (the sample time) or an int k (the
    k-th value of the sample).  Every record is written as ``,\n{…}``.  The slots are as
    wide as the tokens handed to :meth:`fill` (one layout per pair of widths).
    """

    def __init__(self, records):
        self.records = [
            [p if p is None or isinstance(p, int) else p.encode("ascii") for p in rec]
            for rec in records
        ]
        self._layouts = {}
        self._scratch = None  # (bytes, keep mask) of the largest block so far
        self._native_layout = None  # :meth:`_segments`, made on first use

    def _layout(self, wt: int, wv: int):
        """(row bytes, time slot offsets, (value slot offset, k)) for slot widths wt, wv:
        :meth:`_segments` with each slot a run of wt (time) or wv (value) NUL bytes."""
        if (wt, wv) not in self._layouts:
            lit, off, slot = self._segments()
            row, time_at, value_at = bytearray(), [], []
            for s, k in enumerate(slot.tolist()):
                row += lit[off[s] : off[s + 1]]
                if k < 0:
                    time_at.append(len(row))
                    row += b"\0" * wt
                else:
                    value_at.append((len(row), k))
                    row += b"\0" * wv
            row += lit[off[-2] : off[-1]]
            self._layouts[wt, wv] = (np.frombuffer(bytes(row), np.uint8), time_at, value_at)
        return self._layouts[wt, wv]

    def fill(self, times: np.ndarray, values: np.ndarray) -> memoryview:
        """times (n, wt) and values (n, k, wv) NUL-padded tokens (:func:`_tokens`) → the
        bytes of n samples' records (a memoryview), the padding dropped.

        The padded rows and their mask are scratch buffers kept for the next call: fresh
        pages for every block cost a third of the filling (page faults)."""
        wt, wv = times.shape[-1], values.shape[-1]
        row, time_at, value_at = self._layout(wt, wv)
        size = len(times) * len(row)
        if self._scratch is None or len(self._scratch[0]) < size:
            self._scratch = (np.empty(size, np.uint8), np.empty(size, bool))
        buf, keep = (a[:size] for a in self._scratch)
        out = buf.reshape(len(times), len(row))
        out[:] = row
        for at in time_at:
            out[:, at : at + wt] = times
        for at, k in value_at:
            out[:, at : at + wv] = values[:, k]
        np.not_equal(buf, 0, out=keep)  # the template has no NUL: only the padding
        return memoryview(buf[keep])

    def _segments(self):
        """(literal bytes, segment offsets (nslot + 2), slots (nslot)) of one sample's
        records (for :meth:`fill_native` and :meth:`_layout`): segment s is
        lit[off[s]:off[s + 1]], followed by slot s (−1: the time, k ≥ 0: the k-th value)."""
        if self._native_layout is None:
            lit, off, slot = bytearray(), [0], []
            for rec in self.records:
                lit += b",\n"
                for piece in rec:
                    if piece is None or isinstance(piece, int):
                        off.append(len(lit))
                        slot.append(-1 if piece is None else piece)
                    else:
                        lit += piece
            off.append(len(lit))
            self._native_layout = (bytes(lit), np.array(off), np.array(slot))
        return self._native_layout

    def fill_native(self, native, times: np.ndarray, values: np.ndarray, buf=None):
        """(the bytes of :meth:`fill`, the buffer that holds them) for the times (n,) and
        values (n, k), formatted by orjson and put together by the native writer in one
        pass (no padding, no mask), in ``buf`` (uint8) or a larger one where it is too
        small or None."""
        import orjson

        n, k = values.shape
        tt = orjson.dumps(np.ascontiguousarray(times, float), option=orjson.OPT_SERIALIZE_NUMPY)
        vt = orjson.dumps(np.ascontiguousarray(values, float).reshape(-1),
                          option=orjson.OPT_SERIALIZE_NUMPY)  # fmt: skip
        lit, off, slot = self._segments()
        uses = np.bincount(slot + 1, minlength=k + 1)  # the time's and each value's slots
        cap = n * len(lit) + int(uses[0]) * len(tt) + int(uses[1:].max(initial=0)) * len(vt)
        if buf is None or len(buf) < cap:
            buf = np.empty(cap, np.uint8)
        w = native.json_records(tt, vt, n, k, lit, off, slot, buf)
        return memoryview(buf[:w]), buf


class _BackgroundWriter:
    """Blocks of output written by a thread, in order, while the caller formats the next.

    ``put(data, buf)`` queues ``data`` for ``write``; ``buf`` (the array that holds it, or
    None) comes back from :meth:`buffer` once written, so at most :data:`BUFFERS` block
    buffers exist.  The thread's write releases the GIL, so the disk and the page cache
    work beside the formatting.  A write error is raised in the caller at its next
    ``put``/``buffer`` or at the end of the ``with`` block; the thread always ends with it.
    """

    BUFFERS = 2

    def __init__(self, write):
        import queue
        import threading

        self._write = write
        self._todo: queue.Queue = queue.Queue()
        self._free: queue.Queue = queue.Queue()
        for _ in range(self.BUFFERS):
            self._free.put(None)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="json-writer", daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, exc_type, exc, tb):
        self._todo.put(None)
        self._thread.join()
        if exc_type is None:
            self._raise()
        return False

    def _raise(self):
        if self._error is not None:
            raise self._error

    def _run(self):
        while (item := self._todo.get()) is not None:
            data, buf = item
            if self._error is None:
                try:
                    self._write(data)
                except BaseException as exc:  # raised in the caller
                    self._error = exc
            if buf is not None:
                self._free.put(buf)

    def buffer(self):
        """A block buffer once the thread is done with it (None: a new one is made)."""
        buf = self._free.get()
        self._raise()
        return buf

    def put(self, data, buf=None) -> None:
        self._raise()
        self._todo.put((data, buf))


def _native_json():
    """The native JSON record writer (``kernels.native.json_records``) where the native
    kernels and orjson are both there, else None (the numpy writer of the same bytes)."""
    from sixdof_id.kernels.choice import native_module

    native = native_module()
    if native is None:
        return None
    try:
        import orjson  # noqa: F401
    except ImportError:
        return None
    return native


def _text_writer(fh):
    """A function writing ASCII bytes to ``fh``: to its binary buffer when it has one
    (files, stdout), else decoded (StringIO)."""
    buffer = getattr(fh, "buffer", None)
    if buffer is not None:
        fh.flush()

        def write(data):
            buffer.write(data.encode("ascii") if isinstance(data, str) else data)

        return write

    def write_text(data):
        fh.write(data if isinstance(data, str) else bytes(data).decode("ascii"))

    return write_text


def _clean(v: float) -> float | None:
    return v if math.isfinite(v) else None


def model_parameters(robot, ident: Identification) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Masses (nb,) and inertias (nb, 3) for the forward model, with substitutes named.

    Unidentifiable parameters do not change the equations along the data (they lie in the
    regressor's null space), so the closing check may use any positive value: the config's
    true value where it has one, else the largest identified inertia of the same body.
    """
    masses = ident.masses.copy()
    inertias = ident.inertias.copy()
    true_m, true_J = robot.masses(), robot.inertias()
    subs = []
    for b, body in enumerate(robot.bodies):
        if not np.isfinite(masses[b]):
            masses[b] = true_m[b] if np.isfinite(true_m[b]) else 1.0
            subs.append(f"{body.name}.m={masses[b]:.6g}")
        for k in range(3):
            if not np.isfinite(inertias[b, k]):
                fallback = np.nanmax(inertias[b]) if np.isfinite(inertias[b]).any() else 1.0
                inertias[b, k] = true_J[b, k] if np.isfinite(true_J[b, k]) else fallback
                subs.append(f"{body.name}.J{k + 1}{k + 1}={inertias[b, k]:.6g}")
    return masses, inertias, subs


def solve(
    robot,
    samples,
    *,
    method: str | None = None,
    form: str = "dot",
    engine: str = DEFAULT_ENGINE,
    weights: dict | None = None,
    dof_factor: float = 1.0,
    identification: Identification | None = None,
    check_rtol: float | None = None,
    extra_notes=(),
) -> SolveResult:
    """Identify, compute multipliers and run the checks on already-selected ``samples``.

    method : 'paper' or 'lsq'; default 'paper' for one sample, 'lsq' for several.
    form : rotation-constraint form, 'dot' or 'paper' (SPEC §4).
    engine : 'fast' (tree sweeps, ``wrench.structured``; the default, as the CLI's) or 'dense'
        (reference, batched 78×78 / SVD).
    identification : parameters identified elsewhere (the noise-robust path); then only
        the multipliers and checks are computed here.
    check_rtol : relative tolerance of the data check and multiplier residual for noisy
        data (``noise.check_tolerance``); default the noise-free 1e-6.
    """

    n = samples.n_samples
    if method is None:
        method = "paper" if n == 1 else "lsq"
    eng = engine_named(engine)
    state = eng.state(samples)
    if identification is not None:
        ident = identification
    elif eng.normal_statistics is not None and weights is None:
        stats = eng.normal_statistics(robot, state, samples.force, samples.moment)
        ident = identify_from_statistics(
            robot, stats, method, structural_analysis(robot), dof_factor
        )
    else:
        reg = eng.regressors(robot, state, samples.force, samples.moment)
        ident = identify(robot, reg, method, structural_analysis(robot), weights, dof_factor)
    masses, inertias, subs = model_parameters(robot, ident)
    out = eng.outputs(robot, state, samples.moment, masses, inertias, form)
    return _assemble(
        robot,
        samples,
        ident,
        form,
        out,
        subs,
        check_rtol,
        extra_notes,
        state=state,
    )


@dataclass
class SampleOutputs:
    """What λ and the checks give at each sample, from either engine (arrays (n, …)).

    force, moment : the hinge constraint wrenches, or None to derive them from λ.
    """

    lam: np.ndarray
    residual: np.ndarray
    phi_q_rank: np.ndarray
    deficient_rows: list
    data_residual: np.ndarray
    data_residual_rel: np.ndarray
    closing_error: np.ndarray
    force: np.ndarray | None = None
    moment: np.ndarray | None = None

    @classmethod
    def from_fast(cls, res) -> SampleOutputs:
        return cls(
            res.lam,
            res.residual,
            res.phi_q_rank,
            list(res.deficient_rows),
            res.data_residual,
            res.data_residual_rel,
            res.closing_error,
            res.force,
            res.moment,
        )


def _dense_outputs(robot, state, moment, masses, inertias, form) -> SampleOutputs:
    """The reference path: batched SVD least squares, rank report, dense 78×78 solves."""
    from sixdof_id.equations import multipliers as mp
    from sixdof_id.equations.constraints import constraint_jacobian

    m = mp.multipliers_dense(robot, state, moment, masses, inertias, form)
    rep = rank_report(robot, constraint_jacobian(robot, state.L, form, state.A), state.L)
    dc = mp.data_check(robot, state, form)
    qerr = np.full(state.n_samples, np.nan)
    if rep.full_rank:
        _, _, qerr = mp.closing_check_dense(robot, state, moment, masses, inertias, form)
    return SampleOutputs(
        m.lam,
        m.residual,
        rep.rank,
        rep.deficient_rows,
        dc.abs_residual,
        dc.rel_residual,
        qerr,
    )


@dataclass(frozen=True)
class Engine:
    """One way to run the solve job (``--engine``): how the state is built, the normal
    statistics (None: from the stacked regressors) or the regressors, and λ with the
    checks at every sample."""

    name: str
    state: object
    normal_statistics: object
    regressors: object
    outputs: object


def _fast_engine() -> Engine:
    from sixdof_id.wrench import structured as fast

    def outputs(robot, state, moment, masses, inertias, form):
        res = fast.multipliers_and_closing(robot, state, moment, masses, inertias, form)
        return SampleOutputs.from_fast(res)

    # lazy, component-major state: the kernels read the measured data directly
    return Engine("fast", fast.state_from_samples, fast.normal_statistics, fast.regressors,
                  outputs)  # fmt: skip


def _dense_engine() -> Engine:
    return Engine("dense", state_from_samples, None, regressors, _dense_outputs)


#: the engines of ``--engine`` (``options.ENGINES``), built at first use
ENGINE_FACTORIES = {"fast": _fast_engine, "dense": _dense_engine}


def engine_named(name: str) -> Engine:
    """The :class:`Engine` called ``name`` (ValueError naming the choices otherwise)."""
    try:
        factory = ENGINE_FACTORIES[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown engine {name!r}; expected {' or '.join(map(repr, ENGINE_FACTORIES))}"
        ) from None
    return factory()


def _assemble(
    robot,
    samples,
    ident,
    form,
    out: SampleOutputs,
    subs,
    check_rtol,
    extra_notes=(),
    state=None,
) -> SolveResult:
    """Judge validity, write the notes and build the :class:`SolveResult` (both engines
    and the stream).  ``samples`` needs only ``time``, ``interpolated``, ``source`` and
    ``notes``; λ and the wrenches may cover the first samples only (streaming).
    """
    time, interpolated = samples.time, samples.interpolated
    lam, mres, ranks, deficient = out.lam, out.residual, out.phi_q_rank, out.deficient_rows
    dc_abs, dc_rel, qerr = out.data_residual, out.data_residual_rel, out.closing_error
    wrenches = None if out.force is None else (out.force, out.moment)
    source, notes = samples.source, list(samples.notes)
    n = len(time)
    data_tol = DATA_RESIDUAL_RTOL if check_rtol is None else check_rtol
    mult_tol = MULTIPLIER_RESIDUAL_RTOL if check_rtol is None else check_rtol
    full = 6 * len(robot.joints)
    if check_rtol is None:  # exact data: λ must balance the dynamics at every sample
        valid = (ranks == full) & (mres <= mult_tol)
    else:  # noisy data: λ is a least-squares fit; its residual is reported, not judged
        valid = ranks == full
        over = int(np.sum(mres > mult_tol))
        if over:
            extra_notes = list(extra_notes) + [
                f"the multiplier residual exceeds the noise tolerance {mult_tol:.3g} at {over} "
                f"of {n} samples (median {np.median(mres):.3g}, max {np.max(mres):.3g})"
            ]
    notes = list(notes) + [x for x in extra_notes if x not in notes]
    notes += [x for x in getattr(ident, "notes", []) if x not in notes]
    if not np.all(ranks == full):
        notes.append(
            f"Φ_q is rank-deficient (rank {int(ranks.min())} < {full}) with the {form!r} "
            f"constraint form; rows losing rank: {', '.join(deficient)}. The multipliers are "
            "not unique and are not reported; the closing check is impossible. Use "
            "--constraints dot (SPEC §4)."
        )
    elif not np.all(valid):
        notes.append(
            "the constraint forces cannot balance the dynamics at some samples (multiplier "
            f"residual up to {np.nanmax(mres):.3g}); λ there are not reported"
        )
    if wrenches is None:
        wrenches = constraint_wrenches(robot, state.A, lam, form)
    force, moment = wrenches
    kv = valid[: len(lam)]  # streaming may keep λ of the first samples only
    if not kv.all():  # copies only here: long valid records are not duplicated in memory
        lam = np.where(kv[:, None], lam, np.nan)
        force = np.where(kv[:, None, None], force, np.nan)
        moment = np.where(kv[:, None, None], moment, np.nan)
    if np.any(dc_rel > data_tol):
        notes.append(
            f"the data do not fit the model: ‖Φ_q·q̈ − ζ‖ reaches {dc_rel.max():.3g} relative "
            f"(tolerance {data_tol:g}); check lengths, units, frames and the column "
            "mapping (run `sixdof-id check`)"
        )
    if np.any(interpolated):
        k = int(np.sum(interpolated))
        notes.append(f"{k} of {n} sample time(s) fall between samples and were interpolated")
    return SolveResult(
        robot=robot,
        times=np.asarray(time, float),
        interpolated=np.asarray(interpolated, bool),
        identification=ident,
        form=form,
        lam=lam,
        lam_valid=valid,
        force=force,
        moment=moment,
        phi_q_rank=ranks,
        deficient_rows=deficient,
        multiplier_residual=mres,
        data_residual=dc_abs,
        data_residual_rel=dc_rel,
        closing_error=qerr,
        closing_substitutes=subs,
        source=source,
        notes=notes,
        data_rtol=data_tol,
    )


def run_solve(robot, samples, options: SolveOptions | None = None, **kw) -> SolveResult:
    """Select the sample times (INTERFACES ``--time`` / ``--times``), then :func:`solve`.

    options : the :class:`~sixdof_id.options.SolveOptions` (default: all defaults); its
        fields may also be given, or overridden, as keywords (``times_spec="all"``).  The
        other keywords go to :func:`solve`.  ``chunk_rows`` is not used here.
    With a noise option (``noise_model`` or ``filter_hz``) and no times, every sample is
    chosen; the parameters are then identified from every sample in the span of the
    chosen times, and the multipliers and checks use the fused/filtered samples with a
    noise-aware tolerance.
    """
    from sixdof_id.io import DataError
    from sixdof_id.io.resample import default_time, parse_times_option, select_times

    opts, kw = split_options(options, kw)
    every = opts.every_sample or (opts.robust and opts.times is None and opts.times_spec is None)
    if every:
        selected = samples
    elif opts.times_spec is not None:
        first, last = float(samples.time[0]), float(samples.time[-1])
        selected = select_times(samples, parse_times_option(opts.times_spec, first, last))
    else:
        selected = select_times(samples, list(opts.times or [default_time(samples)]))
    if not opts.robust:
        result = solve(
            robot, selected, method=opts.method, form=opts.form, engine=opts.engine, **kw
        )
        if not (result.data_fits and result.lam_valid.all()):
            _explain_by_noise(result, samples)
        return result

    from sixdof_id.wrench import noise

    if opts.method == "paper":
        raise DataError("--noise and --filter pool every sample by least squares; use --method lsq")
    t0, t1 = float(selected.time.min()), float(selected.time.max())
    window = samples.take((samples.time >= t0 - 1e-9) & (samples.time <= t1 + 1e-9))
    fused = opts.noise_model != "none"
    try:
        rob = noise.robust_identify(
            robot,
            window,
            estimator=opts.noise_model if fused else "body",
            weighting="auto" if fused else "none",
            fuse=fused,
            cutoff_hz=opts.filter_hz,
            order=opts.filter_order,
        )
    except ValueError as exc:
        raise DataError(f"{samples.source}: {exc}") from None
    outputs = select_times(rob.samples, selected.time)
    notes = list(rob.notes) + [
        f"identified from all {window.n_samples} samples in [{t0:g}, {t1:g}] s"
    ]
    return solve(
        robot,
        outputs,
        method="lsq",
        form=opts.form,
        engine=opts.engine,
        identification=rob.identification,
        check_rtol=noise.check_tolerance(rob.noise, rob.samples),
        extra_notes=notes,
    )


def _explain_by_noise(result: SolveResult, samples) -> None:
    """Say so when failed noise-free checks could be measurement noise.

    The noise of every channel is estimated from the whole record (``noise``).  When the
    data-check and multiplier residuals stay within the tolerance that this noise implies,
    a note points to ``--noise`` and to the noise-aware ``check``; the verdicts stay those
    of exact data, because a small geometric error hides in the same residual size.  A
    record too short or not uniformly sampled is left as it is.
    """
    from sixdof_id.wrench import noise

    try:
        tol = noise.check_tolerance(noise.estimate_noise(samples), samples)
    except (ValueError, IndexError):
        return
    # the data check is judged at its 99th percentile, the multiplier residual (relative to
    # a per-sample norm that can be small) at its median
    dc = float(np.percentile(result.data_residual_rel, 99))
    mr = float(np.nanmedian(result.multiplier_residual))
    if tol > DATA_RESIDUAL_RTOL and dc <= tol and mr <= tol:
        result.notes.append(
            f"these residuals (data check {dc:.2g} at the 99th percentile, multipliers "
            f"{mr:.2g} median) are of the size that the measurement noise estimated from the "
            f"data would produce (tolerance {tol:.2g}): either the data are noisy — use "
            "--noise chain (and --filter auto) for noise-robust estimates and multipliers — "
            "or the model is slightly off; `sixdof-id check` tells the two apart"
        )


#: bytes per sample and body of a one-pass solve beyond the parsed columns: λ, wrenches,
#: the per-sample checks and the numpy kernels' temporaries (measured: peak RSS of
#: ``solve --times all`` on 10⁵ samples of the paper robot)
_BYTES_PER_SAMPLE_BODY = 400
#: kept for callers of issue 5: the old size rule (files over it streamed)
STREAM_BYTES = 64 * 2**20


def one_pass_bytes(robot, n_rows: int) -> int:
    """Estimated peak memory (bytes) of solving ``n_rows`` samples in one pass: the parsed
    columns twice (parser table and final arrays, 8 bytes each) plus the outputs."""
    nb = len(robot.bodies)
    return int(n_rows) * (2 * 8 * (1 + 22 * nb) + _BYTES_PER_SAMPLE_BODY * nb)


def should_stream(robot, path, *, budget: int | None = None) -> bool:
    """Whether ``solve --times all`` on the wide CSV ``path`` should stream (two passes over
    chunks) rather than read the file once into memory: when :func:`one_pass_bytes` of its
    estimated rows (``wide_csv.estimate_rows``) exceeds the budget."""
    from sixdof_id.io.wide_csv import estimate_rows

    rows = estimate_rows(path)
    if rows is None:
        return False
    return one_pass_bytes(robot, rows) > (memory_budget() if budget is None else budget)


def solve_file(
    robot,
    path,
    options: SolveOptions | None = None,
    *,
    keep_samples: int | None = None,
    progress=None,
    **kw,
) -> SolveResult:
    """The ``solve`` job on one data file: one pass in memory when it fits the budget
    (:func:`should_stream`), else two streaming passes (:func:`solve_stream`).

    options : as for :func:`run_solve` (its fields also as keywords).  Streaming applies to
    ``--times all`` on a wide CSV without noise options (or whenever ``chunk_rows`` is
    given); ``keep_samples`` then bounds how many samples keep λ and the wrenches (None:
    all, for JSON and series output).  Raises DataError/ConfigError/OptionError on bad
    input.
    """
    from sixdof_id.io.load import load_samples

    opts = merged(options, **kw)
    plain = not opts.robust and not opts.times
    if plain and opts.every_sample and str(path) != "-" and _is_wide_csv(robot, path):
        if opts.chunk_rows is not None or should_stream(robot, path):
            return solve_stream(robot, path, opts, keep_samples=keep_samples, progress=progress)
    if progress:
        progress("read")
    samples = load_samples(str(path), robot)
    if progress:
        progress("solve", samples.n_samples)
    return run_solve(robot, samples, opts)


#: rows per chunk when streaming long records
STREAM_CHUNK_ROWS = 50_000


def _is_wide_csv(robot, path) -> bool:
    from sixdof_id.io.detect import sniff_format

    time_column = (robot.data or {}).get("time", "time")
    try:
        return (
            sniff_format(
                str(path), time_column=time_column if isinstance(time_column, str) else "time"
            )
            == "wide_csv"
        )
    except ValueError:
        return False  # the one-pass path reports the error


def solve_stream(
    robot,
    path,
    options: SolveOptions | None = None,
    *,
    keep_samples: int | None = None,
    progress=None,
    **kw,
) -> SolveResult:
    """``solve --times all`` on a wide CSV in bounded memory (issue 5, streaming).

    options : the :class:`~sixdof_id.options.SolveOptions` (its fields also as keywords);
    ``method``, ``form`` and ``chunk_rows`` (None: :data:`STREAM_CHUNK_ROWS`) are used,
    every sample is taken and the fast kernels always run; ``times`` and the noise options
    are refused (ValueError).
    Pass 1 streams the file in chunks of ``chunk_rows`` and accumulates the normal
    equations of every regression (sufficient statistics: ``identify.normal_statistics``),
    so the estimates equal the in-memory ones up to summation order (≤ 1e-10 relative).
    Pass 2 streams it again for λ, the hinge wrenches and the checks at every sample with
    the identified parameters (``wrench.structured.multipliers_and_closing``).  Memory holds
    one chunk plus the per-sample outputs, not the record.  ``keep_samples`` = k keeps λ and the
    hinge wrenches of the first k samples only (the table renderings show no more), so
    memory is then one chunk plus five scalars per sample; None keeps all (JSON output,
    about 0.6 kB per sample).  ``progress(phase, rows_done)`` is called after each chunk
    (phase 1 or 2).
    """
    from sixdof_id.io.wide_csv import data_options, estimate_rows, iter_wide_csv
    from sixdof_id.wrench import structured as fast
    from sixdof_id.wrench.identify import add_statistics

    options = merged(options, **kw)
    if options.times or options.robust:
        raise ValueError("solve_stream takes every sample without noise options")
    method, form = options.method, options.form
    chunk_rows = options.chunk_rows or STREAM_CHUNK_ROWS
    opts = data_options(robot)
    structural = structural_analysis(robot)
    # the compiled kernels (True) or the default backend (None): decided once for the whole
    # record, not per chunk
    use_jit = True if fast.jit_module(estimate_rows(path) or 0) is not None else None
    stats = None
    times = []
    notes: list[str] = []
    done = 0
    for chunk in iter_wide_csv(path, robot, chunksize=chunk_rows, **opts):
        state = fast.state_from_samples(chunk)
        stats = add_statistics(
            stats, fast.normal_statistics(robot, state, chunk.force, chunk.moment, jit=use_jit)
        )
        times.append(np.asarray(chunk.time, float))
        notes += [x for x in chunk.notes if x not in notes]
        done += chunk.n_samples
        if progress:
            progress(1, done)
    time = np.concatenate(times)
    n = len(time)
    if method is None:
        method = "paper" if n == 1 else "lsq"
    ident = identify_from_statistics(robot, stats, method, structural)
    masses, inertias, subs = model_parameters(robot, ident)

    nh = len(robot.joints)
    nkeep = n if keep_samples is None else min(n, keep_samples)
    lam = np.empty((nkeep, 6 * nh))
    force = np.empty((nkeep, nh, 3))
    moment = np.empty((nkeep, nh, 3))
    mres, dc_abs, dc_rel, qerr = (np.empty(n) for _ in range(4))
    ranks = np.empty(n, dtype=int)
    deficient: list[str] = []
    i0 = 0
    for chunk in iter_wide_csv(path, robot, chunksize=chunk_rows, **opts):
        i1 = i0 + chunk.n_samples
        state = fast.state_from_samples(chunk)
        res = fast.multipliers_and_closing(
            robot, state, chunk.moment, masses, inertias, form, jit=use_jit
        )
        k1 = min(i1, nkeep)
        if k1 > i0:
            lam[i0:k1] = res.lam[: k1 - i0]
            force[i0:k1] = res.force[: k1 - i0]
            moment[i0:k1] = res.moment[: k1 - i0]
        mres[i0:i1] = res.residual
        dc_abs[i0:i1] = res.data_residual
        dc_rel[i0:i1] = res.data_residual_rel
        qerr[i0:i1] = res.closing_error
        ranks[i0:i1] = res.phi_q_rank
        deficient += [r for r in res.deficient_rows if r not in deficient]
        i0 = i1
        if progress:
            progress(2, i1)
    notes.append(f"streamed in chunks of {chunk_rows} rows (two passes)")
    from types import SimpleNamespace

    record = SimpleNamespace(time=time, interpolated=np.zeros(n, bool), source=str(path))
    record.notes = notes
    out = SampleOutputs(lam, mres, ranks, deficient, dc_abs, dc_rel, qerr, force, moment)
    return _assemble(robot, record, ident, form, out, subs, None)
