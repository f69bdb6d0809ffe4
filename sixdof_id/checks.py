"""Data-versus-model consistency report: ``sixdof-id check CONFIG DATA`` (SPEC §6, "Data check").

Everything here needs the data and the hinge geometry only, never the masses or inertias
(those are what ``solve`` identifies).  The checks, in the order the report lists them:

``quaternion_norm``
    | ‖Λ‖ − 1 | of the quaternions as given.  The readers reject |‖Λ‖ − 1| > 1e-3 and
    normalize the rest, so on loaded data this shows what survived; in-memory Samples are
    checked as they are.  Every later check uses the normalized Λ.
``omega_rate``
    Measured ω (world) against the rate of the measured quaternions,
    ω_q = A·2·G(Λ)·Λ̇ with Λ̇ from central differences of Λ over time (SPEC §2,
    ω(i) = 2·G·Λ̇).  Signs are made continuous first: a quaternion sign flip is legal and
    never flagged.
``omegadot_rate``
    Measured ω̇ (world) against central differences of ω over time (world components:
    d/dt of the world components of ω is ω̇).  The ω differenced is the measured one where
    ``omega_rate`` passes for the body, else ω_q, so one bad group does not taint the other.
``hinge_axes``
    The rotation constraints at position level: the hinge axis seen through the parent,
    A_p·s_p, and through the child, A_c·s_c, must coincide; the residual is their distance
    |A_p·s_p − A_c·s_c| ≈ the angle between them, rad.
``data_check``
    The bottom rows of Eq. (66), Φ_q·q̈ = ζ, relative, exactly as ``solve`` reports it
    (:func:`sixdof_id.multipliers.data_check`), with its tolerance.
``hinge_points``
    The position rows of Φ_q·q̈ = ζ, one hinge at a time: the hinge point's acceleration
    computed from either body, a_p + K_p·A_p·C_pj = a_c + K_c·A_c·C_cj with
    K = ω̇~ + ω~ω~.  They test the centroid accelerations against the hinge geometry: a
    wrong length shows up in the hinges adjacent to that body.  A failing hinge's points are
    fitted to the data by least squares, which names the body and its length.
``hinge_rotation``
    The two rotation rows of Φ_q·q̈ = ζ per hinge: the relative angular acceleration of the
    two bodies must be about the hinge axis.
``force_balance``
    m_i·(a_i − g) = F_i − Σ_k F_k (SPEC §3) with one mass m_i per body *fitted to the
    data*: the net hinge force must stay parallel to a_i − g with one positive factor.
``moment_balance``
    W(ω(i), ω̇(i))·(J11, J22, J33) = A_iᵀ·[M_i + c_ii × F_i − Σ_k (M_k + c_ik × F_k)]
    (SPEC §6) with the inertias fitted to the data: the residual of the fit must vanish.

Every failed check carries diagnoses in words: a failure is tested against the usual
mistakes (deg for rad, body for world components, permuted or swapped columns, conjugated
or scalar-last quaternions, ms for s, mm for m, wrong link lengths, reversed force signs,
moments about the centroid) and the hypothesis that explains the data is named.  A
failure explained by an upstream failure (a bad ω makes every hinge of that body fail) is
attributed to it.

Residuals are dimensionless per sample and per body or hinge; each check has one scalar
tolerance on them, stated and justified in :data:`TOLERANCES`.

Noisy data (``check_data(..., noise='auto')``, the default).  The channel noise σ is
estimated from the data (:func:`data_noise`); where some group's σ exceeds NOISE_DETECT_REL
of its RMS, each check's tolerance per body or hinge becomes max(base, noise floor), the
floor from a seeded parametric bootstrap (:func:`noise_floors`: NOISE_FLOOR_K × the largest
change of the residual when an independent draw of the same σ is added), and the rate
checks difference over the step with the smallest error bound (:func:`_fd_step`).
Noise-free data keep the base tolerances exactly.  All computations are
vectorized over samples; loops run over bodies, hinges and hypotheses only.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .constraints import constraint_jacobian, zeta
from .identify import inertia_regressor
from .io.resample import make_sign_continuous
from .quaternion import (
    G_from_quaternion,
    body_from_world,
    rotation_from_quaternion,
    skew,
    world_from_body,
)
from .samples import GROUPS
from .state import body_state

# ---------------------------------------------------------------------------------------
# tolerances
# ---------------------------------------------------------------------------------------
#: |‖Λ‖ − 1| above which a quaternion is not unit (the readers' rejection threshold)
QUAT_NORM_TOL = 1e-3
#: relative tolerance of the finite-difference rate checks (ω against Λ̇, ω̇ against ω̇_fd)
RATE_RTOL = 1e-3
#: the noise floor of the rate checks, in standard deviations of the differenced noise
NOISE_SIGMAS = 5.0
#: rad: largest distance |A_p·s_p − A_c·s_c| between a hinge's two world axes
AXIS_TOL = 1e-4
#: relative tolerance of the per-hinge rows of Φ_q·q̈ = ζ (sum-of-terms scale)
HINGE_RTOL = 1e-4
#: relative tolerance of the Newton–Euler fits (sum-of-terms scale)
BALANCE_RTOL = 1e-4
#: fewest samples for the rate checks (two-step central differences need i ± 2)
MIN_FD_SAMPLES = 5
#: a fitted factor "is" a known one when within this relative distance
FACTOR_RTOL = 0.01
#: … on noisy data (a rate check's tolerance raised by the noise floor)
NOISY_FACTOR_RTOL = 0.1
DEG = 180.0 / math.pi
#: data are "noisy" when some group's estimated σ exceeds this share of its largest RMS
NOISE_DETECT_REL = 1e-7
#: the noise floor of a check is NOISE_FLOOR_K × the largest |Δ residual| of the bootstrap
NOISE_FLOOR_K = 3.0
#: seed of the bootstrap's noise draw (the report is deterministic)
NOISE_SEED = 20240611
#: the Σ of squared coefficients of the fifth difference (binomial(10, 5))
_DIFF5_GAIN = 252.0
_CONJ_TEXT = (
    "quaternions look conjugated (<who>): body-from-world instead of world-from-body; "
    "negate their vector parts"
)

TOLERANCES = {
    "quaternion_norm": (
        f"{QUAT_NORM_TOL:g}, the readers' own limit: a larger deviation means the four "
        "columns are not a unit quaternion (wrong columns, scaled, or not scalar first)"
    ),
    "omega_rate": (
        f"relative {RATE_RTOL:g} of |ω|, never below the sample's finite-difference error "
        "bound: 4·max(|D₂ₕΛ − DₕΛ|) over ±2 samples (the central difference DₕΛ errs by "
        "(Δt²/6)·|Λ⃛| = |D₂ₕΛ − DₕΛ|/3, so this is ≥ 6× it in ω, and it covers the steps of "
        f"quantized data) plus {NOISE_SIGMAS:g}σ of the differenced quaternion noise (σ from "
        "fourth differences). Clean or rounded data (6 decimals, 6–7 digits, 1e-6 noise; "
        "100 Hz–1 kHz) reach 4e-4; unit, frame and column errors are O(1) or factors"
    ),
    "omegadot_rate": (
        f"relative {RATE_RTOL:g} of |ω̇|, never below 2·max(|D₂ₕω − Dₕω|) over ±2 samples "
        f"plus {NOISE_SIGMAS:g}σ of the differenced ω noise; clean or rounded data reach 3e-4"
    ),
    "hinge_axes": (
        f"{AXIS_TOL:g} rad (0.006°): 20× the 5e-6 rad of quaternions rounded to six "
        "decimals; a wrong axis or a swapped quaternion column is off by O(1)"
    ),
    "data_check": (
        "that of `solve` (DATA_RESIDUAL_RTOL), so both agree; its normalization by "
        "‖Φ_q‖·‖q̈‖ + ‖ζ‖ is 20–100× larger than the per-hinge sums of terms"
    ),
    "hinge_points": (
        f"relative {HINGE_RTOL:g} of the summed magnitudes of the terms: exact data give "
        "1e-15, data rounded to 6 decimals or 6–7 digits up to 1.1e-5; a 1 mm error in the "
        "1.21 m length of B3 gives 3.8e-4 (and 0.1 mm fails data_check)"
    ),
    "hinge_rotation": (
        f"relative {HINGE_RTOL:g} of the summed magnitudes of the terms (rounded data: up to "
        "1.1e-5)"
    ),
    "force_balance": (
        f"relative {BALANCE_RTOL:g} of |F_i| + Σ|F_k| + m̂|a − g| with m̂ fitted by least "
        "squares, and m̂ > 0; rounded data reach 3e-6, real Adams runs close to 1e-13–3e-9"
    ),
    "moment_balance": (
        f"relative {BALANCE_RTOL:g} of the summed moment magnitudes with (J11, J22, J33) "
        "fitted by least squares; rounded data reach 9e-6"
    ),
}


#: the base tolerance of each check, by check name (a :class:`Tolerances` field)
_BASE_FIELD = {
    "quaternion_norm": "quaternion",
    "omega_rate": "rate",
    "omegadot_rate": "rate",
    "hinge_axes": "axis",
    "data_check": "data",
    "hinge_points": "hinge",
    "hinge_rotation": "hinge",
    "force_balance": "balance",
    "moment_balance": "balance",
}


@dataclass
class Tolerances:
    """The tolerances every check and hypothesis test uses.

    The base tolerances default to the module constants (``data``: ``solve``'s
    DATA_RESIDUAL_RTOL).  ``floors``: check name → noise floor per group (nb or nh,), from
    :func:`noise_floors`; a group's effective tolerance is max(base, floor).
    """

    quaternion: float = QUAT_NORM_TOL
    rate: float = RATE_RTOL
    axis: float = AXIS_TOL
    hinge: float = HINGE_RTOL
    balance: float = BALANCE_RTOL
    data: float | None = None
    floors: dict = field(default_factory=dict)
    #: samples per step of the rate checks' central differences (1; larger for noisy data,
    #: see :func:`_fd_step`)
    fd_step: int = 1

    def __post_init__(self):
        if self.data is None:
            from .solve import DATA_RESIDUAL_RTOL

            self.data = DATA_RESIDUAL_RTOL

    @classmethod
    def unlimited(cls) -> Tolerances:
        """Every tolerance infinite: the checks compute their residuals, nothing fails, and
        no hypothesis is tested (the bootstrap's fast path)."""
        inf = math.inf
        return cls(inf, inf, inf, inf, inf, inf)

    def base(self, check: str) -> float:
        return float(getattr(self, _BASE_FIELD[check]))

    def floor(self, check: str, k: int) -> float:
        f = self.floors.get(check)
        return 0.0 if f is None or k >= len(f) else float(f[k])

    def of(self, check: str, k: int | None = None) -> float:
        """Effective tolerance of ``check`` for group ``k`` (None: the largest over groups)."""
        if k is None:
            f = self.floors.get(check)
            return max(self.base(check), float(np.max(f)) if f is not None and len(f) else 0.0)
        return max(self.base(check), self.floor(check, k))

    def vec(self, check: str, n: int) -> np.ndarray:
        return np.array([self.of(check, k) for k in range(n)])


# ---------------------------------------------------------------------------------------
# report objects
# ---------------------------------------------------------------------------------------
@dataclass
class CheckResult:
    """One check.

    name : identifier (see the module docstring).  title : what is compared, in words.
    measure : the per-sample residual, e.g. ``|ω − ω_q| / |ω_q|``.
    tolerance : the residual's effective limit, max(base_tolerance, noise floor), the
        largest over the groups; a group passes when its residual stays within
        ``group_tolerance[group]``.
    groups : the columns of ``residual``: body names or hinge names.
    residual : shape (n_samples, len(groups)), dimensionless (``hinge_axes``: rad); NaN
        where not evaluated (the first and last samples of the rate checks).
    passed : True, False, or None when the check could not be made (``skipped`` says why).
    failing : the groups whose residual exceeds the tolerance.
    diagnoses : root causes in words, found by testing the usual mistakes.
    info : check-specific numbers (fitted scales, masses, hinge points, …).
    consequences : failures explained by another check's failure (a bad ω spoils the hinge
        rows of its body); they are not root causes.
    remarks : informational sentences that do not affect the verdict.
    base_tolerance : the noise-free tolerance (:data:`TOLERANCES`).
    noise_floor : group → the noise floor estimated from the data (:func:`noise_floors`);
        empty for noise-free data or ``noise='none'``.
    """

    name: str
    title: str
    measure: str
    tolerance: float
    groups: list[str]
    residual: np.ndarray
    passed: bool | None
    failing: list[str] = field(default_factory=list)
    diagnoses: list[str] = field(default_factory=list)
    skipped: str | None = None
    info: dict = field(default_factory=dict)
    consequences: list[str] = field(default_factory=list)
    remarks: list[str] = field(default_factory=list)
    base_tolerance: float | None = None
    noise_floor: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        if self.base_tolerance is None:
            self.base_tolerance = self.tolerance

    @property
    def group_tolerance(self) -> dict[str, float]:
        """Effective tolerance of each group: max(base_tolerance, its noise floor)."""
        return {g: max(self.base_tolerance, self.noise_floor.get(g, 0.0)) for g in self.groups}

    @property
    def raised(self) -> dict[str, float]:
        """The groups whose tolerance the noise floor raised above the base one."""
        return {g: v for g, v in self.noise_floor.items() if v > self.base_tolerance}

    @property
    def max_residual(self) -> float:
        return _nanmax(self.residual)

    @property
    def group_max(self) -> dict[str, float]:
        """Largest residual of each group (NaN where never evaluated)."""
        return {g: _nanmax(self.residual[:, k]) for k, g in enumerate(self.groups)}

    @property
    def tolerance_reason(self) -> str:
        return TOLERANCES.get(self.name, "")

    def summary(self) -> dict:
        """Plain-data summary (JSON-ready)."""
        return {
            "name": self.name,
            "title": self.title,
            "measure": self.measure,
            "max_residual": _finite(self.max_residual),
            "tolerance": self.tolerance,
            "base_tolerance": self.base_tolerance,
            "noise_floor": {g: _finite(v) for g, v in self.noise_floor.items()},
            "passed": self.passed,
            "failing": list(self.failing),
            "group_max": {g: _finite(v) for g, v in self.group_max.items()},
            "diagnoses": list(self.diagnoses),
            "consequences": list(self.consequences),
            "remarks": list(self.remarks),
            "skipped": self.skipped,
            "tolerance_reason": self.tolerance_reason,
        }


@dataclass
class CheckReport:
    """The data-versus-model report of :func:`check_data`.

    ok : every check that could be made passed.
    checks : the :class:`CheckResult` list, in report order.
    diagnoses : the root-cause sentences, most basic first (units and frames before the
        geometry and the balances that they spoil).
    time : shape (n,), s.  notes : reader notes and informational lines (sign flips, …).
    """

    ok: bool
    checks: list[CheckResult]
    diagnoses: list[str]
    time: np.ndarray
    body_names: list[str]
    hinge_names: list[str]
    robot_name: str
    source: str
    form: str
    notes: list[str] = field(default_factory=list)
    noise: str = "none"
    noise_sigma: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> CheckResult:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def failed(self) -> list[CheckResult]:
        return [c for c in self.checks if c.passed is False]

    def to_dict(self) -> dict:
        return {
            "ok": self.ok,
            "robot": self.robot_name,
            "source": self.source,
            "constraint_form": self.form,
            "noise": self.noise,
            "n_samples": int(len(self.time)),
            "checks": [c.summary() for c in self.checks],
            "diagnoses": list(self.diagnoses),
            "notes": list(self.notes),
        }


# ---------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------
def _nanmax(a) -> float:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else math.nan


def _finite(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(v * v, axis=-1))


def _fmt(v: float) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.3g}"


