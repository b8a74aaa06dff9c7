"""System identification: the surge, sway and yaw coefficients of a boat from a recorded run.

What is fitted (:data:`FIT_NAMES`): linear and quadratic damping x_u, x_uu,
y_v, y_vv, n_r, n_rr [N s/m, N s²/m², N m s/rad, N m s²/rad²], added mass
x_dot_u, y_dot_v [kg], n_dot_r [kg m²] (positive magnitudes, as in the
sidecar) and a thrust scale per direction, thrust_forward and thrust_reverse
[-] (the factor on every thruster's forward / reverse thrust curve, limits
included: :meth:`usv_mujoco.description.params.ThrustMapping.scaled`, as the scenario's
``vessel.scale``). Mass, inertia, CoM and thruster geometry come
from the description; the model is the 3-DOF one
(:class:`usv_mujoco.analysis.fossen3dof.Fossen3DOF`, exact form: its pose is
base_link's, as the log's), the same equations the comparison harness holds
to the 3D physics.

Input (:mod:`usv_mujoco.analysis.recording`, :func:`read_track`): time, position
(x, y in ENU or latitude/longitude), heading and the thruster commands (and
engine angles), from a CSV (our ``log.csv`` as it is, others through a
column mapping), our ``sensors.csv`` or a ROS bag; sorted, split at gaps and
resampled to a uniform grid there. Velocities are not needed (and not used:
they are estimated from the positions). A command timed 0.1 s off costs
0.1 % of path in prediction and 10 % in the fit. A
Savitzky–Golay filter (quadratic, ``smoothing`` seconds wide) gives
velocities and accelerations in body axes; the half-window at each end of a
piece, where the filter extrapolates, starts no window and no prediction.

Identifiability: scaling the thrust, the damping and the total inertia (mass
+ added mass) by one common factor leaves the track unchanged, so a fit of
thrust scales, damping and added masses together has a direction no run
resolves. Before and after the equation-error fit, the Jacobian's columns
scaled to unit length are decomposed (:func:`unresolved_direction`): a
smallest singular value below :data:`MIN_SINGULAR_RATIO` of the largest
refuses the fit in words (:func:`unidentifiable_message`: the direction, and
which scale to fix: the thrust curve, from a bollard test, or the inertia).
On the sysid run that ratio is 2e-8 for all eleven and 0.05-0.07 for the
damping alone, with the thrust or with the added masses.

Method:

1. **Equation error** (the start): the model's accelerations
   (:meth:`Fossen3DOF.derivatives`) are fitted to the filtered ones at
   every sample; no integration, so it is fast and needs no start itself.
2. **Output error**: the model is simulated on the recorded commands over
   windows of ``window`` seconds (multiple shooting: each window's start
   pose and velocity are fitted with the coefficients, from the filtered
   ones, since a filtered velocity is biased in a zig-zag and noisy
   everywhere), and the position and heading errors, weighted by their
   noise (``position_noise`` [m], ``heading_noise`` [rad]), are minimised with
   ``scipy.optimize.least_squares`` within bounds that keep every
   coefficient physical (≥ 0; thrust scales in [0.2, 5]).
3. **Uncertainty**: the covariance s² τ (JᵀJ)⁻¹ at the solution, with s²
   the residual variance and τ the residuals' integrated autocorrelation
   time (errors along a track are correlated, not independent samples), plus
   :data:`MODEL_ERROR` of each value in quadrature (the 3-DOF model's own
   error against the 3D physics), carried along the profile trace to the
   coefficients correlated with it (:func:`uncertainty`); 95 % intervals
   ±1.96 σ within the bounds, each with the method that gave it, and the
   correlation between parameters (pairs beyond :data:`MAX_CORRELATION`
   are reported: the run cannot tell them apart). A parameter whose σ exceeds 25 % of its value (or 0.25 of its
   scale when the value is near 0) is reported as not excited by the run.

Validation (:func:`validate`): a second log is predicted from its first
pose by one open-loop simulation, on the grid of its own sampling
(:func:`read_at_own_sampling`: a closed-loop log's commands change at the
controller's rate, and holding them over a coarser grid is an error of the
prediction, not of the model); the error is the largest position
difference as a percentage of that log's path length (the comparison
harness's measure).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from usv_mujoco.analysis.recording import Track, parse_columns, read_track
from usv_mujoco.errors import UsvError

__all__ = ["FIT_GROUPS", "FIT_NAMES", "Fit", "Track", "fit_names", "fit_track", "own_step", "parse_columns",
           "read_at_own_sampling", "read_track", "validate"]  # fmt: skip

#: every coefficient identify can fit, in this order
FIT_NAMES = ("x_u", "x_uu", "y_v", "y_vv", "n_r", "n_rr", "x_dot_u", "y_dot_v", "n_dot_r", "thrust_forward",
             "thrust_reverse")  # fmt: skip
THRUST_FACTORS = ("thrust_forward", "thrust_reverse")
#: the groups --fit also takes by name
FIT_GROUPS = {"damping": FIT_NAMES[:6], "added_mass": FIT_NAMES[6:9], "thrust": THRUST_FACTORS}
#: fitted unless --fit says otherwise: the damping (the thrust curve and added mass stay the description's:
#: thrust, damping and inertia share one unidentifiable scale, see the module docstring)
DEFAULT_FIT = ("x_u", "x_uu", "y_v", "y_vv", "n_r", "n_rr")
UNITS = {"x_u": "N s/m", "x_uu": "N s^2/m^2", "y_v": "N s/m", "y_vv": "N s^2/m^2", "n_r": "N m s/rad",
         "n_rr": "N m s^2/rad^2", "x_dot_u": "kg", "y_dot_v": "kg", "n_dot_r": "kg m^2", "thrust_forward": "-",
         "thrust_reverse": "-"}  # fmt: skip
#: the spread assumed for the filtered accelerations in the equation error: u̇, v̇ [m/s²], ṙ [rad/s²]
ACCEL_NOISE = (0.05, 0.05, 0.01)
#: relative standard deviation added to every estimate for the 3-DOF model's own error: fitted to noise-free
#: logs of the 3D physics, the coefficients land within 0.1-1.6 % of the truth (tests/test_identify.py)
MODEL_ERROR = 0.015
#: estimates correlated beyond this are reported as not told apart
MAX_CORRELATION = 0.95
#: a fit is refused when a combination of its coefficients moves the residuals less than this fraction of the
#: best-resolved one (:func:`unresolved_direction`)
MIN_SINGULAR_RATIO = 1e-3
#: a thrust scale stays in this interval
THRUST_BOUNDS = (0.2, 5.0)
#: reported as "not excited" above this relative standard deviation
MAX_RELATIVE_SIGMA = 0.25


def _filtered(piece: dict[str, np.ndarray], dt: float, smoothing: float) -> dict[str, np.ndarray]:
    """Savitzky–Golay pose, body velocities (u, v, r) and their time derivatives of one piece."""
    from scipy.signal import savgol_filter

    n = len(piece["t"])
    window = max(5, int(round(smoothing / dt)) | 1)
    window = min(window, n if n % 2 else n - 1)
    order = min(2, window - 1)
    f = {k: savgol_filter(piece[k], window, order, mode="interp") for k in ("x", "y", "yaw")}
    d = {k: savgol_filter(piece[k], window, order, deriv=1, delta=dt, mode="interp") for k in ("x", "y", "yaw")}
    a = {k: savgol_filter(piece[k], window, order, deriv=2, delta=dt, mode="interp") for k in ("x", "y", "yaw")}
    c, s = np.cos(f["yaw"]), np.sin(f["yaw"])
    u, v, r = c * d["x"] + s * d["y"], -s * d["x"] + c * d["y"], d["yaw"]
    # d/dt of R(ψ)ᵀ ṗ: u̇ = c ẍ + s ÿ + r v, v̇ = −s ẍ + c ÿ − r u
    du, dv = c * a["x"] + s * a["y"] + r * v, -s * a["x"] + c * a["y"] - r * u
    return {**f, "u": u, "v": v, "r": r, "du": du, "dv": dv, "dr": a["yaw"]}


@dataclass
class Fit:
    """The result of :func:`fit_track`.

    Attributes:
        names: fitted names; values, sigma: their values and standard deviations (units of FIT_NAMES).
        start: the equation-error values; nominal: the description's.
        correlation: (p, p) correlation of the estimates; not_excited: names the run does not pin down;
        correlated: pairs whose estimates are correlated beyond MAX_CORRELATION (one cannot be told from
            the other in this run: fix one of them, or excite them apart).
        rms_position [m]: the fitted model's open-loop prediction of the log against it;
        percent_of_path: its largest position error as a percentage of the path; params: the fitted
        VesselParams; runs: the predictions (for the plot); method: "equation error" or "output error";
        intervals: each name's 95 % interval, within its bounds; interval_methods: how each was made
        (:func:`uncertainty`); warnings: what looks wrong in the result, and its likely cause
        (:func:`collapse_warnings`).
    """

    names: tuple[str, ...]
    values: dict[str, float]
    sigma: dict[str, float]
    start: dict[str, float]
    nominal: dict[str, float]
    correlation: np.ndarray
    not_excited: list[str]
    correlated: list[list]
    rms_position: float
    percent_of_path: float | None
    params: Any
    runs: list[dict[str, np.ndarray]] = field(default_factory=list)
    method: str = "equation error"
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)
    interval_methods: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """identified.json's content."""
        return {
            "method": self.method,
            "fitted": {
                n: {
                    "value": self.values[n],
                    "sigma": self.sigma[n],
                    "ci95": list(
                        self.intervals.get(
                            n, (self.values[n] - 1.96 * self.sigma[n], self.values[n] + 1.96 * self.sigma[n])
                        )
                    ),
                    "ci95_method": self.interval_methods.get(n, "linear"),
                    "description": self.nominal[n],
                    "unit": UNITS[n],
                }
                for n in self.names
            },  # fmt: skip
            "correlation": {"names": list(self.names), "matrix": np.round(self.correlation, 4).tolist()},
            "not_excited": self.not_excited,
            "warnings": self.warnings,
            "correlated": self.correlated,
            "prediction": {
                "rms_position_m": self.rms_position,
                "max_position_error_percent_of_path": self.percent_of_path,
            },  # fmt: skip
        }


