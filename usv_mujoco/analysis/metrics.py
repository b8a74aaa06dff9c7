"""Step-response metrics of logged signals (pure numpy, no MuJoCo).

Conventions (all times in [s], values in the signal's units):

* the step happens at ``t_step`` from the initial value ``y0`` to ``setpoint``;
  the step size is ``Δ = setpoint - y0`` (must be non-zero). Only samples at
  or after ``t_step`` count, and y(t_step) is linearly interpolated;
* ``rise_time``: from the first time the response reaches 10 % of Δ to the
  first time it reaches 90 % of Δ (linear interpolation between samples);
* ``settling_time``: measured from ``t_step`` to the last time the response
  enters the band ``|y - setpoint| <= band·|Δ|`` (default band 2 %) and stays
  inside until the end of the record (interpolated);
* ``overshoot_percent``: peak excursion beyond the setpoint in the step's direction,
  in percent of |Δ| (0 when the response never passes the setpoint);
* ``steady_state_error``: ``setpoint - mean(y)`` over the last 10 % of the
  window [t_step, t_end] (signed, signal units); ``steady_state_error_percent``
  is the same in percent of |setpoint|.

A response that never gets there is reported with ``None``, never NaN or inf,
so the dict can be written as JSON directly: ``rise_time`` is None if 90 % is
never reached, ``settling_time`` is None if the record ends outside the band
(``settled`` False), ``steady_state_error_percent`` is None for a zero
setpoint. Angles must be unwrapped by the caller.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import rotate_inverse, rotation_z

__all__ = ["MetricsError", "cross_track", "itae", "rms_error_after", "step_metrics"]


class MetricsError(UsvError, ValueError):
    """The record cannot be analysed (bad shapes, NaN samples, no step ...)."""


def _as_record(t: object, y: object) -> tuple[np.ndarray, np.ndarray]:
    ta = np.asarray(t, dtype=float)
    ya = np.asarray(y, dtype=float)
    if ta.ndim != 1 or ya.ndim != 1 or ta.shape != ya.shape:
        raise MetricsError(f"t and y must be 1-D arrays of the same length, got shapes {ta.shape} and {ya.shape}")
    if ta.size < 2:
        raise MetricsError(f"need at least 2 samples, got {ta.size}")
    if not (np.all(np.isfinite(ta)) and np.all(np.isfinite(ya))):
        raise MetricsError("t and y must be finite (the record holds NaN or inf)")
    if np.any(np.diff(ta) <= 0):
        raise MetricsError("t must be strictly increasing")
    return ta, ya


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise MetricsError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise MetricsError(f"{name} must be finite, got {value!r}")
    return v


def _first_reach(t: np.ndarray, z: np.ndarray, level: float) -> float | None:
    """First time z reaches ``level`` (z increasing towards it), interpolated."""
    idx = np.nonzero(z >= level)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    z0, z1 = z[i - 1], z[i]
    return float(t[i - 1] + (level - z0) / (z1 - z0) * (t[i] - t[i - 1]))


def _settling(tw: np.ndarray, dev: np.ndarray, band: float, ts: float) -> tuple[bool, float | None]:
    """(settled, settling time [s from ``ts``]) of the normalised deviations ``dev`` from the setpoint at times
    ``tw``: the crossing into the band after the last sample outside it (None when it ends outside)."""
    outside = np.nonzero(dev > band)[0]
    settled = bool(dev[-1] <= band)
    if not settled:
        return settled, None
    if outside.size == 0:
        return settled, 0.0
    k = int(outside[-1])
    frac = (dev[k] - band) / (dev[k] - dev[k + 1])
    return settled, float(tw[k] + frac * (tw[k + 1] - tw[k]) - ts)


def step_metrics(
    t: object,
    y: object,
    setpoint: float,
    t_step: float,
    y0: float | None = None,
    *,
    band: float = 0.02,
) -> dict[str, float | bool | None]:
    """Rise time, settling time, overshoot and steady-state error of a step response.

    Args:
        t: sample times [s], strictly increasing.
        y: samples of the response.
        setpoint: value the step goes to.
        t_step: time of the step [s], t[0] <= t_step < t[-1].
        y0: value before the step; None: y interpolated at ``t_step``.
        band: settling band as a fraction of |setpoint - y0|, in (0, 1).

    Returns:
        dict with ``setpoint``, ``initial`` (y0), ``t_step``, ``rise_time`` [s],
        ``settling_time`` [s from t_step], ``settled``, ``overshoot_percent`` [%],
        ``peak_time`` [s from t_step], ``steady_state_error`` [signal units],
        ``steady_state_error_percent`` [% of |setpoint|], ``band_percent``.
        See the module docstring for the definitions and the None cases.

    Raises:
        MetricsError: malformed record, t_step outside it, or a zero step.
    """
    ta, ya = _as_record(t, y)
    sp = _finite("setpoint", setpoint)
    ts = _finite("t_step", t_step)
    band = _finite("band", band)
    if not 0.0 < band < 1.0:
        raise MetricsError(f"band must be in (0, 1), got {band!r}")
    if not ta[0] <= ts < ta[-1]:
        raise MetricsError(f"t_step must lie in [{ta[0]!r}, {ta[-1]!r}), got {t_step!r}")
    y_at_step = float(np.interp(ts, ta, ya))
    init = y_at_step if y0 is None else _finite("y0", y0)
    delta = sp - init
    if delta == 0.0:
        raise MetricsError(f"setpoint equals the initial value {init!r}: there is no step")

    after = ta > ts
    tw = np.concatenate(([ts], ta[after]))
    yw = np.concatenate(([y_at_step], ya[after]))
    z = (yw - init) / delta  # normalised response: 0 before, 1 at the setpoint

    t10 = _first_reach(tw, z, 0.1)
    t90 = _first_reach(tw, z, 0.9)
    rise = None if t10 is None or t90 is None else t90 - t10

    settled, settling = _settling(tw, np.abs(yw - sp) / abs(delta), band, ts)

    i_peak = int(np.argmax(z))
    overshoot = max(0.0, float(z[i_peak]) - 1.0) * 100.0

    t_tail = tw[-1] - 0.1 * (tw[-1] - ts)
    tail = yw[tw >= t_tail]
    sse = sp - float(np.mean(tail))
    sse_pct = None if sp == 0.0 else 100.0 * sse / abs(sp)

    return {
        "setpoint": sp,
        "initial": init,
        "t_step": ts,
        "rise_time": rise,
        "settling_time": settling,
        "settled": settled,
        "overshoot_percent": overshoot,
        "peak_time": float(tw[i_peak] - ts),
        "steady_state_error": sse,
        "steady_state_error_percent": sse_pct,
        "band_percent": 100.0 * band,
    }


def rms_error_after(t: object, y: object, setpoint: object, t_from: float) -> float:
    """Root-mean-square of y - setpoint over t >= t_from, time-weighted.

    Args:
        t: sample times [s], strictly increasing.
        y: samples.
        setpoint: a number, or one value per sample (a time-varying reference).
        t_from: start of the evaluation window [s].

    Returns:
        sqrt(∫ (y - setpoint)² dt / duration) by the trapezoidal rule over the
        samples at or after ``t_from`` (|error| if there is only one).

    Raises:
        MetricsError: malformed record or no sample at or after ``t_from``.
    """
    ta, ya = _as_record(t, y)
    sp = np.asarray(setpoint, dtype=float)
    if sp.ndim not in (0, 1) or (sp.ndim == 1 and sp.shape != ta.shape):
        raise MetricsError(f"setpoint must be a number or match t's shape {ta.shape}, got {sp.shape}")
    if not np.all(np.isfinite(sp)):
        raise MetricsError("setpoint must be finite")
    t0 = _finite("t_from", t_from)
    mask = ta >= t0
    if not np.any(mask):
        raise MetricsError(f"no samples at or after t_from = {t_from!r} (record ends at {ta[-1]!r})")
    e2 = (ya - sp) ** 2
    tw, ew = ta[mask], e2[mask]
    if tw.size == 1:
        return float(math.sqrt(ew[0]))
    integral = float(np.sum(0.5 * (ew[1:] + ew[:-1]) * np.diff(tw)))
    return float(math.sqrt(integral / (tw[-1] - tw[0])))


def itae(t: object, y: object, setpoint: object) -> float:
    """Integral of time-weighted absolute error of tracking a piecewise-constant setpoint [unit of y · s²].

    Time is counted from each setpoint change (ITAE of each step, summed):
    Σ_steps ∫ (t - t_step) |y - setpoint| dt, trapezoidal over the samples.
    Samples whose setpoint is not finite (no setpoint yet) are left out.

    Raises:
        MetricsError: malformed record, or fewer than two samples with a setpoint.
    """
    ta, ya = _as_record(t, y)
    sp = np.broadcast_to(np.asarray(setpoint, dtype=float), ta.shape)
    keep = np.isfinite(sp)
    if np.count_nonzero(keep) < 2:
        raise MetricsError("itae needs at least two samples with a finite setpoint")
    ta, ya, sp = ta[keep], ya[keep], sp[keep]
    change = np.concatenate([[True], sp[1:] != sp[:-1]])
    t_step = np.maximum.accumulate(np.where(change, ta, -np.inf))
    f = (ta - t_step) * np.abs(ya - sp)
    same = ~change[1:]  # an interval that starts a new step is its first sample's, weight 0 at the change
    return float(np.sum((0.5 * (f[1:] + f[:-1]) * np.diff(ta))[same]))


# ------------------------------------------------- waypoint following
#: the first stretch of a leg after its corner [m], left out of ``max_beyond_turn_m`` (the turn onto the leg)
TURN_IN_DISTANCE = 10.0


def cross_track(x, y, leg, waypoints, turn_in: float = TURN_IN_DISTANCE) -> dict:
    """How far a track stayed off the legs between waypoints [m].

    Args:
        x, y: world positions [m], one per sample, uniform in time.
        leg: per sample, the index k of the waypoint being approached (the guidance's); leg k runs from
            waypoint k − 1 (for k = 0: the first position on it) to waypoint k; samples with any other index
            (finished, before the guidance) are left out.
        waypoints: the (x, y) waypoints [m].
        turn_in: the stretch after each corner [m] left out of ``max_beyond_turn_m``.

    Returns:
        ``legs``: per leg, ``from``, ``to`` [m], ``length_m``, ``max_m`` (largest |cross-track error|),
        ``rms_m`` (root mean square over its samples) and ``max_beyond_turn_m`` (largest beyond the first
        ``turn_in`` metres along the leg; None on a leg no longer than that), and the same three over all
        legs; ``turn_in_m``. Cross-track error: the distance from the line through the leg.
    """
    x, y, leg = (np.asarray(v, float) for v in (x, y, leg))
    legs, every, beyond = [], [], []
    for k, (wx, wy) in enumerate(waypoints):
        on = leg == k
        if not np.any(on):
            continue
        sx, sy = (float(x[on][0]), float(y[on][0])) if k == 0 else waypoints[k - 1]
        length = math.hypot(wx - sx, wy - sy)
        if length == 0.0:
            continue
        along, across, _ = rotate_inverse.py_func(rotation_z(math.atan2(wy - sy, wx - sx)), x[on] - sx, y[on] - sy, 0.0)
        e = np.abs(across)
        past = e[along > turn_in]
        legs.append({"from": [sx, sy], "to": [float(wx), float(wy)], "length_m": length, "max_m": float(e.max()),
                     "rms_m": float(np.sqrt(np.mean(e**2))),
                     "max_beyond_turn_m": float(past.max()) if past.size else None})  # fmt: skip
        every.append(e)
        beyond.append(past)
    if not legs:
        return {"legs": [], "max_m": None, "rms_m": None, "max_beyond_turn_m": None, "turn_in_m": turn_in}
    e, past = np.concatenate(every), np.concatenate(beyond)
    return {"legs": legs, "max_m": float(e.max()), "rms_m": float(np.sqrt(np.mean(e**2))),
            "max_beyond_turn_m": float(past.max()) if past.size else None, "turn_in_m": turn_in}  # fmt: skip


# ------------------------------------------------- IMO manoeuvring figures
def imo_turning(t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, t0: float) -> dict[str, float | None]:
    """Advance (at 90° heading change), transfer (at 90°) and tactical diameter (at 180°) [m].

    ``t`` [s], world ``x``, ``y`` [m] and ``yaw`` [rad] of a turn that starts at ``t0`` [s].
    """
    i0 = int(np.searchsorted(t, t0))
    if i0 >= len(t) - 1:
        return {"advance": None, "transfer": None, "tactical_diameter": None}
    psi = np.unwrap(yaw[i0:]) - yaw[i0]
    # into the initial heading's axes; plain arithmetic, so the Python function takes the arrays
    along, across, _ = rotate_inverse.py_func(rotation_z(float(yaw[i0])), x[i0:] - x[i0], y[i0:] - y[i0], 0.0)
    out: dict[str, float | None] = {}
    turn = np.abs(psi)

    def at(angle: float, series: np.ndarray) -> float | None:
        k = np.argmax(turn >= angle) if np.any(turn >= angle) else None
        if k is None or k == 0:
            return None
        f = (angle - turn[k - 1]) / (turn[k] - turn[k - 1])
        return float(abs(series[k - 1] + f * (series[k] - series[k - 1])))

    out["advance"] = at(math.pi / 2, along)
    out["transfer"] = at(math.pi / 2, across)
    out["tactical_diameter"] = at(math.pi, across)
    return out


def imo_zigzag(t: np.ndarray, yaw: np.ndarray, t0: float, angle: float = math.radians(20.0)) -> dict[str, float | None]:
    """First and second overshoot angles [deg] of the zig-zag that reverses at ±``angle`` [rad] (IMO: 20°/20°)."""
    i0 = int(np.searchsorted(t, t0))
    if i0 >= len(t) - 1:
        return {"first_overshoot": None, "second_overshoot": None}
    psi = np.unwrap(yaw[i0:]) - yaw[i0]
    a = angle
    first = second = None
    k1 = np.argmax(psi >= a) if np.any(psi >= a) else None
    if k1 is not None:
        rest = psi[k1:]
        k2 = np.argmax(rest <= -a) if np.any(rest <= -a) else None
        first = math.degrees(float(np.max(rest[: k2 if k2 else len(rest)])) - a)
        if k2 is not None:
            rest2 = rest[k2:]
            k3 = np.argmax(rest2 >= a) if np.any(rest2 >= a) else len(rest2)
            second = math.degrees(-float(np.min(rest2[: max(k3, 1)])) - a)
    return {"first_overshoot": first, "second_overshoot": second}