def _vec(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}g}" for x in np.where(np.abs(v) < 5e-7, 0.0, v)) + ")"


def _central(x: np.ndarray, t: np.ndarray, k: int) -> np.ndarray:
    """Central difference of ``x`` (n, …) over ``t`` (n,) with step ``k`` samples.

    Second-order accurate also on non-uniform grids (the 3-point formula of
    ``np.gradient`` with spacings t_i − t_(i−k) and t_(i+k) − t_i).  NaN where i − k < 0 or
    i + k ≥ n.
    """
    n = len(t)
    out = np.full(x.shape, np.nan)
    if n < 2 * k + 1:
        return out
    i = np.arange(k, n - k)
    shape = (-1,) + (1,) * (x.ndim - 1)
    hs = (t[i] - t[i - k]).reshape(shape)
    hd = (t[i + k] - t[i]).reshape(shape)
    out[k : n - k] = (hs**2 * x[i + k] - hd**2 * x[i - k] + (hd**2 - hs**2) * x[i]) / (
        hs * hd * (hs + hd)
    )
    return out


def _noise_sigma(x: np.ndarray) -> np.ndarray:
    """Noise σ of ``x`` (n, nb, c) per body, from fourth differences along time.

    For white noise of σ, Δ⁴x has variance 70σ²; a smooth signal contributes h⁴·x⁗, which
    is negligible at any sensible sample rate.  σ̂ = RMS(Δ⁴x)/√70 per component, the
    largest over the components (a constant component has none; the median would hide
    the rare steps of quantized data).  Shape (nb,).
    """
    if x.shape[0] < 5:
        return np.zeros(x.shape[1])
    d4 = x[:-4] - 4 * x[1:-3] + 6 * x[2:-2] - 4 * x[3:-1] + x[4:]
    d4 = np.where(np.isfinite(d4), d4, 0.0)
    return np.sqrt(np.mean(d4**2, axis=0)).max(axis=-1) / math.sqrt(70.0)


def _window_max(e: np.ndarray, half: int = 2) -> np.ndarray:
    """max of e (n, …) over samples i − half … i + half, ignoring NaN; NaN where e is NaN."""
    n = e.shape[0]
    z = np.where(np.isfinite(e), e, -np.inf)
    pad = np.full((half,) + e.shape[1:], -np.inf)
    zp = np.concatenate([pad, z, pad])
    out = np.max(np.stack([zp[k : k + n] for k in range(2 * half + 1)]), axis=0)
    return np.where(np.isfinite(e), out, np.nan)


def _who(names: list[str], all_names: list[str]) -> str:
    if len(names) == len(all_names) and len(names) > 1:
        return "all bodies"
    return ", ".join(names)


def _hinge_index_text(robot, j: int) -> str:
    jt = robot.joints[j]
    return f"{jt.name} ({jt.parent}–{jt.child})"


# signed permutation matrices, identity excluded (48 − 1)
_SIGNED_PERMS = [
    (perm, signs)
    for perm in itertools.permutations(range(3))
    for signs in itertools.product((1.0, -1.0), repeat=3)
    if not (perm == (0, 1, 2) and signs == (1.0, 1.0, 1.0))
]
_AXES = ("x", "y", "z")


def _perm_text(col_names: list[str], perm, signs) -> str:
    """'B4.WX and B4.WY look swapped' or 'B4.WX holds −y, …' for meas[r] = s_r·true[perm[r]]."""
    changed = [r for r in range(3) if perm[r] != r or signs[r] < 0]
    if all(s > 0 for s in signs) and len(changed) == 2:
        a, b = changed
        return f"{col_names[a]} and {col_names[b]} look swapped"
    parts = [
        f"{col_names[r]} holds the {'−' if signs[r] < 0 else ''}{_AXES[perm[r]]} component"
        for r in changed
    ]
    return ", ".join(parts)


def _known_factor(k: float, rtol: float = FACTOR_RTOL) -> str | None:
    """Name a fitted scale factor meas/expected: 'deg', 'rad-as-deg', 'ms', 'sign' or None."""
    for ref, name in ((DEG, "deg"), (1.0 / DEG, "rad-as-deg"), (1000.0, "ms"), (-1.0, "sign")):
        if abs(k / ref - 1.0) <= rtol:
            return name
    return None


# ---------------------------------------------------------------------------------------
# vector-against-rate hypothesis testing (ω against Λ̇, ω̇ against ω)
# ---------------------------------------------------------------------------------------
def _rel_rate(meas, pred, floor, rtol=RATE_RTOL) -> np.ndarray:
    """|meas − pred| / max(|pred|, floor/rtol), shape (n, nb): ≤ rtol is a pass."""
    res = _norm(meas - pred)
    den = np.maximum(_norm(pred), floor / rtol)
    return np.where(den > 0, res / np.where(den > 0, den, 1.0), 0.0)


def _passes(rel: np.ndarray, tol: float) -> bool:
    v = rel[np.isfinite(rel)]
    return bool(v.size == 0 or v.max() <= tol)


def _scale_fit(meas, pred) -> float:
    """k minimizing Σ|meas − k·pred|² over the finite samples of one body (n, 3)."""
    ok = np.all(np.isfinite(pred), axis=-1) & np.all(np.isfinite(meas), axis=-1)
    den = float(np.sum(pred[ok] ** 2))
    return float(np.sum(meas[ok] * pred[ok]) / den) if den > 0 else math.nan


@dataclass
class _Explained:
    """A hypothesis that explains a body's failure: its key and the sentence."""

    key: str
    text: str
    factor: float = 1.0