def fit_names(spec: str | None) -> tuple[str, ...]:
    """The coefficients a ``--fit`` value names: comma-separated names of :data:`FIT_NAMES` and groups of
    :data:`FIT_GROUPS` (``damping``, ``added_mass``, ``thrust``), or ``all``; None: :data:`DEFAULT_FIT`.
    Unknown or repeated names are one error."""
    if spec is None:
        return DEFAULT_FIT
    words = [w.strip() for w in spec.split(",") if w.strip()]
    names = [n for w in words for n in (FIT_NAMES if w == "all" else FIT_GROUPS.get(w, (w,)))]
    unknown = [n for n in names if n not in FIT_NAMES]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if unknown or repeated or not names:
        what = (
            f"unknown {', '.join(unknown)}"
            if unknown
            else f"repeated {', '.join(repeated)}"
            if repeated
            else "no names"
        )
        raise UsvError(f"--fit {spec!r}: {what}; choose from {', '.join(FIT_NAMES)}, the groups "
                       f"{', '.join(FIT_GROUPS)} or all")  # fmt: skip
    return tuple(names)


def params_with(params, values: Mapping[str, float]):
    """``params`` (VesselParams) with hydrodynamic coefficients set and thrust curves scaled by ``values``."""
    from usv_mujoco.runs.scenario import VesselSpec

    hydro = {k: float(v) for k, v in values.items() if k not in THRUST_FACTORS}
    scaled = VesselSpec(scale=tuple((k, float(values[k])) for k in THRUST_FACTORS if k in values)).scaled(params)
    return replace(scaled, hydrodynamics=replace(scaled.hydrodynamics, **hydro))


