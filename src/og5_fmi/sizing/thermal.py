"""Thermal check: hot-spot (winding) temperature of a repeated duty cycle, two-node model.

The network (temperatures as rises over the ambient, ``theta = T - T_amb`` [K]):

* winding node, heat capacity ``C_w = tau_w / R_wh``: the copper loss
  ``P_cu = 1.5 R(T_w) I^2`` (R phase to phase, I = T / k_t the rms phase current, so
  ``3 R_ph I^2 = 1.5 R I^2``) with the hot resistance ``R(T_w) = R_20 (1 + alpha (T_w - 20 C))``,
  copper ``alpha = 0.00393 1/K``; it flows through ``R_wh`` [K/W] to
* the housing (stator iron and frame) node, ``C_h = tau_h / R_ha``: it also takes the
  speed-dependent loss ``P_s = k_fe |omega| + b omega^2`` (iron loss as a drag ``k_fe``, the
  motor's viscous damping ``b``; both heat the stator and the bearings, not the copper) and
  sheds everything through ``R_ha`` [K/W] to the ambient.

``C_w theta_w' = c (1 + alpha (T_amb - T_20)) + c alpha theta_w - (theta_w - theta_h) / R_wh``
and ``C_h theta_h' = P_s + (theta_w - theta_h) / R_wh - theta_h / R_ha`` with
``c = 1.5 R_20 I^2``: a linear system ``x' = A x + b`` whose matrix depends on ``I^2`` (the
resistance-temperature coupling is exact, no iteration). Per sample interval ``I^2``,
``omega^2`` and ``|omega|`` are replaced by their exact means over the interval for the
piecewise-linear torque and speed of a :class:`~og5_fmi.sizing.duty.DutyCycle` (the heat
of the interval is exact; the timing of the heat inside an interval of length h moves the
temperatures by at most ~h / tau_w of the interval's rise); intervals shorter than
``BLOCK_FRACTION = 1e-3`` of the smaller node time constant are merged into blocks of that
length with their exact total heat (a 1 ms closed-loop record against tau_w = 60 s: blocks
of 60 ms, the same ~1e-3 bound of a block's rise, and 60 x fewer steps), and each is stepped
exactly: ``x_1 = e^{A h} x_0 + A^{-1}(e^{A h} - I) b``, both 2x2 matrix functions in closed
form from the two real eigenvalues (a passive RC network: ``A = C^-1 G`` with G symmetric).
The maps of all intervals are composed by a vectorised prefix scan. The cycle map is affine,
``x(P) = M x(0) + g``; the periodic steady state of back-to-back repetition is
``x(0) = (I - M)^-1 g`` (exact); ``repeat = n`` starts from the ambient and returns the n-th
run. If the spectral radius of M is >= 1 the copper loss grows faster with temperature than
the network sheds it (thermal runaway): there is no steady state, and the check reports the
rise reached run by run from cold once it passes twice the limit, as a failure.

The check: ``utilisation = (T_hot - T_amb) / (T_max - T_amb)`` with T_hot the largest winding
temperature over the samples of the (periodic) cycle.

Motor data, all optional: ``Motor.thermal`` (:mod:`og5_fmi.analysis.thermal_data`: thermal
resistances and time constants of winding and housing, ambient [degC], ``k_fe``) and the
motor's ``max_winding_temperature`` [degC]; missing values are estimated by
:func:`estimated_thermal_data` (see there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.catalog import Motor
from og5_fmi.sizing.checks import THERMAL, Check, at_time
from og5_fmi.sizing.duty import DutyCycle, SizingError, require_finite

__all__ = ["BLOCK_FRACTION", "COPPER_ALPHA", "COPPER_REFERENCE_TEMPERATURE",
           "DEFAULT_AMBIENT_TEMPERATURE", "DEFAULT_MAX_WINDING_TEMPERATURE", "ThermalModel",
           "ThermalResponse", "catalogue_value", "check_thermal", "estimated_thermal_data",
           "settling_runs",
           "thermal_response", "thermal_runs"]

#: Temperature coefficient of copper's resistance from 20 C [1/K].
COPPER_ALPHA: float = 0.00393
#: Reference temperature of the catalogue resistance, 20 C [K].
COPPER_REFERENCE_TEMPERATURE: float = 293.15
#: Ambient when the catalogue gives none: 40 C, the rating ambient of IEC 60034-1 and of the
#: premo table in shared/reference/catalogue-facts.md [K].
DEFAULT_AMBIENT_TEMPERATURE: float = 313.15
#: Max winding temperature when the catalogue gives none: 140 C, the premo table's (class F
#: insulation, 155 C, less a hot-spot allowance) [K].
DEFAULT_MAX_WINDING_TEMPERATURE: float = 413.15
#: 0 C [K]: the catalogue gives temperatures in degC, the model works in K.
_KELVIN = 273.15
#: Estimates of :func:`estimated_thermal_data`: winding-to-housing share of the total
#: thermal resistance, and winding over housing time constant.
_WINDING_SHARE = 0.3
_WINDING_TAU_RATIO = 1.0 / 30.0


@dataclass(frozen=True)
class ThermalModel:
    """Two-node thermal network of one motor (module docstring).

    Attributes
    ----------
    winding_resistance, housing_resistance : float
        R_wh (winding to housing) and R_ha (housing to ambient) [K/W].
    winding_time_constant, housing_time_constant : float
        tau_w = R_wh C_w and tau_h = R_ha C_h, the nodes' own time constants [s].
    ambient, max_winding : float
        Ambient and max winding temperature [K].
    resistance : float
        Winding resistance phase to phase at 20 C [ohm].
    torque_constant : float
        k_t [N.m/A_rms].
    iron_loss_torque : float
        k_fe: iron loss ``k_fe |omega|`` [N.m] = [W.s/rad].
    viscous_damping : float
        b: loss ``b omega^2`` [N.m.s/rad].
    alpha : float
        Temperature coefficient of the resistance [1/K].
    estimated : tuple of str
        The values estimated by :func:`estimated_thermal_data` (not in the catalogue).
    """

    winding_resistance: float
    winding_time_constant: float
    housing_resistance: float
    housing_time_constant: float
    ambient: float
    max_winding: float
    resistance: float
    torque_constant: float
    iron_loss_torque: float = 0.0
    viscous_damping: float = 0.0
    alpha: float = COPPER_ALPHA
    estimated: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        require_finite("ThermalModel", self, (
            "winding_resistance", "winding_time_constant", "housing_resistance",
            "housing_time_constant", "ambient", "max_winding", "resistance", "torque_constant"))
        require_finite("ThermalModel", self, ("iron_loss_torque", "viscous_damping", "alpha"),
                       strict=False)
        if self.max_winding <= self.ambient:
            raise SizingError(f"ThermalModel: max_winding {self.max_winding} K must be above "
                              f"the ambient {self.ambient} K")

    @property
    def allowed_rise(self) -> float:
        """``T_max - T_amb`` [K]."""
        return self.max_winding - self.ambient

    def hot_resistance(self, temperature: float | np.ndarray) -> float | np.ndarray:
        """``R_20 (1 + alpha (T - 20 C))`` [ohm] at winding temperature T [K]."""
        return self.resistance * (1.0 + self.alpha * (temperature - COPPER_REFERENCE_TEMPERATURE))

    @classmethod
    def of(cls, motor: Motor) -> ThermalModel:
        """The model of ``motor``: its catalogue values, the rest :func:`estimated_thermal_data`."""
        est = estimated_thermal_data(motor)
        vals, missing = {}, []
        for key in est:
            v = catalogue_value(motor, key)
            if v is None:
                missing.append(key)
                v = est[key]
            vals[key] = float(v)
        return cls(vals["winding_thermal_resistance"], vals["winding_thermal_time_constant"],
                   vals["housing_thermal_resistance"], vals["housing_thermal_time_constant"],
                   vals["ambient_temperature"] + _KELVIN,
                   vals["max_winding_temperature"] + _KELVIN,
                   motor.resistance, motor.torque_constant, vals["iron_loss_torque"],
                   motor.viscous_damping, estimated=tuple(missing))


def catalogue_value(motor: Motor, key: str) -> float | None:
    """The catalogue's thermal value ``key`` of ``motor`` (a key of
    :func:`estimated_thermal_data`), None if not given: ``max_winding_temperature`` is the
    motor's own field, the others are in ``motor.thermal``
    (:class:`~og5_fmi.analysis.thermal_data.ThermalData`)."""
    if key == "max_winding_temperature":
        return getattr(motor, key, None)
    return getattr(getattr(motor, "thermal", None), key, None)


def estimated_thermal_data(motor: Motor) -> dict[str, float]:
    """Thermal data of a motor from its ratings, where the catalogue has none.

    * ambient 40 C and max winding 140 C (:data:`DEFAULT_AMBIENT_TEMPERATURE`,
      :data:`DEFAULT_MAX_WINDING_TEMPERATURE`) unless the motor gives them;
    * total resistance ``R_wh + R_ha = (T_max - T_amb) / P_0``, ``P_0 = 1.5 R(T_max)
      (T_0 / k_t)^2`` the copper loss at the continuous standstill torque T_0 (``stall_torque``,
      else ``rated_torque``) at the hot resistance: the S1 rating is the torque that reaches
      T_max in steady state, so the model reproduces it at standstill; split 30 % winding to
      housing, 70 % housing to ambient (the slot insulation is the smaller part);
    * ``tau_h`` = the catalogue's one ``thermal_time_constant``, ``tau_w = tau_h / 30``
      (copper and insulation are a few % of the thermal mass);
    * ``k_fe`` so that the S1 rated torque at rated speed also reaches T_max
      (``P_s(omega_r) R_ha = (P_0 - P_r)(R_wh + R_ha)``, ``P_r`` the copper loss at rated
      torque); 0 without a stall torque, or if the viscous loss alone already covers it.

    Returns
    -------
    dict
        ``winding_thermal_resistance`` [K/W], ``winding_thermal_time_constant`` [s],
        ``housing_thermal_resistance`` [K/W], ``housing_thermal_time_constant`` [s],
        ``ambient_temperature`` [degC], ``max_winding_temperature`` [degC] (the catalogue's
        units), ``iron_loss_torque`` [N.m].
    """
    amb = catalogue_value(motor, "ambient_temperature")
    amb = DEFAULT_AMBIENT_TEMPERATURE - _KELVIN if amb is None else amb  # [degC]
    tmax = catalogue_value(motor, "max_winding_temperature")
    tmax = DEFAULT_MAX_WINDING_TEMPERATURE - _KELVIN if tmax is None else tmax  # [degC]
    r_hot = motor.resistance * (1.0 + COPPER_ALPHA * (tmax + _KELVIN
                                                      - COPPER_REFERENCE_TEMPERATURE))
    t0 = motor.stall_torque if motor.stall_torque is not None else motor.rated_torque
    p0 = 1.5 * r_hot * (t0 / motor.torque_constant) ** 2
    r_tot = (tmax - amb) / p0
    r_wh, r_ha = _WINDING_SHARE * r_tot, (1.0 - _WINDING_SHARE) * r_tot
    k_fe = 0.0
    if motor.stall_torque is not None:
        pr = 1.5 * r_hot * (motor.rated_torque / motor.torque_constant) ** 2
        w = motor.rated_speed
        p_s = (p0 - pr) * r_tot / r_ha
        k_fe = max(0.0, (p_s - motor.viscous_damping * w * w) / w)
    tau_h = motor.thermal_time_constant
    return {"winding_thermal_resistance": r_wh,
            "winding_thermal_time_constant": tau_h * _WINDING_TAU_RATIO,
            "housing_thermal_resistance": r_ha, "housing_thermal_time_constant": tau_h,
            "ambient_temperature": amb, "max_winding_temperature": tmax,
            "iron_loss_torque": k_fe}


def _mean_sq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mean of x^2 over an interval where x runs linearly from a to b."""
    return (a * a + a * b + b * b) / 3.0