def _explain_vector(
    b: int,
    meas: np.ndarray,
    pred: np.ndarray,
    A: np.ndarray,
    floor: np.ndarray,
    col_names: list[str],
    body_names: list[str],
    what: str,
    unit: str,
    extra: list[tuple[str, str, np.ndarray]] = (),
    tol: float = RATE_RTOL,
) -> _Explained | None:
    """Find the transform of the expected vector that reproduces body b's measurement.

    meas, pred : (n, nb, 3), world.  A : (n, nb, 3, 3).  floor : (n, nb) absolute error bound.
    what : 'angular rates' or 'angular accelerations'.  unit : 'deg/s' or 'deg/s²'.
    extra : (key, sentence, prediction (n, 3)) alternatives tried after the standard ones.
    tol : the relative residual a hypothesis must reach (body b's effective tolerance).
    """
    m = meas[:, b]
    fb = floor[:, b][:, None]
    name = body_names[b]
    # on noisy data (tolerance raised) a factor fitted to the record is known to a few %
    # only; the known factors (57.3, 1/57.3, 1000, −1) stay far apart at NOISY_FACTOR_RTOL
    frtol = FACTOR_RTOL if tol <= RATE_RTOL else NOISY_FACTOR_RTOL

    def ok(p, scale=1.0):
        return _passes(_rel_rate(m[:, None], p[:, None], abs(scale) * fb), tol)

    # 1. a pure scale factor: units, time base or sign
    k = _scale_fit(m, pred[:, b])
    if math.isfinite(k) and k != 0 and abs(k - 1.0) > FACTOR_RTOL and ok(k * pred[:, b], k):
        kind = _known_factor(k, frtol)
        if kind == "deg":
            return _Explained(
                "deg",
                f"{what} look like {unit} (<who>: the measured values are <k>× what "
                f"the data imply; 180/π = {DEG:.4g}): declare `data: units: {{angle: deg}}` "
                "in the config or export radians",
                k,
            )
        if kind == "rad-as-deg":
            return _Explained(
                "rad-as-deg",
                f"{what} look converted from degrees twice (<who>: <k>× what the data "
                "imply, π/180): the data are in radians but the config declares deg",
                k,
            )
        if kind == "ms":
            return _Explained(
                "ms",
                f"{what} are <k>× what the data imply (<who>): the time column looks like "
                "ms; declare `data: units: {time: ms}` or export seconds",
                k,
            )
        if kind == "sign":
            return _Explained(
                "sign",
                f"the {what} have the wrong sign (the measured values are minus "
                "what the data imply)",
                k,
            )
        return _Explained(
            "scale", f"the {what} are {k:.6g}× what the data imply (a unit factor?)", k
        )
    # 2. body components instead of world components (possibly also scaled)
    pb = body_from_world(A[:, b], pred[:, b])
    kb = _scale_fit(m, pb)
    if math.isfinite(kb) and kb != 0 and ok(kb * pb, kb):
        if _known_factor(kb, frtol) == "sign" and what == "angular rates":
            # −Aᵀ·ω_q is exactly what a conjugated quaternion gives (world ↔ body)
            return _Explained(
                "qconj",
                _CONJ_TEXT,
            )
        also = ""
        if _known_factor(kb, frtol) == "deg":
            also = f" and in {unit}"
        elif abs(kb - 1.0) > FACTOR_RTOL:
            also = f", scaled by {kb:.4g}"
        return _Explained(
            "body",
            f"{what} look like body components (<who>{also}): the wide CSV wants world components",
            kb,
        )
    # 3. permuted / sign-flipped columns
    best = None
    for perm, signs in _SIGNED_PERMS:
        p = pred[:, b][:, list(perm)] * np.asarray(signs)
        if ok(p):
            r = _rel_rate(m[:, None], p[:, None], fb)
            score = _nanmax(r)
            if best is None or score < best[0]:
                best = (score, perm, signs)
    if best is not None:
        _, perm, signs = best
        return _Explained("perm", f"{_perm_text(col_names, perm, signs)}", 1.0)
    # 4. another body's columns
    for c in range(pred.shape[1]):
        if c != b and ok(pred[:, c]) and not ok(pred[:, b]):
            return _Explained(
                "other",
                f"its {what} match {body_names[c]}'s quaternion: the columns of {name} and "
                f"{body_names[c]} look swapped",
            )
    for key, text, p in extra:
        if ok(p):
            return _Explained(key, text)
    return None


# ---------------------------------------------------------------------------------------
# the checks
# ---------------------------------------------------------------------------------------
def _check_quaternion_norm(samples, tol: Tolerances) -> tuple[CheckResult, np.ndarray]:
    q = np.asarray(samples.quaternion, dtype=float)
    nrm = _norm(q)
    dev = np.abs(nrm - 1.0)
    names = list(samples.body_names)
    lim = tol.vec("quaternion_norm", len(names))
    failing = [names[b] for b in range(len(names)) if _nanmax(dev[:, b]) > lim[b]]
    diag = []
    for b in failing:
        k = names.index(b)
        diag.append(
            f"{b} quaternion is not unit (norm {np.min(nrm[:, k]):.6g} to "
            f"{np.max(nrm[:, k]):.6g}): the four {b}.quaternion columns are not a rotation "
            "(wrong columns, scaled, or another angle convention)"
        )
    res = CheckResult(
        "quaternion_norm",
        "quaternion norm, as given",
        "| ‖Λ‖ − 1 |",
        tol.of("quaternion_norm"),
        names,
        dev,
        not failing,
        failing,
        diag,
    )
    safe = np.where(nrm[..., None] > 0, q / np.where(nrm[..., None] > 0, nrm[..., None], 1), q)
    return res, safe


def _omega_from_quaternion(L: np.ndarray, t: np.ndarray, step: int = 1):
    """ω_q (n, nb, 3, world), its error bound (n, nb) and A (n, nb, 3, 3) from Λ (n, nb, 4).

    ω(i) = 2·G(Λ)·Λ̇ (SPEC §2) with Λ̇ = D_h Λ (central differences, after making the signs
    continuous), ω = A·ω(i).  Bound on |ω_q error|: 4·max(|D_2h Λ − D_h Λ|) over ±2 samples
    + NOISE_SIGMAS·√6·σ_Λ/Δt (see :data:`TOLERANCES`).
    """
    Lc = make_sign_continuous(L)
    d1 = _central(Lc, t, step)
    d2 = _central(Lc, t, 2 * step)
    A = rotation_from_quaternion(Lc)
    G = G_from_quaternion(Lc)
    w_b = 2.0 * np.einsum("nbij,nbj->nbi", G, d1)
    w = world_from_body(A, w_b)
    h = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    sigma = _noise_sigma(Lc)
    floor = 4.0 * _window_max(_norm(d2 - d1), 2 * step) + NOISE_SIGMAS * math.sqrt(6.0) * sigma[
        None, :
    ] / (step * h)
    w[~np.isfinite(floor)] = np.nan
    return w, floor, A


def _rate_floor(x: np.ndarray, t: np.ndarray, step: int = 1):
    """D_h x (n, nb, 3) and its error bound (n, nb) (see :data:`TOLERANCES`)."""
    d1 = _central(x, t, step)
    d2 = _central(x, t, 2 * step)
    h = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    sigma = _noise_sigma(x)
    floor = 2.0 * _window_max(_norm(d2 - d1), 2 * step) + NOISE_SIGMAS * math.sqrt(1.5) * sigma[
        None, :
    ] / (step * h)
    d1 = np.where(np.isfinite(floor)[..., None], d1, np.nan)
    return d1, floor


def _col_names(body: str, group: str) -> list[str]:
    return [f"{body}.{s}" for s in GROUPS[group]]


def _finish_rate_check(
    name, title, measure, meas, pred, A, floor, samples, group, what, unit, tol, extra_fn=None
):
    """The per-body verdict and diagnoses of one rate check."""
    names = list(samples.body_names)
    n = len(samples.time)
    rel = _rel_rate(meas, pred, floor)
    rel = np.where(np.isfinite(floor), rel, np.nan)
    lim = tol.vec(name, len(names))
    failing_idx = [b for b in range(len(names)) if not _passes(rel[:, b], lim[b])]
    explained: dict[int, _Explained | None] = {}
    for b in failing_idx:
        extra = extra_fn(b) if extra_fn is not None else []
        explained[b] = _explain_vector(
            b,
            meas,
            pred,
            A,
            floor,
            _col_names(names[b], group),
            names,
            what,
            unit,
            extra,
            lim[b],
        )
    diag = _group_explanations(explained, names, what)
    res = CheckResult(
        name,
        title,
        measure,
        tol.of(name),
        names,
        rel,
        not failing_idx,
        [names[b] for b in failing_idx],
        diag,
        info={"explained": {names[b]: (e.key if e else None) for b, e in explained.items()}},
    )
    if n < MIN_FD_SAMPLES:
        res.passed = None
        res.failing, res.diagnoses = [], []
        res.skipped = f"needs at least {MIN_FD_SAMPLES} samples for central differences"
    return res


def _group_explanations(explained, names, what) -> list[str]:
    """One sentence per hypothesis; unit-like ones shared by several bodies are merged."""
    out = []
    by_key: dict[str, list[int]] = {}
    for b, e in explained.items():
        if e is not None and e.key in ("deg", "rad-as-deg", "ms", "body", "qconj", "qorder"):
            by_key.setdefault(e.key, []).append(b)
    done = set()
    for bs in by_key.values():
        ks = [explained[b].factor for b in bs]
        k_text = (
            f"{np.mean(ks):.4g}"
            if np.ptp(ks) <= 1e-3 * abs(np.mean(ks))
            else (f"{min(ks):.4g} to {max(ks):.4g}")
        )
        who = _who([names[b] for b in bs], names)
        out.append(explained[bs[0]].text.replace("<who>", who).replace("<k>", k_text))
        done.update(bs)
    for b, e in explained.items():
        if b in done:
            continue
        if what == "angular rates":
            head = f"{names[b]} angular velocity does not match its quaternion rate"
        else:
            head = (
                f"{names[b]} angular acceleration does not match the rate of its angular velocity"
            )
        if e is None:
            out.append(f"{head} (columns swapped or wrong frame?)")
        elif e.key == "perm":
            out.append(f"{head} (columns swapped or wrong frame?): {e.text}")
        else:
            out.append(f"{head}: {e.text}")
    return out