def nominal_values(params) -> dict[str, float]:
    """The description's value of every :data:`FIT_NAMES` entry (thrust scales: 1)."""
    h = params.hydrodynamics
    return {n: (1.0 if n in THRUST_FACTORS else float(getattr(h, n))) for n in FIT_NAMES}


class _Model:
    """A 3-DOF model factory for candidate values (mass, inertia and CoM fixed)."""

    def __init__(self, vessel) -> None:
        self.vessel = vessel
        self.params = vessel.params
        self.iz = float(vessel.inertia_com[2][2])

    def build(self, values: Mapping[str, float]):
        """The model with ``values`` (names of FIT_NAMES) replacing the description's."""
        return self.of(params_with(self.params, values))

    def of(self, params):
        """The model of ``params`` (VesselParams) on this vessel's mass, inertia and CoM; pose of base_link."""
        from usv_mujoco.analysis.fossen3dof import Fossen3DOF

        return Fossen3DOF(params, self.vessel.mass, self.iz, self.vessel.com, form="exact", thrust_lag=False)


def _bounds(names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([THRUST_BOUNDS[0] if n in THRUST_FACTORS else 0.0 for n in names])
    hi = np.array([THRUST_BOUNDS[1] if n in THRUST_FACTORS else np.inf for n in names])
    return lo, hi


def _scales(names: Sequence[str], nominal: Mapping[str, float], mass: float, iz: float) -> np.ndarray:
    """A typical size of each parameter (for the optimiser and the 'not excited' test)."""
    typical = {"x_dot_u": 0.1 * mass, "y_dot_v": 0.1 * mass, "n_dot_r": 0.1 * iz, "x_u": 20.0, "x_uu": 20.0,
               "y_v": 20.0, "y_vv": 20.0, "n_r": 50.0, "n_rr": 50.0}  # fmt: skip
    return np.array([max(abs(nominal[n]), typical.get(n, 1.0)) for n in names])


def fit_track(track: Track, vessel, names: Sequence[str] = DEFAULT_FIT, smoothing: float = 2.0,
              refine: bool = True, window: float = 30.0, position_noise: float = 0.2,
              heading_noise: float = math.radians(0.5), progress=None) -> Fit:  # fmt: skip
    """Fit ``names`` to ``track`` for ``vessel`` (a :class:`~usv_mujoco.description.model.VesselModel`): module
    docstring."""
    names = fit_names(",".join(names))  # unknown, repeated or no names: one error (groups are expanded)
    if any(t.mapping.kind == "newtons" for t in vessel.params.thrusters) and set(names) & set(THRUST_FACTORS):
        raise UsvError("thrust scales cannot be fitted for thrusters commanded in newtons; leave out "
                       "thrust_forward and thrust_reverse (--fit)")  # fmt: skip
    model_names = [t.name for t in vessel.params.thrusters]
    if list(track.thrusters) != model_names:
        raise UsvError(f"the log's thrusters {list(track.thrusters)} are not the model's {model_names}")
    model = _Model(vessel)
    nominal = nominal_values(vessel.params)
    scale = _scales(names, nominal, vessel.mass, model.iz)
    lo, hi = _bounds(names)
    filtered = [_filtered(p, track.dt, smoothing) for p in track.pieces]
    edge = max(1, int(round(0.5 * smoothing / track.dt)))
    samples = [(p, f, k) for p, f in zip(track.pieces, filtered) for k in range(edge, len(p["t"]) - edge)]
    if len(samples) < 3 * len(names):
        raise UsvError(f"{track.source}: {len(samples)} usable samples are too few to fit {len(names)} coefficients")

    def values_of(theta: np.ndarray) -> dict[str, float]:
        return {**nominal, **dict(zip(names, (float(v) for v in theta)))}

    result = _equation_error(model, samples, names, values_of, nominal, lo, hi, scale)
    if progress:
        progress(f"equation error: {result.nfev} evaluations")
    start = values_of(result.x)
    theta, res, jac = result.x, result.fun, result.jac
    series = list(res.reshape(-1, 3).T)
    if refine:
        theta, res, jac, series = _output_error(track, filtered, model, names, values_of, result.x, lo, hi, scale,
                                                window, smoothing, position_noise, heading_noise)  # fmt: skip
        if progress:
            progress("output error done")
    cov = _covariance(res, jac, len(theta), series)[: len(names), : len(names)]
    theta = theta[: len(names)]
    sigma, corr, intervals, methods = uncertainty(cov, theta, names, (lo, hi))
    values = values_of(theta)
    not_excited = [n for n, v, s, sc in zip(names, theta, sigma, scale)
                   if s > MAX_RELATIVE_SIGMA * max(abs(v), 0.1 * sc)]  # fmt: skip
    correlated = [[names[i], names[j], round(float(corr[i, j]), 3)] for i in range(len(names))
                  for j in range(i + 1, len(names)) if abs(corr[i, j]) > MAX_CORRELATION]  # fmt: skip
    warnings = collapse_warnings(names, values, scale, nominal)
    params = params_with(vessel.params, values)
    pred = validate(track, vessel, params, smoothing)
    return Fit(names, {n: values[n] for n in names}, dict(zip(names, (float(s) for s in sigma))),
               {n: start[n] for n in names}, {n: nominal[n] for n in names}, corr, not_excited, correlated,
               pred["rms_position_error_m"], pred["max_position_error_percent_of_path"], params, pred["runs"],
               "output error" if refine else "equation error", intervals, methods, warnings)  # fmt: skip


#: the added mass of each damping coefficient's axis
AXIS_ADDED_MASS = {"x": "x_dot_u", "y": "y_dot_v", "n": "n_dot_r"}


def collapse_warnings(names: Sequence[str], values: Mapping[str, float], scale: np.ndarray,
                      nominal: Mapping[str, float]) -> list[str]:  # fmt: skip
    """A sentence for each fitted damping coefficient that landed on its bound, 0, with the added mass of its
    axis kept at the description's: too large an inertia makes the boat accelerate too slowly, and the fit
    takes damping away to make up for it (x_u collapses to 0 from the sysid surge steps with x_dot_u 400 kg
    instead of 0), so the likely cause is named."""
    out = []
    for n, sc in zip(names, scale):
        added = AXIS_ADDED_MASS.get(n[0], "") if n in FIT_GROUPS["damping"] else ""
        if added and values[n] <= 1e-6 * sc and added not in names:
            out.append(f"{n} collapsed to 0 (its bound): most likely the added mass {added} = "
                       f"{nominal[added]:g} {UNITS[added]} kept from the description is wrong (or the thrust "
                       f"curve); fit it too (--fit damping,added_mass) or check it")  # fmt: skip
    return out


def uncertainty(cov: np.ndarray, theta: np.ndarray, names: Sequence[str], bounds) -> tuple:
    """(sigma, the correlation of the noise, the 95 % interval of each name within ``bounds`` (lower, upper
    arrays), the method that gave each) of estimates ``theta`` of ``names`` whose noise covariance is ``cov``:
    the module docstring's step 3.

    The model's own error (:data:`MODEL_ERROR` of each value) is carried along the fit's profile trace: were
    coefficient j off by δ_j, the fit would move coefficient i by β_ij δ_j, β_ij = C_ij / C_jj (the linearised
    profile: j fixed, the others refitted). For a pair the run barely tells apart (n_r and n_rr in steady
    turns), a 1.5 % error on one is a large error on the other; counting only each coefficient's own 1.5 %
    gave intervals that excluded the truth (n_rr 6.6 ± 2.5 on the model's own noise-free turn, truth 0).
    """
    spread = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.nan_to_num(cov / np.outer(spread, spread))  # what this run tells apart (noise only)
        trace = np.nan_to_num(cov / np.diag(cov)[None, :])  # β_ij: column j, the slope of the others on j
    np.fill_diagonal(trace, 1.0)
    sigma = np.sqrt(spread**2 + (trace * (MODEL_ERROR * np.abs(theta))[None, :]) ** 2 @ np.ones(len(names)))
    methods = {}
    for i, n in enumerate(names):
        partners = [names[j] for j in range(len(names)) if j != i and abs(corr[i, j]) > MAX_CORRELATION]
        methods[n] = ("linear, model error along the profile trace of " + ", ".join(partners) if partners
                      else "linear")  # fmt: skip
    intervals = {}
    for n, v, e, a, b in zip(names, theta, sigma, *bounds):
        intervals[n] = (max(a, v - 1.96 * e), min(b, v + 1.96 * e))
        cut = [f"{x:g}" for x, end in zip((a, b), intervals[n]) if end == x]
        if cut:
            methods[n] += f", cut at the bound {' and '.join(cut)}"
    return sigma, corr, intervals, methods


def _equation_error(model, samples, names, values_of, nominal, lo, hi, scale):
    """The equation-error fit (``least_squares``'s result): the model's accelerations against the filtered
    ones at every sample of ``samples`` (piece, filtered signals, index). Refused first (:func:`check_resolved`)
    when the Jacobian at the start already has a direction the run cannot resolve (a structural one, as the
    common scale of thrust, damping and inertia), and again at the solution."""
    from scipy.optimize import least_squares

    def accel_residuals(theta: np.ndarray) -> np.ndarray:
        m = model.build(values_of(theta))
        out = np.empty((len(samples), 3))
        for i, (p, f, k) in enumerate(samples):
            state = np.array([f["x"][k], f["y"][k], f["yaw"][k], f["u"][k], f["v"][k], f["r"][k]])
            d = m.derivatives(p["t"][k], state, list(p["commands"][k]), list(p["angles"][k]))
            out[i] = ((d[3] - f["du"][k]) / ACCEL_NOISE[0], (d[4] - f["dv"][k]) / ACCEL_NOISE[1],
                      (d[5] - f["dr"][k]) / ACCEL_NOISE[2])  # fmt: skip
        return out.reshape(-1)

    theta0 = np.clip(np.array([nominal[n] for n in names], float), lo, hi)
    theta0 = np.where(theta0 == 0.0, 0.05 * scale, theta0)  # a zero start has no gradient to follow
    base, steps = accel_residuals(theta0), 1e-4 * scale * np.where(theta0 + 1e-4 * scale > hi, -1.0, 1.0)
    check_resolved(np.column_stack([(accel_residuals(theta0 + h * e) - base) / h
                                    for h, e in zip(steps, np.eye(len(names)))]), names)  # fmt: skip
    result = least_squares(accel_residuals, theta0, bounds=(lo, hi), x_scale=scale, loss="soft_l1", max_nfev=100)
    check_resolved(result.jac, names)
    return result


def check_resolved(jac, names: Sequence[str]) -> float:
    """The smallest singular ratio of ``jac`` (:func:`unresolved_direction`); a fit of ``names`` is refused in
    words (:func:`unidentifiable_message`) below :data:`MIN_SINGULAR_RATIO`."""
    ratio, direction = unresolved_direction(jac, names)
    if ratio < MIN_SINGULAR_RATIO:
        raise UsvError(unidentifiable_message(names, ratio, direction))
    return ratio


def unresolved_direction(jac, names: Sequence[str]) -> tuple[float, dict[str, float]]:
    """The direction of the coefficients the residuals are least sensitive to: (the smallest singular value of
    the Jacobian with its columns scaled to unit length, as a fraction of the largest; the right singular
    vector, each name's share of it, signed, the largest 1). Scaling the columns makes the ratio independent of
    the coefficients' units: it is 0 for a combination that leaves every residual unchanged."""
    jac = jac.toarray() if hasattr(jac, "toarray") else np.asarray(jac)
    jac = jac[:, : len(names)]
    norms = np.linalg.norm(jac, axis=0)
    if not np.all(norms > 0):
        return 0.0, {n: float(k == 0.0) for n, k in zip(names, norms)}  # a coefficient nothing depends on
    _u, s, vt = np.linalg.svd(jac / norms, full_matrices=False)
    v = vt[-1] / vt[-1][np.argmax(np.abs(vt[-1]))]
    return float(s[-1] / s[0]), {n: float(c) for n, c in zip(names, v)}


def unidentifiable_message(names: Sequence[str], ratio: float, direction: Mapping[str, float]) -> str:
    """Why a fit of ``names`` is refused, in words: which combination the run cannot resolve and what fixes it."""
    moving = [n for n, c in sorted(direction.items(), key=lambda kv: -abs(kv[1])) if abs(c) > 0.1]
    shares = ", ".join(f"{n} {direction[n]:+.2f}" for n in moving)
    head = (f"--fit {','.join(names)}: the run cannot resolve one combination of these coefficients (the "
            f"Jacobian's smallest singular value is {ratio:.1e} of its largest; the direction: {shares})")  # fmt: skip
    thrust, inertia = set(moving) & set(THRUST_FACTORS), set(moving) & set(FIT_GROUPS["added_mass"])
    if thrust and inertia:
        return (f"{head}: scaling the thrust, the damping and the total inertia (mass + added mass) by one common "
                f"factor leaves the track unchanged, so their scale is not identifiable. Fix one scale: leave "
                f"the thrust factors out (the thrust curve known, e.g. from a bollard test: --fit "
                f"damping,added_mass) or the added masses out (the inertia known from the mass: --fit "
                f"damping,thrust)")  # fmt: skip
    if len(moving) == 1:
        return f"{head}: the run does not excite {moving[0]}; leave it out of --fit or record a run that does"
    return (
        f"{head}: leave one of {', '.join(moving)} out of --fit (its description value kept), or record a "
        "run that excites them apart"
    )


def _covariance(res: np.ndarray, jac, p: int, series: list[np.ndarray]) -> np.ndarray:
    """s² τ (JᵀJ)⁻¹: s² the residual variance, τ the residuals' integrated autocorrelation time in samples
    (the median over ``series``, the residuals of each channel in time order): errors along a track are
    correlated, so n samples carry about n / τ independent ones."""
    jac = jac.toarray() if hasattr(jac, "toarray") else np.asarray(jac)
    s2 = float(res @ res) / max(1, len(res) - p)
    taus = [_autocorrelation_time(x) for x in series if len(x) > 8 and np.std(x) > 0]
    tau = float(np.median(taus)) if taus else 1.0
    return s2 * tau * np.linalg.pinv(jac.T @ jac)


def _autocorrelation_time(x: np.ndarray) -> float:
    """1 + 2 Σ ρ(k) over the lags before the autocorrelation first drops below 0.05 (at least 1)."""
    x = x - x.mean()
    n = len(x)
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    acf = acf / acf[0]
    tau = 1.0
    for k in range(1, n // 2):
        if acf[k] < 0.05:
            break
        tau += 2.0 * acf[k]
    return max(1.0, tau)


def _output_error(track, filtered, model, names, values_of, theta0, lo, hi, scale, window, smoothing,
                  position_noise, heading_noise):  # fmt: skip
    """Multiple shooting from ``theta0``: (theta with the window starts, residuals, Jacobian, the residual
    series of each window and channel)."""
    from scipy.optimize import least_squares

    plan = shooting_plan(track, filtered, window, smoothing)
    p_count, w_count = len(names), len(plan)
    starts0 = np.array([[f["x"][i], f["y"][i], f["yaw"][i], f["u"][i], f["v"][i], f["r"][i]] for _p, f, i, _b in plan])
    state_scale = np.tile([1.0, 1.0, 0.05, 0.1, 0.1, 0.02], w_count)

    def simulate_windows(z: np.ndarray) -> list[dict[str, np.ndarray]]:
        return shoot(model.build(values_of(z[:p_count])), track, plan, z[p_count:].reshape(w_count, 6))

    def residuals(z: np.ndarray) -> np.ndarray:
        parts = []
        for w in simulate_windows(z):
            parts += [(w["x"] - w["x_meas"]) / position_noise, (w["y"] - w["y_meas"]) / position_noise,
                      (w["yaw"] - w["yaw_meas"]) / heading_noise]  # fmt: skip
        return np.concatenate(parts)

    rows = [3 * (b - a + 1) for _p, _f, a, b in plan]
    sparsity = np.zeros((sum(rows), p_count + 6 * w_count), dtype=bool)
    sparsity[:, :p_count] = True
    row = 0
    for j, n_rows in enumerate(rows):
        sparsity[row : row + n_rows, p_count + 6 * j : p_count + 6 * j + 6] = True
        row += n_rows
    z0 = np.r_[np.clip(theta0, lo, hi), starts0.reshape(-1)]
    bounds = (np.r_[lo, np.full(6 * w_count, -np.inf)], np.r_[hi, np.full(6 * w_count, np.inf)])
    oe = least_squares(residuals, z0, bounds=bounds, x_scale=np.r_[scale, state_scale], jac_sparsity=sparsity,
                       max_nfev=40)  # fmt: skip
    series, row = [], 0
    for n_rows in rows:
        k = n_rows // 3
        series += [oe.fun[row : row + k], oe.fun[row + k : row + 2 * k], oe.fun[row + 2 * k : row + n_rows]]
        row += n_rows
    return oe.x, oe.fun, oe.jac, series


def shooting_plan(track: Track, filtered, window: float, smoothing: float) -> list[tuple]:
    """The multiple-shooting windows: (piece, its filtered signals, first index, last index)."""
    plan = []
    edge = max(1, int(round(0.5 * smoothing / track.dt)))
    for p, f in zip(track.pieces, filtered):
        steps = max(2, int(round(window / track.dt)))
        for a in range(edge, len(p["t"]) - edge - 2, steps):
            b = min(len(p["t"]) - 1, a + steps)
            if b - a >= 2:
                plan.append((p, f, a, b))
    return plan


def shoot(model, track: Track, plan, starts=None) -> list[dict[str, np.ndarray]]:
    """Simulate ``model`` over every window of ``plan`` from ``starts`` (n, 6: x, y, yaw, u, v, r) or the
    filtered state at each window's start."""
    out = []
    for j, (p, f, a, b) in enumerate(plan):
        s0 = starts[j] if starts is not None else (f["x"][a], f["y"][a], f["yaw"][a], f["u"][a], f["v"][a], f["r"][a])
        model.reset(tuple(s0[:3]), tuple(s0[3:6]), time=p["t"][a])
        cmds, angs, t0 = p["commands"], p["angles"], p["t"][a]

        def index(t: float, a=a, b=b, t0=t0) -> int:
            return min(b, a + int(round((t - t0) / track.dt)))

        run = model.simulate(p["t"][b] - t0, track.dt, lambda t, _s, index=index: list(cmds[index(t)]),
                             lambda t, _s, index=index: list(angs[index(t)]))  # fmt: skip
        k = min(len(run.t), b - a + 1)
        out.append({"t": run.t[:k], "x": run.x[:k], "y": run.y[:k], "yaw": run.yaw[:k], "u": run.u[:k],
                    "r": run.r[:k], "x_meas": p["x"][a : a + k], "y_meas": p["y"][a : a + k],
                    "yaw_meas": p["yaw"][a : a + k]})  # fmt: skip
    return out


def own_step(rec) -> float:
    """The sampling step [s] of a recording (:class:`~usv_mujoco.analysis.recording.Recording`): the
    shortest median interval of its position, heading and command series (a closed-loop log's commands change
    at the controller's rate, which a coarser grid would hold over several steps)."""
    steps = []
    for t in (rec.position[0], rec.heading[0], *(c[0] for c in rec.commands.values())):
        dt = np.diff(np.unique(np.asarray(t, float)))
        if len(dt):
            steps.append(float(np.median(dt)))
    if not steps or not min(steps) > 0:
        raise UsvError(f"{rec.source}: fewer than two distinct sample times")
    return min(steps)


def read_at_own_sampling(path, thrusters: Sequence[str], columns: Mapping[str, str] | None = None,
                         sensors: Sequence = ()) -> Track:  # fmt: skip
    """A log (as :func:`read_track`) on the grid of its own sampling step (:func:`own_step`, rounded to the
    microsecond): what :func:`validate` predicts a second log on, commands as they were given."""
    from usv_mujoco.analysis.recording import read_recording, track_of

    rec = read_recording(path, thrusters, columns, sensors)
    return track_of(rec, thrusters, round(own_step(rec), 6))


def validate(track: Track, vessel, params, smoothing: float = 4.0, start_fit: float = 10.0) -> dict[str, Any]:
    """Predict ``track`` open loop with ``params``; the largest position error against the filtered track as a
    percentage of its path.

    The prediction starts half a filter window in, from the state that best fits the first ``start_fit``
    seconds (a noisy log's filtered velocity is not a start to predict a minute from); the error is taken
    against the filtered positions, so the measurement noise itself is not counted as the model's.
    """
    from scipy.optimize import least_squares

    model = _Model(vessel).of(params)
    errors, path, runs = [], 0.0, []
    edge = max(1, int(round(0.5 * smoothing / track.dt)))
    for whole in track.pieces:
        if len(whole["t"]) <= 2 * edge + 2:
            continue
        p = {k: v[edge:] for k, v in whole.items()}
        f = {k: v[edge:] for k, v in _filtered(whole, track.dt, smoothing).items()}
        n = len(p["t"]) - 1
        cmds, angs, t0 = p["commands"], p["angles"], p["t"][0]

        def predict(state: np.ndarray, duration: float):
            model.reset(tuple(state[:3]), tuple(state[3:]), time=t0)
            return model.simulate(duration, track.dt, lambda t, _s: list(cmds[min(n, int(round((t - t0) / track.dt)))]),
                                  lambda t, _s: list(angs[min(n, int(round((t - t0) / track.dt)))]))  # fmt: skip

        head = min(n, max(2, int(round(start_fit / track.dt))))

        def start_residuals(state: np.ndarray) -> np.ndarray:
            run = predict(state, head * track.dt)
            k = min(len(run.t), head + 1)
            return np.r_[run.x[:k] - p["x"][:k], run.y[:k] - p["y"][:k], 20.0 * (run.yaw[:k] - p["yaw"][:k])]

        guess = np.array([f["x"][0], f["y"][0], f["yaw"][0], f["u"][0], f["v"][0], f["r"][0]])
        state = least_squares(start_residuals, guess, x_scale=[1.0, 1.0, 0.05, 0.1, 0.1, 0.02], max_nfev=30).x
        run = predict(state, p["t"][-1] - t0)
        k = min(len(run.t), n + 1)
        errors.append(np.hypot(run.x[:k] - f["x"][:k], run.y[:k] - f["y"][:k]))
        path += float(np.sum(np.hypot(np.diff(f["x"]), np.diff(f["y"]))))
        runs.append({"t": run.t[:k], "x": run.x[:k], "y": run.y[:k], "x_meas": p["x"][:k], "y_meas": p["y"][:k],
                     "x_filtered": f["x"][:k], "y_filtered": f["y"][:k]})  # fmt: skip
    if not errors:
        raise UsvError(f"{track.source}: too short to predict (each piece needs more than {smoothing:g} s)")
    err = np.concatenate(errors)
    return {"max_position_error_m": float(err.max()), "path_length_m": path,
            "max_position_error_percent_of_path": 100.0 * float(err.max()) / path if path > 0 else None,
            "rms_position_error_m": float(np.sqrt(np.mean(err**2))), "runs": runs}  # fmt: skip