def _mean_abs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mean of |x| over an interval where x runs linearly from a to b (exact)."""
    same = a * b >= 0
    s = np.abs(a) + np.abs(b)
    cross = np.divide(a * a + b * b, 2.0 * s, out=np.zeros_like(s), where=s > 0)
    return np.where(same, 0.5 * s, cross)


def _g(mu: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``(e^{lambda h} - 1) / lambda = h (e^mu - 1) / mu`` with ``mu = lambda h``, stably."""
    small = np.abs(mu) < 1e-8
    safe = np.where(small, 1.0, mu)
    return h * np.where(small, 1.0 + 0.5 * mu, np.expm1(safe) / safe)


def _dg(mu: np.ndarray, h: np.ndarray) -> np.ndarray:
    """d/d lambda of :func:`_g`: ``h^2 (mu e^mu - e^mu + 1) / mu^2``, series for small mu."""
    small = np.abs(mu) < 1e-3
    safe = np.where(small, 1.0, mu)
    exact = (safe * np.exp(safe) - np.expm1(safe)) / safe**2
    series = 0.5 + mu / 3.0 + mu * mu / 8.0 + mu**3 / 30.0
    return h * h * np.where(small, series, exact)


def _interval_maps(h: np.ndarray, i2: np.ndarray, p_speed: np.ndarray,
                   m: ThermalModel) -> tuple[np.ndarray, np.ndarray]:
    """Exact affine maps ``x -> Phi x + Gamma`` of the intervals, shapes (K, 2, 2), (K, 2).

    ``f(A) = fbar I + df (A - s I)`` for a 2x2 A with eigenvalues ``s +- d`` (fbar the mean,
    df the divided difference of f over them; df = f'(s) when d h is tiny).
    """
    c_w = m.winding_time_constant / m.winding_resistance
    c_h = m.housing_time_constant / m.housing_resistance
    g_wh, g_ha = 1.0 / m.winding_resistance, 1.0 / m.housing_resistance
    c = 1.5 * m.resistance * i2
    a11 = (c * m.alpha - g_wh) / c_w
    a12 = np.full_like(a11, g_wh / c_w)
    a21 = np.full_like(a11, g_wh / c_h)
    a22 = np.full_like(a11, -(g_wh + g_ha) / c_h)
    b1 = c * (1.0 + m.alpha * (m.ambient - COPPER_REFERENCE_TEMPERATURE)) / c_w
    b2 = p_speed / c_h
    s = 0.5 * (a11 + a22)
    d = np.sqrt(0.25 * (a11 - a22) ** 2 + a12 * a21)
    l1, l2 = (s + d) * h, (s - d) * h
    e1, e2 = np.exp(l1), np.exp(l2)
    tiny = d * h < 1e-4
    dsafe = np.where(tiny, 1.0, d)
    de = np.where(tiny, h * np.exp(s * h) * (1.0 + (d * h) ** 2 / 6.0), (e1 - e2) / (2 * dsafe))
    ebar = 0.5 * (e1 + e2)
    g1, g2 = _g(l1, h), _g(l2, h)
    dg = np.where(tiny, _dg(s * h, h), (g1 - g2) / (2 * dsafe))
    gbar = 0.5 * (g1 + g2)
    phi = np.empty(h.shape + (2, 2))
    phi[:, 0, 0] = ebar + de * (a11 - s)
    phi[:, 0, 1] = de * a12
    phi[:, 1, 0] = de * a21
    phi[:, 1, 1] = ebar + de * (a22 - s)
    q11, q12, q21, q22 = gbar + dg * (a11 - s), dg * a12, dg * a21, gbar + dg * (a22 - s)
    gam = np.stack([q11 * b1 + q12 * b2, q21 * b1 + q22 * b2], axis=-1)
    return phi, gam