def _check_omega(samples, L, t, tol: Tolerances):
    w_q, floor, A = _omega_from_quaternion(L, t, tol.fd_step)
    meas = np.asarray(samples.omega, dtype=float)

    def extra(b):
        alts = []
        for key, text, Lalt in (
            (
                "qconj",
                _CONJ_TEXT,
                L * np.array([1.0, -1.0, -1.0, -1.0]),
            ),
            (
                "qorder",
                "quaternion columns look scalar-last (<who>): (x, y, z, w) instead of the "
                "scalar-first (w, x, y, z) of the wide CSV",
                L[..., [3, 0, 1, 2]],
            ),
        ):
            w_alt, _, _ = _omega_from_quaternion(Lalt[:, b : b + 1], t, tol.fd_step)
            alts.append((key, text, w_alt[:, 0]))
        return alts

    res = _finish_rate_check(
        "omega_rate",
        "angular velocity ω against the rate of the quaternion",
        "|ω − A·2G·Λ̇| / |ω|, Λ̇ by central differences",
        meas,
        w_q,
        A,
        floor,
        samples,
        "omega",
        "angular rates",
        "deg/s",
        tol,
        extra,
    )
    res.info["omega_q"] = w_q
    return res, w_q, A


def _check_omegadot(samples, w_ref, A, t, tol: Tolerances):
    meas = np.asarray(samples.omegadot, dtype=float)
    wd, floor = _rate_floor(w_ref, t, tol.fd_step)
    return _finish_rate_check(
        "omegadot_rate",
        "angular acceleration ω̇ against the rate of ω",
        "|ω̇ − Dω| / |ω̇|, Dω by central differences",
        meas,
        wd,
        A,
        floor,
        samples,
        "omegadot",
        "angular accelerations",
        "deg/s²",
        tol,
    )


def _check_hinge_axes(robot, A, tol: Tolerances) -> CheckResult:
    n = A.shape[0]
    nh = len(robot.joints)
    dist = np.zeros((n, nh))
    for j, jt in enumerate(robot.joints):
        up = (
            jt.axis_parent
            if jt.parent_index < 0
            else world_from_body(A[:, jt.parent_index], jt.axis_parent)
        )
        uc = world_from_body(A[:, jt.child_index], jt.axis_child)
        dist[:, j] = _norm(up - uc)
    names = [jt.name for jt in robot.joints]
    lim = tol.vec("hinge_axes", nh)
    failing = [names[j] for j in range(nh) if _nanmax(dist[:, j]) > lim[j]]
    return CheckResult(
        "hinge_axes",
        "hinge axes through the parent and through the child coincide",
        "|A_p·s_p − A_c·s_c| (rad)",
        tol.of("hinge_axes"),
        names,
        dist,
        not failing,
        failing,
    )


def _hinge_rows(robot, state, form):
    """Per-row residual r = Φ_q·q̈ − ζ (n, 6nh) and sum-of-terms scale (n, 6nh)."""
    Phi_q = constraint_jacobian(robot, state.L, form, state.A)
    z = zeta(robot, state.L, state.Ldot, form, state.A)
    qdd = state.qddot()
    r = np.einsum("nij,nj->ni", Phi_q, qdd) - z
    scale = np.einsum("nij,nj->ni", np.abs(Phi_q), np.abs(qdd)) + np.abs(z)
    return r, scale


def _group_rel(r, scale, rows) -> np.ndarray:
    """‖r[rows]‖ / ‖scale[rows]‖ per sample (n,), 0 where the hinge never moves."""
    num = _norm(r[:, rows])
    den = _norm(scale[:, rows])
    atol = 1e-12 * max(_nanmax(den), 0.0) if np.isfinite(_nanmax(den)) else 0.0
    den = den + atol
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _kin_K(omega, omegadot) -> np.ndarray:
    """K = ω̇~ + ω~·ω~, (n, nb, 3, 3): the acceleration of a body-fixed point is a + K·c."""
    W = skew(omega)
    return skew(omegadot) + W @ W


@dataclass
class _HingeTerms:
    """The position rows of hinge j as a_c − a_p = B_p·C_pj − B_c·C_cj (n, 3), B = K·A.

    Bp is None for the ground (its point is fixed, C_pj in world coordinates).
    """

    rhs: np.ndarray
    Bp: np.ndarray | None
    Bc: np.ndarray
    Cp: np.ndarray | None
    Cc: np.ndarray
    acc_scale: np.ndarray  # (n,) |a_c| + |a_p|

    def rel(self, Cp=None, Cc=None, k: float = 1.0) -> float:
        """Largest relative residual of the rows with points Cp, Cc (default: config)."""
        Cp = self.Cp if Cp is None else Cp
        Cc = self.Cc if Cc is None else Cc
        T = -np.einsum("nij,j->ni", self.Bc, Cc)
        terms = self.acc_scale + abs(k) * np.sum(np.abs(self.Bc) @ np.abs(Cc), axis=-1)
        if self.Bp is not None:
            T = T + np.einsum("nij,j->ni", self.Bp, Cp)
            terms = terms + abs(k) * np.sum(np.abs(self.Bp) @ np.abs(Cp), axis=-1)
        res = _norm(self.rhs - k * T)
        den = terms + 1e-12 * max(_nanmax(terms), 0.0)
        return _nanmax(np.where(den > 0, res / np.where(den > 0, den, 1.0), 0.0))

    def scale_fit(self) -> float:
        """One factor k on the configured geometry: a_c − a_p ≈ k·(B_p·C_p − B_c·C_c)."""
        T = -np.einsum("nij,j->ni", self.Bc, self.Cc)
        if self.Bp is not None:
            T = T + np.einsum("nij,j->ni", self.Bp, self.Cp)
        den = float(np.sum(T**2))
        return float(np.sum(self.rhs * T) / den) if den > 0 else math.nan


def _hinge_terms(robot, j, A, K, acc) -> _HingeTerms:
    jt = robot.joints[j]
    p, c = jt.parent_index, jt.child_index
    Bc = K[:, c] @ A[:, c]
    a_p = acc[:, p] if p >= 0 else np.zeros_like(acc[:, c])
    Bp = K[:, p] @ A[:, p] if p >= 0 else None
    return _HingeTerms(
        acc[:, c] - a_p,
        Bp,
        Bc,
        jt.point_parent if p >= 0 else None,
        jt.point_child,
        _norm(acc[:, c]) + _norm(a_p),
    )


def _lstsq_near(D: np.ndarray, b: np.ndarray, x0: np.ndarray):
    """min ‖D·x − b‖ with x closest to x0 in D's null space.  D (n, 3, m), b (n, 3).

    Returns x (m,) and ``determined`` (m,) bool: components not moved by the null space.
    """
    m = D.shape[2]
    Df = D.reshape(-1, m)
    bf = (b - np.einsum("nij,j->ni", D, x0)).reshape(-1)
    sc = _norm(Df.T)
    sc = np.where(sc > 0, sc, 1.0)
    U, s, Vt = np.linalg.svd(Df / sc, full_matrices=False)
    keep = s > 1e-8 * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
    delta = (Vt[keep].T @ ((U[:, keep].T @ bf) / s[keep])) / sc
    null = Vt[~keep]
    det = np.sum(null**2, axis=0) < 1e-6 if null.size else np.ones(m, bool)
    return x0 + delta, det


@dataclass
class _SideFit:
    """One body's hinge point of hinge j refitted to the data, the other body's kept."""

    hinge: str
    kind: str  # 'inner' (the body is the hinge's child) or 'outer'
    config: np.ndarray  # (3,) m, body frame
    point: np.ndarray  # (3,) m, body frame, least squares
    determined: np.ndarray  # (3,) bool
    rel_after: float


def _fit_side(robot, j, side: str, ht: _HingeTerms) -> _SideFit:
    name = robot.joints[j].name
    if side == "child":
        # −B_c·C_c = rhs − B_p·C_p
        target = ht.rhs - (np.einsum("nij,j->ni", ht.Bp, ht.Cp) if ht.Bp is not None else 0.0)
        x, det = _lstsq_near(-ht.Bc, target, ht.Cc)
        return _SideFit(name, "inner", ht.Cc, x, det, ht.rel(Cc=x))
    target = ht.rhs + np.einsum("nij,j->ni", ht.Bc, ht.Cc)
    x, det = _lstsq_near(ht.Bp, target, ht.Cp)
    return _SideFit(name, "outer", ht.Cp, x, det, ht.rel(Cp=x))


def _check_hinges(
    robot, state, form, bad_bodies: set[int], samples, bad_axes: set[str], tol: Tolerances
):
    """hinge_points and hinge_rotation checks with their diagnoses."""
    r, scale = _hinge_rows(robot, state, form)
    nh = len(robot.joints)
    n = r.shape[0]
    pos = np.zeros((n, nh))
    rot = np.zeros((n, nh))
    for j in range(nh):
        pos[:, j] = _group_rel(r, scale, slice(6 * j, 6 * j + 3))
        rot[:, j] = _group_rel(r, scale, slice(6 * j + 3, 6 * j + 5))
    names = [jt.name for jt in robot.joints]
    lim_pos = tol.vec("hinge_points", nh)
    lim_rot = tol.vec("hinge_rotation", nh)
    fail_pos = [j for j in range(nh) if _nanmax(pos[:, j]) > lim_pos[j]]
    fail_rot = [j for j in range(nh) if _nanmax(rot[:, j]) > lim_rot[j]]
    pos_check = CheckResult(
        "hinge_points",
        "hinge-point accelerations from both bodies agree (position rows of Φ_q·q̈ = ζ)",
        "‖rows x,y,z of Φ_q·q̈ − ζ‖ / sum of term magnitudes",
        tol.of("hinge_points"),
        names,
        pos,
        not fail_pos,
        [names[j] for j in fail_pos],
    )
    rot_check = CheckResult(
        "hinge_rotation",
        "relative angular acceleration about the hinge axis (rotation rows of Φ_q·q̈ = ζ)",
        "‖rows rot1,rot2 of Φ_q·q̈ − ζ‖ / sum of term magnitudes",
        tol.of("hinge_rotation"),
        names,
        rot,
        not fail_rot,
        [names[j] for j in fail_rot],
    )
    K = _kin_K(samples.omega, samples.omegadot)
    pos_check.diagnoses, pos_check.consequences, pos_check.info = _diagnose_hinge_points(
        robot,
        fail_pos,
        bad_bodies,
        state.A,
        K,
        np.asarray(samples.acc, float),
        tol=lim_pos,
        floor=np.array([tol.floor("hinge_points", j) for j in range(nh)]),
        acc_tol=max(tol.rate, tol.of("hinge_points")),
    )
    rot_check.diagnoses, rot_check.consequences = _diagnose_hinge_rotation(
        robot, fail_rot, bad_bodies, state, samples, bad_axes
    )
    return pos_check, rot_check


def _explained_by(robot, j, bad_bodies) -> list[str]:
    jt = robot.joints[j]
    return [robot.bodies[b].name for b in (jt.parent_index, jt.child_index) if b in bad_bodies]


