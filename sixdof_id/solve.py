"""The `solve` job as a library call: samples in, plain data out (SPEC §5–6, INTERFACES).

``solve(robot, samples, ...)`` selects the sample times, identifies the parameters,
computes λ and the hinge constraint wrenches at every chosen sample, runs the closing check
(forward solve of Eq. 66) and the data check, and returns a :class:`SolveResult` whose
:meth:`~SolveResult.to_dict` is exactly the JSON of INTERFACES.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .constraints import rank_report
from .dynamics import constraint_wrenches
from .identify import Identification, identify, regressors, structural_analysis
from .state import state_from_samples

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

    def to_dict(self) -> dict:
        """The JSON object of INTERFACES ("Results")."""
        names = [b.name for b in self.robot.bodies]
        hinges = [j.name for j in self.robot.joints]
        child = [j.child_index for j in self.robot.joints]
        mult = []
        wr = []
        lam = self.lam.reshape(len(self.times), -1, 6)
        for i, t in enumerate(self.times):
            ft = float(t)
            for j in range(lam.shape[1]):
                for k in range(6):
                    mult.append(
                        {
                            "time": ft,
                            "body": names[child[j]],
                            "index": k + 1,
                            "value": _finite(lam[i, j, k]),
                        }
                    )
                F, M = self.force[i, j], self.moment[i, j]
                wr.append(
                    {
                        "time": ft,
                        "hinge": hinges[j],
                        "FX": _finite(F[0]),
                        "FY": _finite(F[1]),
                        "FZ": _finite(F[2]),
                        "MX": _finite(M[0]),
                        "MY": _finite(M[1]),
                        "MZ": _finite(M[2]),
                    }
                )
        return {
            "sample_times": [float(t) for t in self.times],
            "parameters": [e.record() for e in self.identification.estimates],
            "multipliers": mult,
            "constraint_wrenches": wr,
            "diagnostics": self.diagnostics(),
        }


def _finite(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _nanmax(a) -> float | None:
    a = np.asarray(a, float)
    return _finite(np.nanmax(a)) if a.size and np.isfinite(a).any() else None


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
    engine: str = "dense",
    weights: dict | None = None,
    dof_factor: float = 1.0,
    identification: Identification | None = None,
    check_rtol: float | None = None,
    extra_notes=(),
) -> SolveResult:
    """Identify, compute multipliers and run the checks on already-selected ``samples``.

    method : 'paper' or 'lsq'; default 'paper' for one sample, 'lsq' for several.
    form : rotation-constraint form, 'dot' or 'paper' (SPEC §4).
    engine : 'dense' (reference, batched 78×78 / SVD) or 'fast' (tree sweeps, ``fast``).
    identification : parameters identified elsewhere (the noise-robust path); then only
        the multipliers and checks are computed here.
    check_rtol : relative tolerance of the data check and multiplier residual for noisy
        data (``noise.check_tolerance``); default the noise-free 1e-6.
    """
    from . import multipliers as mp

    n = samples.n_samples
    if method is None:
        method = "paper" if n == 1 else "lsq"
    state = state_from_samples(samples)
    if identification is None:
        reg = regressors(robot, state, samples.force, samples.moment)
        ident = identify(robot, reg, method, structural_analysis(robot), weights, dof_factor)
    else:
        ident = identification
    data_tol = DATA_RESIDUAL_RTOL if check_rtol is None else check_rtol
    mult_tol = MULTIPLIER_RESIDUAL_RTOL if check_rtol is None else check_rtol
    masses, inertias, subs = model_parameters(robot, ident)

    if engine == "fast":
        from . import fast

        res = fast.multipliers_and_closing(robot, state, samples.moment, masses, inertias, form)
        lam, mres, ranks, qerr = res.lam, res.residual, res.phi_q_rank, res.closing_error
        dc_abs, dc_rel = res.data_residual, res.data_residual_rel
        deficient = res.deficient_rows
    else:
        from .constraints import constraint_jacobian

        m = mp.multipliers_dense(robot, state, samples.moment, masses, inertias, form)
        lam, mres = m.lam, m.residual
        rep = rank_report(robot, constraint_jacobian(robot, state.L, form, state.A), state.L)
        ranks, deficient = rep.rank, rep.deficient_rows
        dc = mp.data_check(robot, state, form)
        dc_abs, dc_rel = dc.abs_residual, dc.rel_residual
        qerr = np.full(n, np.nan)
        if rep.full_rank:
            _, _, qerr = mp.closing_check_dense(
                robot, state, samples.moment, masses, inertias, form
            )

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
    notes = list(samples.notes) + [n for n in extra_notes if n not in samples.notes]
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
    lam = np.where(valid[:, None], lam, np.nan)
    force, moment = constraint_wrenches(robot, state.A, np.nan_to_num(lam), form)
    force[~valid] = np.nan
    moment[~valid] = np.nan
    if np.any(dc_rel > data_tol):
        notes.append(
            f"the data do not fit the model: ‖Φ_q·q̈ − ζ‖ reaches {dc_rel.max():.3g} relative "
            f"(tolerance {data_tol:g}); check lengths, units, frames and the column "
            "mapping (run `sixdof-id check`)"
        )
    if samples.interpolated.any():
        k = int(samples.interpolated.sum())
        notes.append(f"{k} of {n} sample time(s) fall between samples and were interpolated")
    return SolveResult(
        robot=robot,
        times=np.asarray(samples.time, float),
        interpolated=np.asarray(samples.interpolated, bool),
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
        source=samples.source,
        notes=notes,
        data_rtol=data_tol,
    )


def run_solve(
    robot,
    samples,
    *,
    times=None,
    times_spec: str | None = None,
    method: str | None = None,
    form: str = "dot",
    engine: str = "dense",
    noise_model: str = "none",
    filter_hz=None,
    filter_order: int = 4,
    **kw,
) -> SolveResult:
    """Select the sample times (INTERFACES ``--time`` / ``--times``), then :func:`solve`.

    times : list of s, each taken from the data or interpolated between samples.
    times_spec : 'START:STOP:STEP' or 'all'.  Neither: 1.2 s, or the middle of the data
        if 1.2 s lies outside it (but every sample when a noise option is given).
    noise_model : 'none', 'body' or 'chain' (``noise.robust_identify``: orientation fusion
        and weighted least squares per body, or over the whole chain).
    filter_hz : None, 'auto' or a low-pass cut-off in Hz (zero-phase Butterworth).
    With a noise option the parameters are identified from every sample in the span of
    the chosen times, and the multipliers and checks use the fused/filtered samples with a
    noise-aware tolerance.
    """
    from .io import DataError
    from .io.resample import default_time, parse_times_option, select_times

    robust = noise_model != "none" or filter_hz is not None
    if robust and times is None and times_spec is None:
        times_spec = "all"
    if times_spec is not None and times_spec.strip().lower() == "all":
        selected = samples
    elif times_spec is not None:
        grid = parse_times_option(times_spec, float(samples.time[0]), float(samples.time[-1]))
        selected = select_times(samples, grid)
    else:
        selected = select_times(samples, list(times) if times else [default_time(samples)])
    if not robust:
        return solve(robot, selected, method=method, form=form, engine=engine, **kw)

    from . import noise

    if method == "paper":
        raise DataError("--noise and --filter pool every sample by least squares; use --method lsq")
    t0, t1 = float(selected.time.min()), float(selected.time.max())
    window = samples.take((samples.time >= t0 - 1e-9) & (samples.time <= t1 + 1e-9))
    try:
        rob = noise.robust_identify(
            robot,
            window,
            estimator="body" if noise_model == "none" else noise_model,
            weighting="none" if noise_model == "none" else "auto",
            fuse=noise_model != "none",
            cutoff_hz=filter_hz,
            order=filter_order,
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
        form=form,
        engine=engine,
        identification=rob.identification,
        check_rtol=noise.check_tolerance(rob.noise, rob.samples),
        extra_notes=notes,
    )