def _prefix(phi: np.ndarray, gam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Maps from the start to every sample (K + 1 of them, the first the identity), by a
    Hillis-Steele scan of the composition ``(P2, G2) o (P1, G1) = (P2 P1, P2 G1 + G2)``."""
    k = phi.shape[0]
    P = np.concatenate([np.eye(2)[None], phi])
    G = np.concatenate([np.zeros((1, 2)), gam])
    step = 1
    while step <= k:
        p_new, g_new = P.copy(), G.copy()
        p_new[step:] = P[step:] @ P[:-step]
        g_new[step:] = np.einsum("kij,kj->ki", P[step:], G[:-step]) + G[step:]
        P, G = p_new, g_new
        step *= 2
    return P, G


@dataclass(frozen=True)
class ThermalResponse:
    """Winding and housing temperatures at the samples of one (repeated) cycle.

    Attributes
    ----------
    t : ndarray, shape (K + 1,)
        Times [s]: the samples, or with samples closer than ``BLOCK_FRACTION tau_w`` the
        boundaries of the blocks they are merged into.
    winding, housing : ndarray, shape (K + 1,)
        Temperatures at ``t`` [K].
    state : str
        ``"periodic steady state"``, ``"run n from cold"`` or ``"thermal runaway ..."``.
    runaway : bool
        True if the repeated cycle has no steady state.
    """

    t: np.ndarray
    winding: np.ndarray
    housing: np.ndarray
    state: str
    runaway: bool = False


def _runaway_start(M: np.ndarray, g: np.ndarray, limit: float, max_runs: int = 100000
                   ) -> tuple[np.ndarray, int]:
    """Start state of the first run from cold whose start rise passes ``2 limit``."""
    x = np.zeros(2)
    for n in range(1, max_runs + 1):
        if x[0] > 2.0 * limit:
            return x, n
        x = M @ x + g
    return x, max_runs + 1


#: Sample intervals shorter than this fraction of the smaller node time constant are merged
#: into blocks of that length (module docstring).
BLOCK_FRACTION = 1e-3


def _blocks(t: np.ndarray, block: float) -> np.ndarray:
    """Index of the first interval of each block: consecutive intervals whose start falls in
    the same ``block``-long bin of time (an interval longer than ``block`` stays alone)."""
    b = np.floor((t[:-1] - t[0]) / block)
    return np.flatnonzero(np.concatenate([[True], b[1:] != b[:-1]]))


def _cycle_maps(t: np.ndarray, torque: np.ndarray, speed: np.ndarray, model: ThermalModel
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Affine maps from the cycle's start to every block boundary, shapes (K + 1, 2, 2) and
    (K + 1, 2), and the boundaries' times (K + 1,) [s]."""
    t = np.asarray(t, dtype=float)
    tq, w = np.asarray(torque, dtype=float), np.asarray(speed, dtype=float)
    h = np.diff(t)
    heat_i2 = h * _mean_sq(tq[:-1], tq[1:]) / model.torque_constant**2
    heat_s = h * (model.iron_loss_torque * _mean_abs(w[:-1], w[1:])
                  + model.viscous_damping * _mean_sq(w[:-1], w[1:]))
    tau = min(model.winding_time_constant, model.housing_time_constant)
    start = _blocks(t, BLOCK_FRACTION * tau)
    hb = np.add.reduceat(h, start)
    safe = np.where(hb > 0, hb, 1.0)
    i2 = np.add.reduceat(heat_i2, start) / safe  # the block's exact mean I^2 and P_s
    p_s = np.add.reduceat(heat_s, start) / safe
    P, G = _prefix(*_interval_maps(hb, i2, p_s, model))
    return P, G, np.append(t[start], t[-1])


def _spectral_radius(M: np.ndarray) -> float:
    tr, det = M[0, 0] + M[1, 1], M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return 0.5 * tr + math.sqrt(max(0.25 * tr * tr - det, 0.0))


def thermal_response(t: np.ndarray, torque: np.ndarray, speed: np.ndarray,
                     model: ThermalModel, repeat: int | None = None) -> ThermalResponse:
    """Winding and housing temperature over a (repeated) cycle (module docstring).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Non-decreasing sample times of one cycle [s] (dwell included as samples).
    torque, speed : ndarray, shape (N,)
        Motor torque [N.m] and speed [rad/s].
    model : ThermalModel
        The motor's network.
    repeat : int or None
        None: periodic steady state of back-to-back repetition; n: the n-th run from a motor
        at ambient temperature.

    Returns
    -------
    ThermalResponse
    """
    P, G, tb = _cycle_maps(t, torque, speed, model)
    M, g = P[-1], G[-1]
    runaway = not (_spectral_radius(M) < 1.0 - 1e-15)
    if runaway:
        x0, n = _runaway_start(M, g, model.allowed_rise)
        state = f"thermal runaway (no steady state; run {n} from cold)"
    else:
        x_ss = np.linalg.solve(np.eye(2) - M, g)
        if repeat is None:
            x0, state = x_ss, "periodic steady state"
        else:
            x0 = x_ss - np.linalg.matrix_power(M, int(repeat) - 1) @ x_ss
            state = f"run {int(repeat)} from cold"
    x = np.einsum("kij,j->ki", P, x0) + G
    if not np.all(np.isfinite(x)):
        raise SizingError(f"thermal_response: temperatures not finite ({state})")
    return ThermalResponse(tb, model.ambient + x[:, 0], model.ambient + x[:, 1], state, runaway)


def settling_runs(t: np.ndarray, torque: np.ndarray, speed: np.ndarray, model: ThermalModel,
                  tol: float = 1e-3, max_runs: int = 1_000_000) -> int:
    """Runs from ambient after which the temperatures are within ``tol`` of the periodic
    steady state's rise: ``1 + ln(tol) / ln(rho)``, rho the spectral radius of the cycle
    map (the network's slow mode, slower than ``tau_h`` alone); without a steady state
    (thermal runaway) the run whose start passes twice the allowed rise."""
    P, G, _ = _cycle_maps(t, torque, speed, model)
    rho = _spectral_radius(P[-1])
    if not rho < 1.0:
        return min(max_runs, _runaway_start(P[-1], G[-1], model.allowed_rise, max_runs)[1])
    if rho <= 0.0:
        return 1
    return int(min(max_runs, 1 + math.ceil(math.log(tol) / math.log(rho))))


def thermal_runs(t: np.ndarray, torque: np.ndarray, speed: np.ndarray, model: ThermalModel,
                 runs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Peak winding and peak housing temperature of the n-th run from cold, for each n.

    ``x_n(0) = x_ss - M^(n-1) x_ss`` (the cycle map ``x -> M x + g`` iterated from 0), then
    the run's samples from the same maps as :func:`thermal_response`.

    Parameters
    ----------
    t, torque, speed, model
        As for :func:`thermal_response`.
    runs : array_like of int, shape (K,)
        Run numbers n >= 1.

    Returns
    -------
    winding, housing : ndarray, shape (K,)
        ``max_s T_w`` and ``max_s T_h`` of run n [K] (with thermal runaway: the runs
        iterated from cold without a steady state).
    """
    P, G, _ = _cycle_maps(t, torque, speed, model)
    M, g = P[-1], G[-1]
    runs = np.asarray(runs, dtype=int)
    starts = np.empty((runs.shape[0], 2))
    x, done = np.zeros(2), 1
    for k, n in enumerate(runs):  # the map iterated (runs are few, sorted or not)
        if n < done:
            x, done = np.zeros(2), 1
        while done < n:
            x = M @ x + g
            done += 1
        starts[k] = x
    states = np.einsum("kij,rj->rki", P, starts) + G[None]
    return (model.ambient + states[..., 0].max(axis=1),
            model.ambient + states[..., 1].max(axis=1))


def check_thermal(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """Hot-spot (winding) temperature rise of the repeated cycle vs ``T_max - T_amb``.

    See :func:`thermal_response` (the motor's :meth:`ThermalModel.of`, repetition from
    ``cycle.repeat``); value and limit in K, utilisation ``(T_hot - T_amb) / (T_max - T_amb)``.
    """
    s = cycle.samples()
    m = ThermalModel.of(motor)
    r = thermal_response(s["t"], s["torque"], s["speed"], m, cycle.repeat)
    i = int(np.argmax(r.winding))
    est = " (thermal data estimated from the ratings)" if m.estimated else ""
    return Check.make(THERMAL, float(r.winding[i] - m.ambient), m.allowed_rise, "K",
                      f"hot-spot winding {r.winding[i] - 273.15:.1f} C (housing "
                      f"{r.housing[i] - 273.15:.1f} C) at {at_time(r.t, i)}, {r.state}, "
                      f"ambient {m.ambient - 273.15:g} C, max {m.max_winding - 273.15:g} C, "
                      f"two-node model, tau_w {m.winding_time_constant:.3g} s, tau_h "
                      f"{m.housing_time_constant:.3g} s{est}", allowed, cycle.name, cycle.label)