def _point_text(f: _SideFit) -> str:
    """'O4 at (0.605, 0, 0) m (config (0.5, 0, 0))'; '?' for undetermined components."""
    v = np.where(np.abs(f.point) < 5e-7, 0.0, f.point)
    shown = ", ".join(f"{x:.6g}" if d else "?" for x, d in zip(v, f.determined, strict=True))
    return f"{f.hinge} at ({shown}) m (config {_vec(f.config, 6)})"


def _diagnose_hinge_points(
    robot, fail, bad_bodies, A, K, acc, tol=HINGE_RTOL, floor=None, acc_tol: float = RATE_RTOL
):
    """Root causes and consequences for the failing hinges of ``hinge_points``.

    A failing hinge next to a body that failed a kinematic check is its consequence.  The
    rest are tested against: one length unit factor (mm) for all of them, and for each
    body, its own hinge points refitted alone (the other bodies' kept): a body whose refit
    makes its failing hinges pass is named, with the fitted points and length.  ``tol``:
    the residual a hypothesis must reach, a scalar or per hinge (also capped at 1 % of the
    hinge's own residual, but never below the hinge's noise floor ``floor`` (nh,): noisy
    data cannot fit better than their noise).  ``acc_tol``: that of the centroid
    acceleration hypotheses.
    """
    diag: list[str] = []
    cons: list[str] = []
    info: dict = {}
    if not fail:
        return diag, cons, info
    names = robot.body_names
    geo = []
    for j in fail:
        up = _explained_by(robot, j, bad_bodies)
        if up:
            cons.append(
                f"hinge {_hinge_index_text(robot, j)} fails because {' and '.join(up)} "
                "failed a kinematic check above"
            )
        else:
            geo.append(j)
    if not geo:
        return diag, cons, info
    terms = {j: _hinge_terms(robot, j, A, K, acc) for j in geo}
    tol_j = np.broadcast_to(np.asarray(tol, float), (len(robot.joints),))
    floor_j = np.zeros(len(robot.joints)) if floor is None else np.asarray(floor, float)
    limit = {j: min(tol_j[j], max(0.01 * terms[j].rel(), floor_j[j])) for j in geo}
    ks = {j: terms[j].scale_fit() for j in geo}
    info["scale"] = {robot.joints[j].name: ks[j] for j in geo}
    scaled_ok = all(math.isfinite(ks[j]) and terms[j].rel(k=ks[j]) <= limit[j] for j in geo)
    hinges = ", ".join(robot.joints[j].name for j in geo)
    if scaled_ok and all(abs(ks[j] / 1000.0 - 1) <= FACTOR_RTOL for j in geo):
        diag.append(
            "lengths look like mm: the centroid accelerations are 1000× what the configured "
            f"hinge points give at hinges {hinges}; declare `data: units: {{length: mm}}` or "
            "export metres"
        )
        info["length_unit"] = "data-mm"
        return diag, cons, info
    if scaled_ok and all(abs(ks[j] * 1000.0 - 1) <= FACTOR_RTOL for j in geo):
        diag.append(
            "the config's lengths look like mm: the configured hinge points are 1000× what "
            f"the data give at hinges {hinges} (the YAML wants lengths in m)"
        )
        info["length_unit"] = "config-mm"
        return diag, cons, info

    side_fits: dict[tuple[int, int], _SideFit] = {}
    for j in geo:
        jt = robot.joints[j]
        side_fits[(j, jt.child_index)] = _fit_side(robot, j, "child", terms[j])
        if jt.parent_index >= 0:
            side_fits[(j, jt.parent_index)] = _fit_side(robot, j, "parent", terms[j])
    info["side_fits"] = side_fits
    explains = {
        b: {j for (j, bb), f in side_fits.items() if bb == b and f.rel_after <= limit[j]}
        for b in range(robot.n_bodies)
    }
    uncovered = set(geo)
    blamed: list[int] = []
    while uncovered:
        size = {b: len(explains[b] & uncovered) for b in explains}
        best = max(size.values(), default=0)
        if best == 0:
            break
        top = [b for b in size if size[b] == best]
        covered = explains[top[0]] & uncovered
        alts = [b for b in top if explains[b] & uncovered == covered]
        hs = sorted(covered)
        hn = ", ".join(robot.joints[k].name for k in hs)
        plural = len(hs) > 1
        if len(alts) == 1:
            b = alts[0]
            blamed.append(b)
            fits = [side_fits[(k, b)] for k in hs]
            text = (
                f"{names[b]} hinge points do not match the data (hinge{'s' if plural else ''} "
                f"{hn} fail{'' if plural else 's'}; {names[b]} is the body common to "
                f"{'them' if plural else 'it'}, and refitting {names[b]}'s hinge points alone "
                f"makes {'them' if plural else 'it'} pass). The data put, in {names[b]}'s "
                "frame: " + "; ".join(_point_text(f) for f in fits)
            )
            text += _length_text(robot, b, fits)
        else:
            who = " or ".join(names[b] for b in alts)
            text = (
                f"{who} hinge points do not match the data (hinge{'s' if plural else ''} {hn} "
                f"fail{'' if plural else 's'}; refitting the points of any one of them makes "
                f"{'them' if plural else 'it'} pass): "
                + "; or ".join(
                    f"in {names[b]}'s frame "
                    + ", ".join(_point_text(side_fits[(k, b)]) for k in hs)
                    + _length_text(robot, b, [side_fits[(k, b)] for k in hs])
                    for b in alts
                )
            )
        diag.append(text)
        uncovered -= covered
    info["blamed"] = [names[b] for b in blamed]
    # a body's centroid-acceleration columns: predicted from its inner hinge
    acc_bad: list[int] = []
    for b in range(robot.n_bodies):
        adj = {k for k in [b] + robot.children(b) if k in uncovered}
        if not adj or b not in adj:
            continue
        ht = terms[b]
        a_p = acc[:, robot.joints[b].parent_index] if ht.Bp is not None else 0.0
        pred = a_p + np.einsum("nij,j->ni", ht.Bp, ht.Cp) if ht.Bp is not None else 0.0 * a_p
        pred = pred - np.einsum("nij,j->ni", ht.Bc, ht.Cc)
        text = _explain_acc(b, acc[:, b], pred, A[:, b], _col_names(names[b], "acc"), acc_tol)
        if text is not None:
            hn = ", ".join(robot.joints[k].name for k in sorted(adj))
            diag.append(
                f"{names[b]} centroid accelerations do not match its hinges (hinges {hn} "
                f"fail): {text}"
            )
            acc_bad.append(b)
            uncovered -= adj
    info["acc_bad_names"] = [names[b] for b in acc_bad]
    for j in sorted(uncovered):
        jt = robot.joints[j]
        diag.append(
            f"hinge {_hinge_index_text(robot, j)} points do not match the data, and no single "
            f"body's refitted points explain it: the hinge points of {jt.parent} and "
            f"{jt.child}, or their centroid accelerations, are wrong"
        )
    return diag, cons, info


def _explain_acc(b, meas, pred, A_b, col_names, tol: float = RATE_RTOL) -> str | None:
    """The transform of the predicted centroid acceleration (n, 3) that gives ``meas``.

    Tried: signed permutations of the world components, body components, one factor.
    Accepted at the relative tolerance of the rate checks (a factor error is O(1)).
    """
    scale = np.maximum(_norm(pred), 1e-12 * max(_nanmax(_norm(pred)), 0.0))

    def ok(p):
        res = _norm(meas - p)
        return _passes(np.where(scale > 0, res / scale, 0.0), tol)

    for perm, signs in _SIGNED_PERMS:
        if ok(pred[:, list(perm)] * np.asarray(signs)):
            return _perm_text(col_names, perm, signs)
    pb = body_from_world(A_b, pred)
    if ok(pb):
        return "they look like body components (the wide CSV wants world components)"
    k = _scale_fit(meas, pred)
    if math.isfinite(k) and k != 0 and ok(k * pred):
        return f"they are {k:.6g}× what the hinges give (a unit factor?)"
    return None


def _length_text(robot, b, fits: list[_SideFit]) -> str:
    """'. B3's length looks like 1.21 m, not 1 m' where the config uses the default points
    ∓length/2·e1 and the data determine their e1 components; '' otherwise."""
    body = robot.bodies[b]
    if body.length is None:
        return ""
    half = body.length / 2.0
    est = []
    for f in fits:
        expect = np.array([-half if f.kind == "inner" else half, 0.0, 0.0])
        if np.allclose(f.config, expect) and f.determined[0]:
            est.append(2.0 * abs(f.point[0]))
    if not est:
        return ""
    length = float(np.mean(est))
    ratio = length / body.length
    if abs(ratio / 1000.0 - 1) <= FACTOR_RTOL or abs(ratio * 1000.0 - 1) <= FACTOR_RTOL:
        return f". {body.name}'s length looks like mm ({body.length:g} against {length:.6g})"
    return f". {body.name}'s length looks like {length:.6g} m, not {body.length:g} m"


def _diagnose_hinge_rotation(robot, fail, bad_bodies, state, samples, bad_axes):
    """Root causes and consequences for the failing hinges of ``hinge_rotation``."""
    diag, cons = [], []
    omega = np.asarray(samples.omega, float)
    for j in fail:
        up = _explained_by(robot, j, bad_bodies)
        jt = robot.joints[j]
        if up:
            cons.append(
                f"hinge {_hinge_index_text(robot, j)} fails because {' and '.join(up)} "
                "failed a kinematic check above"
            )
            continue
        if jt.name in bad_axes:
            cons.append(
                f"hinge {_hinge_index_text(robot, j)} fails because its two axes disagree "
                "(hinge_axes above)"
            )
            continue
        c, p = jt.child_index, jt.parent_index
        w_rel = omega[:, c] - (omega[:, p] if p >= 0 else 0.0)
        w_rel_c = body_from_world(state.A[:, c], w_rel)
        text = (
            f"hinge {_hinge_index_text(robot, j)}: the relative rotation of {jt.child} is "
            "not about the configured axis"
        )
        ax = _principal_axis(w_rel_c)
        if ax is not None:
            text += (
                f"; the data turn {jt.child} about {_vec(ax)} in its own frame, the config's "
                f"child_axis is {_vec(jt.axis_child)}"
            )
        diag.append(text + " (check the hinge's axis and child_axis)")
    return diag, cons


def _diagnose_axes(robot, chk: CheckResult, bad_q: set[int], bad_w: set[int], A, omega) -> None:
    for name in chk.failing:
        j = chk.groups.index(name)
        jt = robot.joints[j]
        up = [robot.bodies[b].name for b in (jt.parent_index, jt.child_index) if b in bad_q]
        if up:
            chk.consequences.append(
                f"hinge {_hinge_index_text(robot, j)} axes disagree because the quaternion of "
                f"{' and '.join(up)} failed above"
            )
            continue
        worst = min(_nanmax(chk.residual[:, j]) / 2.0, 1.0)
        angle = math.degrees(2.0 * math.asin(worst))
        text = (
            f"hinge {_hinge_index_text(robot, j)}: its axis through {jt.parent} (axis "
            f"{_vec(jt.axis_parent)}) and through {jt.child} (child_axis "
            f"{_vec(jt.axis_child)}) differ by up to {angle:.3g}° in the data: the configured "
            f"axes are wrong, or the quaternion columns of {jt.parent} or {jt.child} are"
        )
        c, p = jt.child_index, jt.parent_index
        if c not in bad_w and p not in bad_w:
            w_rel = omega[:, c] - (omega[:, p] if p >= 0 else 0.0)
            ax_c = _principal_axis(body_from_world(A[:, c], w_rel))
            if ax_c is not None:
                text += (
                    f". The data turn {jt.child} relative to {jt.parent} about {_vec(ax_c)} "
                    f"in {jt.child}'s frame"
                )
                up = world_from_body(A[:, c], ax_c)  # (n, 3) world
                in_p = up if p < 0 else body_from_world(A[:, p], up)
                if np.ptp(in_p, axis=0).max() < 1e-3:
                    where = "the world" if p < 0 else f"{jt.parent}'s"
                    text += f" and {_vec(in_p.mean(axis=0))} in {where}"
        chk.diagnoses.append(text)


def _principal_axis(w: np.ndarray) -> np.ndarray | None:
    """The fixed direction of vectors w (n, 3), sign-normalized, or None if they are not
    (within 1e-3) all parallel to one axis or all zero."""
    if not np.any(_norm(w) > 0):
        return None
    _, sv, Vt = np.linalg.svd(w, full_matrices=False)
    if sv.size > 1 and sv[1] > 1e-3 * sv[0]:
        return None
    ax = Vt[0]
    return ax * np.sign(ax[np.argmax(np.abs(ax))])


# ---------------------------------------------------------------------------------------
# Newton–Euler fits
# ---------------------------------------------------------------------------------------
def _force_sums(robot, force):
    """y_i = F_i − Σ_k F_k (n, nb, 3) and the term scale |F_i| + Σ_k |F_k| (n, nb)."""
    y = np.array(force, dtype=float, copy=True)
    s = _norm(force)
    for jt in robot.joints:
        p, c = jt.parent_index, jt.child_index
        if p >= 0:
            y[:, p] -= force[:, c]
            s[:, p] += _norm(force[:, c])
    return y, s


def _moment_sums(robot, A, force, moment):
    """t_i (n, nb, 3, body) of SPEC §6 and its term scale (n, nb)."""
    c_ii = world_from_body(A, np.stack([j.point_child for j in robot.joints]))
    own = np.cross(c_ii, force)
    t_w = np.array(moment, dtype=float, copy=True) + own
    s = _norm(moment) + _norm(own)
    for jt in robot.joints:
        p, c = jt.parent_index, jt.child_index
        if p < 0:
            continue
        cross = np.cross(world_from_body(A[:, p], jt.point_parent), force[:, c])
        t_w[:, p] -= moment[:, c] + cross
        s[:, p] += _norm(moment[:, c]) + _norm(cross)
    return body_from_world(A, t_w), s


def _mass_fit(x, y, s):
    """Per body: m̂ (nb,) and relative residual (n, nb); m̂ NaN where a − g is always 0."""
    num = np.einsum("nbi,nbi->b", x, y)
    den = np.einsum("nbi,nbi->b", x, x)
    m = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    mm = np.nan_to_num(m)
    res = _norm(y - mm[None, :, None] * x)
    scale = s + np.abs(mm)[None, :] * _norm(x)
    scale = scale + 1e-12 * np.max(scale, axis=0, initial=0.0)[None, :]
    rel = np.where(scale > 0, res / np.where(scale > 0, scale, 1.0), 0.0)
    return m, rel


def _force_verdict(m, rel, lim) -> np.ndarray:
    """(nb,) bool: the force balance holds (residual within tolerance ``lim`` (nb,), mass
    positive)."""
    ok_res = np.array([_passes(rel[:, b], lim[b]) for b in range(rel.shape[1])])
    ok_sign = ~(np.isfinite(m) & (m <= 0))
    return ok_res & ok_sign


def _check_force(
    robot, samples, A, bad_kin: set[int], acc_unit: str | None, tol: Tolerances
) -> CheckResult:
    """``force_balance``; ``bad_kin``: bodies whose ω, ω̇ or acceleration failed above."""
    names = robot.body_names
    force = np.asarray(samples.force, float)
    x = np.asarray(samples.acc, float) - np.asarray(robot.gravity, float)
    y, s = _force_sums(robot, force)
    m, rel = _mass_fit(x, y, s)
    lim = tol.vec("force_balance", len(names))
    ok = _force_verdict(m, rel, lim)
    failing = [b for b in range(len(names)) if not ok[b]]
    chk = CheckResult(
        "force_balance",
        "net hinge force parallel to a − g, one positive mass per body (fitted)",
        "|F_i − Σ F_k − m̂·(a − g)| / sum of term magnitudes",
        tol.of("force_balance"),
        list(names),
        rel,
        not failing,
        [names[b] for b in failing],
        info={"mass": m},
    )
    if not failing:
        true_m = robot.masses()
        for b in range(len(names)):
            if np.isfinite(true_m[b]) and np.isfinite(m[b]) and true_m[b] > 0:
                ratio = m[b] / true_m[b]
                if abs(ratio * 1000 - 1) <= FACTOR_RTOL or abs(ratio / 1000 - 1) <= FACTOR_RTOL:
                    chk.remarks.append(
                        f"{names[b]}: the data's mass is {ratio:.4g}× the config's (forces "
                        "in kN or mN?)"
                    )
        return chk
    _diagnose_force(chk, robot, samples, x, force, m, failing, bad_kin, acc_unit, lim)
    return chk


def _diagnose_force(chk, robot, samples, x, force, m, failing, bad_kin, acc_unit, lim) -> None:
    names = robot.body_names
    nb = len(names)
    fail_names = ", ".join(names[k] for k in failing)

    def all_ok(F, xx=x):
        y, s = _force_sums(robot, F)
        mm, rr = _mass_fit(xx, y, s)
        return bool(np.all(_force_verdict(mm, rr, lim)))

    # the accelerations, already blamed by hinge_points for their length unit
    if acc_unit == "data-mm":
        g = np.asarray(robot.gravity, float)
        if all_ok(force, np.asarray(samples.acc, float) / 1000.0 - g):
            chk.consequences.append(
                f"the force balance of {fail_names} holds with the accelerations in mm/s² "
                "(hinge_points above)"
            )
            return
    # reversed signs (the force of the body on its hinge)
    if all(np.isfinite(m[b]) and m[b] < 0 for b in failing) and (
        len(failing) == nb or all_ok(-force)
    ):
        chk.diagnoses.append(
            "forces look like reactions: the fitted masses are negative, so F points against "
            "a − g; the data must give the force exerted ON each body by its inner hinge "
            "(flip the sign of every F and M)"
        )
        return
    # two bodies' force columns swapped
    for a, b in itertools.combinations(range(nb), 2):
        F = force.copy()
        F[:, [a, b]] = F[:, [b, a]]
        if all_ok(F):
            chk.diagnoses.append(
                f"{names[a]} and {names[b]} force columns look swapped: the force balance of "
                f"{fail_names} fails, and holds with the two swapped"
            )
            return
    # one body's columns permuted, or in body components
    for b in range(nb):
        for perm, signs in _SIGNED_PERMS:
            F = force.copy()
            # measured[r] = s_r·true[perm[r]]  →  true[perm[r]] = s_r·measured[r]
            F[:, b, list(perm)] = force[:, b] * np.asarray(signs)
            if all_ok(F):
                cols = _perm_text(_col_names(names[b], "force"), perm, signs)
                chk.diagnoses.append(
                    f"{names[b]} force columns do not fit (the force balance of {fail_names} "
                    f"fails): {cols}"
                )
                return
        F = force.copy()
        F[:, b] = world_from_body(rotation_from_quaternion(samples.quaternion[:, b]), force[:, b])
        if all_ok(F):
            chk.diagnoses.append(
                f"{names[b]} forces look like body components (the wide CSV wants world components)"
            )
            return
    for b in failing:
        text = f"{names[b]} force balance fails: F_{names[b]} − Σ F_children is not m·(a − g)"
        if np.isfinite(m[b]) and m[b] <= 0:
            text += f" with a positive mass (fitted {m[b]:.4g} kg)"
        if b in bad_kin:
            chk.consequences.append(text + f" ({names[b]} failed a kinematic check above)")
        else:
            chk.diagnoses.append(
                text + " (force or acceleration columns swapped, scaled or in the wrong frame?)"
            )


def _inertia_fit(W, t, s):
    """Per body: Ĵ (nb, 3), relative residual (n, nb) and rank of the stacked W (nb,)."""
    n, nb = W.shape[:2]
    J = np.full((nb, 3), np.nan)
    rel = np.zeros((n, nb))
    rank = np.zeros(nb, dtype=int)
    for b in range(nb):
        sol, _, rk, _ = np.linalg.lstsq(W[:, b].reshape(-1, 3), t[:, b].reshape(-1), rcond=1e-10)
        J[b] = sol
        rank[b] = rk
        res = _norm(t[:, b] - np.einsum("nij,j->ni", W[:, b], sol))
        scale = s[:, b] + _norm(np.einsum("nij,j->ni", np.abs(W[:, b]), np.abs(sol)))
        scale = scale + 1e-12 * scale.max(initial=0.0)
        rel[:, b] = np.where(scale > 0, res / np.where(scale > 0, scale, 1.0), 0.0)
    return J, rel, rank


def _check_moment(
    robot, samples, A, omega_b, omegadot_b, upstream: set[int], tol: Tolerances
) -> CheckResult:
    names = robot.body_names
    force = np.asarray(samples.force, float)
    moment = np.asarray(samples.moment, float)
    W = inertia_regressor(omega_b, omegadot_b)
    t, s = _moment_sums(robot, A, force, moment)
    J, rel, rank = _inertia_fit(W, t, s)
    n = len(samples.time)
    checkable = 3 * n > rank
    lim = tol.vec("moment_balance", len(names))
    failing = [b for b in range(len(names)) if checkable[b] and not _passes(rel[:, b], lim[b])]
    chk = CheckResult(
        "moment_balance",
        "hinge moments balance J·ω̇ + ω × J·ω, principal inertias fitted",
        "|t_i − W_i·Ĵ_i| / sum of term magnitudes",
        tol.of("moment_balance"),
        list(names),
        rel,
        not failing,
        [names[b] for b in failing],
        info={"inertia": J},
    )
    if not checkable.any():
        chk.passed, chk.skipped = None, "needs more rows than the 3 inertias of a body"
        return chk
    if not failing:
        return chk
    fail_names = ", ".join(names[b] for b in failing)
    if all(b in upstream for b in failing):
        chk.consequences.append(
            f"the moment balance of {fail_names} fails because of the failures above (it "
            "uses ω, ω̇, the hinge points and the forces)"
        )
        return chk

    def all_ok(M):
        tt, ss = _moment_sums(robot, A, force, M)
        _, rr, _ = _inertia_fit(W, tt, ss)
        return all(_passes(rr[:, b], lim[b]) for b in range(len(names)))

    c_ii = world_from_body(A, np.stack([j.point_child for j in robot.joints]))
    if all_ok(moment - np.cross(c_ii, force)):
        chk.diagnoses.append(
            "moments look like they are taken about each centroid, not about the hinge point "
            f"(the moment balance of {fail_names} fails and holds after moving them)"
        )
        return chk
    for a, b in itertools.combinations(range(len(names)), 2):
        M = moment.copy()
        M[:, [a, b]] = M[:, [b, a]]
        if all_ok(M):
            chk.diagnoses.append(
                f"{names[a]} and {names[b]} moment columns look swapped: the moment balance "
                f"of {fail_names} fails, and holds with the two swapped"
            )
            return chk
    for b in failing:
        M = moment.copy()
        M[:, b] = world_from_body(A[:, b], moment[:, b])
        geo_rel, fits = (
            _moment_geometry_fit(robot, b, A, W, force, moment) if b not in upstream else (0, [])
        )
        if all_ok(M):
            chk.diagnoses.append(
                f"{names[b]} moments look like body components (the wide CSV wants world "
                "components)"
            )
        elif fits and geo_rel <= lim[b]:
            chk.diagnoses.append(
                f"{names[b]} hinge points do not match the data (its moment balance fails, "
                f"and holds with {names[b]}'s hinge points fitted along with its inertias). "
                f"The data put, in {names[b]}'s frame: "
                + "; ".join(_point_text(f) for f in fits)
                + _length_text(robot, b, fits)
            )
        elif b in upstream:
            chk.consequences.append(f"{names[b]} moment balance fails (see the failures above)")
        else:
            chk.diagnoses.append(
                f"{names[b]} moment balance fails: moment columns swapped, scaled, in the "
                "wrong frame or about another point?"
            )
    return chk


def _moment_geometry_fit(robot, b, A, W, force, moment):
    """Fit body b's inertias and hinge points together to its moment balance.

    In body components, with F^b = A_bᵀ·F:
    W·J + (F_b^b)~·C_bb − Σ_k (F_k^b)~·C_bk = A_bᵀ·(M_b − Σ_k M_k), linear in J and the C.
    Returns the largest relative residual and the fitted points (:class:`_SideFit`).
    """
    jt = robot.joints[b]
    kids = robot.children(b)
    Ab = A[:, b]
    Fb = body_from_world(Ab, force[:, b])
    blocks = [W[:, b], skew(Fb)]
    rhs_w = moment[:, b].copy()
    scale = _norm(moment[:, b])
    for k in kids:
        blocks.append(-skew(body_from_world(Ab, force[:, k])))
        rhs_w = rhs_w - moment[:, k]
        scale = scale + _norm(moment[:, k])
    D = np.concatenate(blocks, axis=2)  # (n, 3, 6 + 3·len(kids))
    rhs = body_from_world(Ab, rhs_w)
    x0 = np.concatenate(
        [np.zeros(3), jt.point_child] + [robot.joints[k].point_parent for k in kids]
    )
    if 3 * D.shape[0] <= D.shape[2]:
        return math.inf, []
    x, det = _lstsq_near(D, rhs, x0)
    res = _norm(rhs - np.einsum("nij,j->ni", D, x))
    den = scale + np.sum(np.abs(D) @ np.abs(x), axis=-1)
    den = den + 1e-12 * max(_nanmax(den), 0.0)
    rel = _nanmax(np.where(den > 0, res / np.where(den > 0, den, 1.0), 0.0))
    fits = [_SideFit(jt.name, "inner", jt.point_child, x[3:6], det[3:6], rel)]
    for i, k in enumerate(kids):
        sl = slice(6 + 3 * i, 9 + 3 * i)
        fits.append(
            _SideFit(
                robot.joints[k].name, "outer", robot.joints[k].point_parent, x[sl], det[sl], rel
            )
        )
    return rel, fits


# ---------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------
#: hypotheses of ``omega_rate`` under which the measured ω itself is right
_OMEGA_FINE = ("ms", "qconj", "qorder")


def _sigma_of_difference(a: np.ndarray, order: int, gain: float) -> np.ndarray:
    """Robust white-noise σ per channel from the ``order``-th difference along time (the
    method of :func:`sixdof_id.noise.estimate_noise`: MAD, outliers out, RMS/√gain)."""
    from .noise import MAD_TO_SIGMA, OUTLIER_K

    d = np.diff(a, order, axis=0)
    d = d - np.median(d, axis=0)
    s_mad = MAD_TO_SIGMA * np.median(np.abs(d), axis=0)
    inlier = np.abs(d) <= OUTLIER_K * s_mad
    ms = np.sum(np.where(inlier, d**2, 0.0), axis=0) / np.maximum(inlier.sum(axis=0), 1)
    return np.sqrt(ms / gain)


def data_noise(samples) -> dict:
    """The white-noise σ of every channel, group → (nb, k), estimated from the data.

    :func:`sixdof_id.noise.estimate_noise` (third differences, Δ³/√20) and the same robust
    estimate from fifth differences (Δ⁵/√252): both are unbiased for white noise, but a
    smooth signal sampled at rate 1/h adds ≈ (2πfh)³ of itself to the first and
    (2πfh)⁵ to the second, so the smaller of the two is taken.  On noise-free simulated
    data (1 kHz) Δ³ alone reads 2e-6 of the RMS, the minimum 1e-9; on noisy data the two
    agree within a few %.
    """
    from .noise import estimate_noise

    s3 = estimate_noise(samples)
    out = {}
    for g in GROUPS:
        a = np.asarray(getattr(samples, g), dtype=float)
        if g == "quaternion":
            a = make_sign_continuous(a)
        out[g] = np.minimum(s3[g], _sigma_of_difference(a, 5, _DIFF5_GAIN))
    return out


def _relative_noise(sigma: dict, samples) -> dict[str, float]:
    """Group → its largest σ over the group's largest channel RMS."""
    from .noise import channel_rms

    rms = channel_rms(samples)
    return {g: float(np.max(sigma[g])) / max(float(np.max(rms[g])), 1e-300) for g in GROUPS}


def _perturbed(samples, sigma: dict, seed: int):
    """A copy of ``samples`` plus independent Gaussian noise of the per-channel ``sigma``;
    the quaternions keep their norms (noise on Λ is a rotation error)."""
    rng = np.random.default_rng(seed)
    s = samples.take(np.arange(samples.n_samples))
    for g in GROUPS:
        a = np.asarray(getattr(s, g), dtype=float)
        b = a + rng.standard_normal(a.shape) * np.asarray(sigma[g], float)[None]
        if g == "quaternion":
            nb = np.linalg.norm(b, axis=-1, keepdims=True)
            b = b / np.where(nb > 0, nb, 1.0) * np.linalg.norm(a, axis=-1, keepdims=True)
        setattr(s, g, b)
    return s


#: candidate steps (samples) of the rate checks' central differences on noisy data
_FD_STEPS = (1, 2, 3, 4, 6, 8, 12, 16)


def _fd_step(samples) -> int:
    """The step of the rate checks' central differences with the smallest error bound.

    On noisy data the bound of ω_q (and of Dω) is dominated by the differenced noise,
    ∝ σ/(k·h), against a truncation error ∝ (k·h)²: the step k with the smallest median
    bound over the record (largest over the bodies) is taken, among those that leave ≥ 5
    evaluated samples.
    """
    t = np.asarray(samples.time, dtype=float)
    n = len(t)
    L = np.asarray(samples.quaternion, dtype=float)
    L = L / np.linalg.norm(L, axis=-1, keepdims=True)
    omega = np.asarray(samples.omega, dtype=float)
    best, best_k = math.inf, 1
    for k in _FD_STEPS:
        if n < 4 * k + MIN_FD_SAMPLES:
            break
        _, f1, _ = _omega_from_quaternion(L, t, k)
        _, f2 = _rate_floor(omega, t, k)
        w = np.maximum(_norm(omega), 1e-300)
        score = max(
            float(np.max(np.nanmedian(f1 / w, axis=0))), float(np.max(np.nanmedian(f2, axis=0)))
        )
        if score < best:
            best, best_k = score, k
    return best_k


def noise_floors(
    robot, samples, form: str = "dot", sigma: dict | None = None, seed: int = NOISE_SEED
) -> dict[str, np.ndarray]:
    """Noise floor of every check per group, check name → (n_groups,), by a parametric
    bootstrap.

    An independent draw of the data's own per-channel noise σ (``sigma``, default
    :func:`data_noise`; seeded, so deterministic) is added to the samples, the residuals of
    every check are computed again (with no tolerance, so no hypothesis is tested), and a
    group's floor is NOISE_FLOOR_K × max over the samples of |r(perturbed) − r(original)|.
    For noise small against the signal the change is linear in the noise, so it is
    distributed like the noise's own contribution to the residuals; its maximum over the
    record is already an extreme value (≈ 3.5σ of the residual's noise for 10³ samples).
    The factor k = 3 covers a different maximum of the actual realization (the scatter of
    the maximum of 500–2000 samples is ~10 %), the norms in the residuals (|x + e| − |x|
    underestimates |e| where the residual is mostly noise: observed ratios up to 1.5 on
    the simulated robot), and σ estimated to within a few %, leaving a margin ≥ 2; planted
    faults (units, frames, swapped columns, lengths off by 10 %) stay 1.5–50× above it at
    1 % noise.
    """
    if sigma is None:
        sigma = data_noise(samples)
    unl = Tolerances.unlimited()
    unl.fd_step = _fd_step(samples)
    r0 = _run_checks(robot, samples, form, unl)
    r1 = _run_checks(robot, _perturbed(samples, sigma, seed), form, unl)
    out = {}
    for c0, c1 in zip(r0.checks, r1.checks, strict=True):
        d = np.abs(np.asarray(c1.residual, float) - np.asarray(c0.residual, float))
        d = np.where(np.isfinite(d), d, 0.0)
        out[c0.name] = NOISE_FLOOR_K * (d.max(axis=0) if d.size else np.zeros(len(c0.groups)))
    return out


def check_data(robot, samples, form: str = "dot", noise: str = "auto") -> CheckReport:
    """Check measured ``samples`` against ``robot``'s model, without its parameters.

    Parameters
    ----------
    robot : :class:`~sixdof_id.model.Robot`; the hinge geometry and gravity are used (the
        configured masses only for an informational unit remark).
    samples : :class:`~sixdof_id.samples.Samples`, SI units, world components; arrays
        shaped (n_samples, n_bodies, …) in ``robot.bodies`` order.
    form : rotation-constraint form of Φ ('dot' or 'paper', SPEC §4).
    noise : 'auto' (default): estimate the channel noise from the data (:func:`data_noise`);
        where some group's σ exceeds NOISE_DETECT_REL of its RMS, every check's tolerance
        per group becomes max(base, noise floor) with the floors of :func:`noise_floors`.
        'none': the base tolerances only (noise-free data).

    Returns
    -------
    CheckReport whose ``ok`` is True when every check that could be made passed.

    Raises ValueError where the samples' bodies are not the robot's.
    """
    if noise not in ("auto", "none"):
        raise ValueError(f"noise must be 'auto' or 'none', got {noise!r}")
    if list(samples.body_names) != robot.body_names:
        raise ValueError(
            f"Expected samples of bodies {robot.body_names}, got {list(samples.body_names)}"
        )
    tol = Tolerances()
    sigma: dict = {}
    extra_notes = []
    mode = "none"
    if noise == "auto" and samples.n_samples >= 8:
        sigma = data_noise(samples)
        level = _relative_noise(sigma, samples)
        if max(level.values()) > NOISE_DETECT_REL:
            mode = "auto"
            tol.fd_step = _fd_step(samples)
            tol.floors = noise_floors(robot, samples, form, sigma)
            extra_notes.append(
                "noise estimated from the data (σ/RMS, largest channel of each group): "
                + ", ".join(f"{g} {v:.2g}" for g, v in level.items())
                + f"; tolerances calibrated to it by a seeded parametric bootstrap (noise "
                f"floor = {NOISE_FLOOR_K:g} × the largest change of each residual under an "
                "independent draw of that noise)"
                + (f"; rates differenced over ±{tol.fd_step} samples" if tol.fd_step > 1 else "")
            )
        else:
            mode = "clean"
    rep = _run_checks(robot, samples, form, tol)
    rep.noise, rep.noise_sigma = mode, sigma
    rep.notes += extra_notes
    return rep


def _run_checks(robot, samples, form: str, tol: Tolerances) -> CheckReport:
    """The nine checks of :func:`check_data` with the tolerances ``tol``."""
    from .multipliers import data_check

    t = np.asarray(samples.time, dtype=float)
    names = robot.body_names
    idx = {b: i for i, b in enumerate(names)}
    notes = list(samples.notes)

    qn, L = _check_quaternion_norm(samples, tol)
    if len(t) > 1:
        flips = np.sum(np.sum(L[1:] * L[:-1], axis=-1) < 0, axis=0)
        for b, k in enumerate(flips):
            if k:
                notes.append(
                    f"{names[b]}: {int(k)} quaternion sign flip(s), legal (Λ and −Λ are the "
                    "same rotation); made continuous before differencing"
                )

    om, w_q, A = _check_omega(samples, L, t, tol)
    expl = om.info["explained"]
    omega = np.asarray(samples.omega, float)
    fine = np.array([b not in om.failing or expl.get(b) in _OMEGA_FINE for b in names])
    w_ref = np.where(fine[None, :, None], omega, w_q)
    od = _check_omegadot(samples, w_ref, A, t, tol)
    if om.failing and od.passed:
        om.remarks.append(
            "the angular accelerations agree with the rate of the quaternions: only the "
            "angular velocity columns are affected"
        )

    bad_q = {idx[b] for b in qn.failing} | {
        idx[b] for b, e in expl.items() if e in ("qconj", "qorder")
    }
    bad_kin = bad_q | {idx[b] for b in om.failing} | {idx[b] for b in od.failing}

    ax = _check_hinge_axes(robot, A, tol)
    _diagnose_axes(
        robot, ax, bad_q, {idx[b] for b in om.failing if expl.get(b) not in _OMEGA_FINE}, A, omega
    )

    state = body_state(L, omega, np.asarray(samples.omegadot, float), samples.acc)
    dc = data_check(robot, state, form)
    rows, _ = _hinge_rows(robot, state, form)
    dchk = CheckResult(
        "data_check",
        "Φ_q·q̈ = ζ, the bottom rows of Eq. (66), as `solve` reports it",
        "‖Φ_q·q̈ − ζ‖ / (‖Φ_q‖·‖q̈‖ + ‖ζ‖)",
        tol.of("data_check"),
        ["all"],
        dc.rel_residual[:, None],
        bool(np.all(dc.rel_residual <= tol.of("data_check"))),
        info={"abs_residual": dc.abs_residual, "rows": rows},
    )
    if dchk.passed is False:
        from .constraints import row_names

        worst = np.argsort(-np.max(np.abs(rows), axis=0))[:4]
        rn = row_names(robot)
        dchk.failing = ["all"]
        dchk.consequences.append(
            "the data do not fit the model; the largest rows are "
            + ", ".join(f"{rn[r]} ({np.max(np.abs(rows[:, r])):.3g})" for r in worst)
            + "; the per-hinge checks below locate the cause"
        )

    hp, hr = _check_hinges(robot, state, form, bad_kin, samples, set(ax.failing), tol)
    hinge_bodies = {
        b
        for jt in robot.joints
        if jt.name in hp.failing
        for b in (jt.parent_index, jt.child_index)
        if b >= 0
    }
    acc_bad = {idx[b] for b in hp.info.get("acc_bad_names", [])}
    fb = _check_force(robot, samples, A, bad_kin | acc_bad, hp.info.get("length_unit"), tol)
    mb = _check_moment(
        robot,
        samples,
        A,
        state.omega_b,
        state.omegadot_b,
        bad_kin | hinge_bodies | {idx[b] for b in fb.failing},
        tol,
    )
    notes += fb.remarks

    checks = [qn, om, od, ax, dchk, hp, hr, fb, mb]
    for c in checks:
        c.base_tolerance = tol.base(c.name)
        f = tol.floors.get(c.name)
        if f is not None:
            c.noise_floor = {g: float(f[k]) for k, g in enumerate(c.groups)}
    if dchk.passed is False and all(c.passed is not False for c in checks if c is not dchk):
        # only the (stricter, globally normalized) data check fails: locate the hinges that
        # dominate it and test the geometry hypotheses on them
        top = hp.group_max
        worst = max(top.values())
        dominant = [j for j, jt in enumerate(robot.joints) if top[jt.name] >= 0.1 * worst]
        K = _kin_K(samples.omega, samples.omegadot)
        diag, _, _ = _diagnose_hinge_points(
            robot,
            dominant,
            set(),
            state.A,
            K,
            np.asarray(samples.acc, float),
            tol=worst,
            floor=[tol.floor("hinge_points", j) for j in range(len(robot.joints))],
            acc_tol=max(tol.rate, tol.of("hinge_points")),
        )
        dchk.diagnoses = [
            d.replace(" fail;", " dominate the residual;").replace(
                " fails;", " dominates the residual;"
            )
            for d in diag
            if "no single body" not in d
        ]
    diagnoses: list[str] = []
    for c in checks:
        diagnoses += [d for d in c.diagnoses if d not in diagnoses]
    if not diagnoses:  # only consequences (should not happen): show them
        for c in checks:
            diagnoses += [d for d in c.consequences if d not in diagnoses]
    return CheckReport(
        ok=all(c.passed is not False for c in checks),
        checks=checks,
        diagnoses=diagnoses,
        time=t,
        body_names=list(names),
        hinge_names=[j.name for j in robot.joints],
        robot_name=robot.name,
        source=samples.source,
        form=form,
        notes=notes,
    )


# ---------------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------------
def render_check(rep: CheckReport, *, width: int = 100) -> str:
    """Plain text: one line per check (PASS/FAIL/SKIP, max residual, tolerance) with its
    failing groups, diagnoses and consequences, then the root causes, the notes and what
    each residual and tolerance is."""
    import textwrap

    def wrap(text, first, rest):
        return textwrap.wrap(text, width, initial_indent=first, subsequent_indent=rest)

    span = f", {rep.time[0]:g} to {rep.time[-1]:g} s" if len(rep.time) else ""
    lines = [
        f"sixdof-id check: {rep.source} against {rep.robot_name}",
        f"{len(rep.time)} samples{span}; constraint form {rep.form!r}",
        "",
        f"{'':4}  {'check':<15}  {'max':>9}  {'tol':>7}  compares",
    ]
    for c in rep.checks:
        status = "SKIP" if c.passed is None else ("PASS" if c.passed else "FAIL")
        lines.append(
            f"{status}  {c.name:<15}  {_fmt(c.max_residual):>9}  {c.tolerance:>7.0e}  {c.title}"
        )
        if c.skipped:
            lines.append(f"      skipped: {c.skipped}")
        if c.raised:
            lines += wrap(
                f"tolerance raised from {c.base_tolerance:.0e} to the noise floor estimated "
                "from the data: " + ", ".join(f"{g} {v:.2g}" for g, v in c.raised.items()),
                "      ",
                "        ",
            )
        if c.failing and c.groups != ["all"]:
            gm = c.group_max
            lines += wrap(
                "failing: " + ", ".join(f"{g} ({_fmt(gm[g])})" for g in c.failing),
                "      ",
                "        ",
            )
        for d in c.diagnoses:
            lines += wrap(d, "      - ", "        ")
        for d in c.consequences:
            lines += wrap(d, "      · ", "        ")
        for d in c.remarks:
            lines += wrap(d, "      note: ", "        ")
    lines.append("")
    if rep.ok:
        lines.append("Result: OK, the data fit the model.")
    else:
        lines.append(f"Result: FAIL, {len(rep.failed)} of {len(rep.checks)} checks failed.")
        if rep.diagnoses:
            lines.append("Diagnosis (root causes, most basic first; '·' lines above follow):")
            for k, d in enumerate(rep.diagnoses, 1):
                lines += wrap(d, f"  {k}. ", "     ")
    if rep.notes:
        lines += ["", "Notes:"]
        for note in rep.notes:
            lines += wrap(note, "  - ", "    ")
    lines += ["", "Residuals and tolerances:"]
    for c in rep.checks:
        lines += wrap(f"{c.name}: {c.measure}; tolerance {c.tolerance_reason}", "  ", "    ")
    return "\n".join(lines) + "\n"
