"""The closed forms of the discrete method, one motor behind an ideal gearbox (thesis sec. 4.3).

Numpy only (no Pyomo): the optimisation of ``selection.discrete`` uses them as checks and
starting points, the charts (Fig. 4.6) use ``objective_curve``. With J_r = 0 and
eta_hat = 1 (eq. 4.8, damping b_m of the motor model kept, eq. 4.15), the motor torque is
M(beta, t) = beta c(t) + A(t) / beta with c = J_m omega_dot_l + b_m omega_l. On the cycle
samples:

- feasibility and admissible range (sec. 4.3.1, ``admissible_range``): M_rms^2 <= M_lim^2
  with M_rms^2 = beta^2 ||c||^2 + ||A||^2 / beta^2 + 2 (c A)_mean (eq. 4.9) is, in
  x = beta^2, the quadratic ||c||^2 x^2 - (M_lim^2 - 2 (cA)_mean) x + ||A||^2 <= 0. Its
  discriminant is (M_lim^2 - 2 (cA)_mean)^2 - 4 ||c||^2 ||A||^2
  = J_m^2 (eps - nu)(eps - nu + 4 omega_dot_rms A_rms) (b_m = 0), so the motor is feasible
  iff eps > nu (eq. 4.11) and, with p = eps - nu and q = p + 4 omega_dot_rms A_rms,

      beta_min,max = (sqrt(q) -/+ sqrt(p)) / (2 omega_dot_rms sqrt(J_m)),

  equivalently beta_max = 2 A_rms / (sqrt(J_m) (sqrt(q) - sqrt(p))), with
  beta_min beta_max = beta*_Mrms^2 (the range is centred on eq. 4.13 in log scale, as the
  thesis notes). The printed eq. 4.14 has sqrt(A_rms)/J_m and sqrt(q) +/- sqrt(p) under one
  root, which is dimensionally wrong; the form above is derived from eq. 4.10 directly
  (docs/errata.md, E3).
- beta*_Mrms (``RmsMoments.beta_star``): eq. 4.13 (with damping: (||A||^2 / ||c||^2)^(1/4));
  M_rms there = sqrt(nu J_m).
- motor energy, linear model (eqs. 4.26-4.29, ``linear_energy_coefficients``,
  ``quartic_root``): E = beta^2 W + beta Q + S + U / beta^2, optimum the positive root of
  2 W beta^4 + Q beta^3 - 2 U = 0. The coefficients are derived again from
  P = M omega_m + 1.5 R (M / k_t)^2 + k_f1 |omega_m| + k_f2 omega_m^2 with damping: the
  printed w(t) of eq. 4.27 lacks the b_m omega_l^2 of P_m and s(t) the b_m term of c (both
  vanish for b_m = 0, the thesis' case).
- motor energy, quadratic model (sec. 4.3.2) and total energy with the matched inverter
  (eqs. 4.31-4.32): per-sample objective (``cycle_energy``), no closed form.

The energies are signed cycle integrals (regenerated energy is credited, eqs. 4.6-4.7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from servosize.electrical import (
    MotorModel,
    geared_mean_power,
    iron_loss_w,
    saturation_torque_nm,
    undefined_beyond_saturation,
)
from servosize.electrical.losses import copper_coefficient_w_a2
from servosize.mechanics.gearbox_load import GearboxLoad
from servosize.numerics import cycle_integral, cycle_mean, cycle_rms
from servosize.selection.torque import motor_torque, rotor_torque

__all__ = [
    "CURVE_OBJECTIVES",
    "CurrentModel",
    "CurveObjective",
    "RmsMoments",
    "admissible_range",
    "current_model",
    "cycle_energy",
    "ideal_torque",
    "linear_energy_coefficients",
    "objective_curve",
    "quartic_root",
    "rms_moments",
]

CurveObjective = Literal["rms_torque", "motor_energy", "motor_energy_linear", "total_energy", "peak_torque"]
CURVE_OBJECTIVES: tuple[CurveObjective, ...] = (
    "rms_torque",
    "motor_energy",
    "motor_energy_linear",
    "total_energy",
    "peak_torque",
)


# --------------------------------------------------------------------------- closed forms
@dataclass(frozen=True)
class RmsMoments:
    """||c||^2, ||A||^2, (c A)_mean on the samples, c = J_m omega_dot + b_m omega (eq. 4.9)."""

    c2: float
    a2: float
    ca: float

    def m_rms_sq(self, beta: np.ndarray | float) -> np.ndarray:
        """M_rms^2(beta), eq. 4.9 (exact on the samples). [N^2 m^2]"""
        beta = np.asarray(beta, dtype=float)
        return beta**2 * self.c2 + self.a2 / beta**2 + 2.0 * self.ca

    @property
    def beta_star(self) -> float:
        """Eq. 4.13 generalised to damping: (||A||^2 / ||c||^2)^(1/4); nan if degenerate."""
        if self.c2 > 0.0 and self.a2 > 0.0:
            return float((self.a2 / self.c2) ** 0.25)
        return float("nan")


def rms_moments(load: GearboxLoad, J_m: float, b_m: float = 0.0) -> RmsMoments:
    """The moments of eq. 4.9 for one motor (c = ``rotor_torque`` at beta = 1)."""
    c = rotor_torque(load, 1.0, J_m, b_m)
    return RmsMoments(float(cycle_mean(c * c)), float(cycle_mean(load.A**2)), float(cycle_mean(c * load.A)))


def admissible_range(mom: RmsMoments, M_lim: float) -> tuple[float, float] | None:
    """[beta_min, beta_max] where M_rms <= M_lim (from eq. 4.10), None when empty.

    beta_max is inf when the load has no acceleration and no damping term (||c|| = 0).
    """
    b = M_lim**2 - 2.0 * mom.ca
    disc = b * b - 4.0 * mom.c2 * mom.a2
    if not (b > 0.0 and disc > 0.0):
        return None
    root = np.sqrt(disc)
    x_min = 2.0 * mom.a2 / (b + root)  # stable form of (b - root) / (2 c2)
    x_max = (b + root) / (2.0 * mom.c2) if mom.c2 > 0.0 else np.inf
    return float(np.sqrt(x_min)), float(np.sqrt(x_max))


def linear_energy_coefficients(load: GearboxLoad, J_m: float, b_m: float, cm: CurrentModel) -> tuple[float, ...]:
    """W, Q, S, U of eq. 4.28 (with damping), E = beta^2 W + beta Q + S + U / beta^2. [J]"""
    t_c = load.cycle_time_s
    k = copper_coefficient_w_a2(cm.R_pp) / cm.k_t1**2  # P_Cu = k M^2 with the linear model
    c = rotor_torque(load, 1.0, J_m, b_m)
    w, A = load.omega_l, load.A
    # iron losses split by their growth in beta: k_f2 (omega_m)^2 -> W, k_f1 |omega_m| -> Q
    W = float(cycle_integral(k * c * c + c * w + iron_loss_w(w, 0.0, cm.k_f2), t_c))
    Q = float(cycle_integral(iron_loss_w(w, cm.k_f1, 0.0), t_c))
    S = float(cycle_integral(A * w + 2.0 * k * c * A, t_c))
    U = float(cycle_integral(k * A * A, t_c))
    return W, Q, S, U


def quartic_root(W: float, Q: float, U: float) -> float:
    """Positive root of 2 W beta^4 + Q beta^3 - 2 U = 0 (eq. 4.29); nan when none is unique."""
    if not (W > 0.0 and Q >= 0.0 and U > 0.0):
        return float("nan")
    roots = np.roots([2.0 * W, Q, 0.0, 0.0, -2.0 * U])
    real = roots[(np.abs(roots.imag) <= 1e-9 * np.abs(roots)) & (roots.real > 0.0)].real
    if real.size != 1:  # 2 W b^4 + Q b^3 increases on b > 0 from 0: exactly one positive root
        return float("nan")
    # one Newton step polishes np.roots' companion-matrix result
    b = float(real[0])
    f = 2 * W * b**4 + Q * b**3 - 2 * U
    return b - f / (8 * W * b**3 + 3 * Q * b**2)


# --------------------------------------------------------------------------- energy models
@dataclass(frozen=True)
class CurrentModel:
    """Torque-current (sec. 3.3) and loss coefficients (sec. 3.4) used for an energy objective (sec. 4.3.2).

    ``kind`` is ``"quadratic"`` (k_t1, k_t2 with k_f1, k_f2) or ``"linear"`` (k_t, k_t2 = 0,
    with k_f1_linear, k_f2_linear). Inverter coefficients are 0 unless ``with_inverter``.
    [N m/A], [N m/A^2], [ohm], [W s/rad], [W s^2/rad^2], [W], [W/A], [W/A^2]
    """

    kind: Literal["quadratic", "linear"]
    k_t1: float
    k_t2: float
    R_pp: float
    k_f1: float
    k_f2: float
    with_inverter: bool = False
    k_i0: float = 0.0
    k_i1: float = 0.0
    k_i2: float = 0.0

    @property
    def m_sat_nm(self) -> float:
        """Saturation torque of the model (inf when k_t2 >= 0). [N m]"""
        return float(saturation_torque_nm(self.k_t1, self.k_t2))


def current_model(
    motor: MotorModel, kind: Literal["quadratic", "linear"], with_inverter: bool = False
) -> tuple[CurrentModel | None, str]:
    """The energy coefficients of a motor (secs. 4.3.2-4.3.3), or None with the reason they are unavailable.

    Honours ``motor.skipped`` (``motor_energy``, ``total_energy``) and never fills a missing
    coefficient with a default.
    """
    analysis = "total_energy" if with_inverter else "motor_energy"
    if not motor.supports(analysis):
        return None, f"{analysis}: {motor.skipped[analysis]}"
    if motor.J_m_kg_m2 is None:
        return None, f"{analysis}: rotor inertia J_m missing"
    if kind == "quadratic":
        values = {
            "k_t1": motor.k_t1,
            "k_t2": motor.k_t2,
            "R_pp_ohm": motor.R_pp_ohm,
            "k_f1": motor.k_f1,
            "k_f2": motor.k_f2,
        }
    else:
        values = {
            "k_t_nm_a": motor.k_t_nm_a,
            "R_pp_ohm": motor.R_pp_ohm,
            "k_f1_linear": motor.k_f1_linear,
            "k_f2_linear": motor.k_f2_linear,
        }
    missing = [k for k, v in values.items() if v is None]
    if missing:
        return None, f"{analysis} ({kind} torque-current model): missing {', '.join(missing)}"
    inv = motor.inverter
    if with_inverter and inv is None:
        return None, f"{analysis}: no matched inverter"
    if with_inverter and not inv.has_losses:  # issue 18: a drive row with ratings only
        return None, f"{analysis}: not checked: no loss data for inverter {inv.name}"
    if kind == "quadratic":
        k1, k2, kf1, kf2 = motor.k_t1, motor.k_t2, motor.k_f1, motor.k_f2
    else:
        k1, k2, kf1, kf2 = motor.k_t_nm_a, 0.0, motor.k_f1_linear, motor.k_f2_linear
    cm = CurrentModel(kind, float(k1), float(k2), float(motor.R_pp_ohm), float(kf1), float(kf2))
    if with_inverter:
        cm = CurrentModel(
            kind, cm.k_t1, cm.k_t2, cm.R_pp, cm.k_f1, cm.k_f2, True, inv.k_i0_w, inv.k_i1_w_a, inv.k_i2_w_a2
        )
    return cm, ""


def cycle_energy(
    load: GearboxLoad, M: np.ndarray, beta: np.ndarray | float, cm: CurrentModel, current: np.ndarray | None = None
) -> np.ndarray:
    """Energy per cycle for motor torques M (candidates x samples) at gear ratios beta. [J]

    E = int (M omega_m + P_Cu + P_Fe [+ P_inv]) dt with omega_m = beta omega_l (eqs. 4.6-4.7):
    t_c times the cycle-mean powers of ``electrical.losses.geared_mean_power`` (the sweep's
    function too; equal to the integral of ``power_components`` per sample, to rounding).
    Where |M| exceeds the saturation torque at some sample the energy is undefined and NaN
    is returned for that candidate (``electrical.losses.undefined_beyond_saturation``, the
    policy stated there). ``current``: ``current_from_torque(M, cm.k_t1, cm.k_t2)`` (eq. 3.20)
    when the caller already has it (the same numbers, bit for bit).
    """
    inverter = (cm.k_i0, cm.k_i1, cm.k_i2) if cm.with_inverter else None
    pc = geared_mean_power(M, beta, load.omega_l, cm.k_t1, cm.k_t2, cm.R_pp, cm.k_f1, cm.k_f2, inverter, current)
    energy = (pc.p_el_tot_w if cm.with_inverter else pc.p_el_w) * load.cycle_time_s  # eqs. 4.6-4.7
    return undefined_beyond_saturation(energy, np.max(np.abs(M), axis=-1), cm.m_sat_nm)


def ideal_torque(load: GearboxLoad, motor: MotorModel, beta: np.ndarray | float) -> np.ndarray:
    """M(beta, t) behind an ideal gearbox (eq. 4.15) through ``selection.torque.motor_torque``. [N m]"""
    if motor.J_m_kg_m2 is None:
        raise ValueError(f"motor {motor.name}: rotor inertia J_m missing")
    return motor_torque(load, beta, motor.J_m_kg_m2, 0.0, 1.0, motor.b_m)


def objective_curve(load: GearboxLoad, motor: MotorModel, objective: str, betas: np.ndarray) -> np.ndarray:
    """Objective against gear ratio for one motor, ideal gearbox (for the charts, Fig. 4.6).

    Parameters
    ----------
    load : GearboxLoad
        Gearbox-output load of the axis (eq. 4.3).
    motor : MotorModel
        The characterised motor (J_m, b_m; the energies need its current model).
    objective : {"rms_torque", "motor_energy", "motor_energy_linear", "total_energy", "peak_torque"}
        ``motor_energy`` uses the quadratic torque-current model, ``motor_energy_linear`` the
        linear one.
    betas : ndarray
        Gear ratios, > 0.

    Returns
    -------
    ndarray
        Same shape as ``betas``: M_rms or max |M| [N m], or the energy per cycle [J]; NaN
        where the energy is undefined (torque beyond the saturation of the quadratic model).

    Raises
    ------
    ValueError
        Unknown objective, or the motor lacks the data (the message says which).
    """
    betas = np.asarray(betas, dtype=float)
    flat = betas.reshape(-1, 1)
    M = ideal_torque(load, motor, flat)
    if objective == "rms_torque":
        out = cycle_rms(M)
    elif objective == "peak_torque":
        out = np.max(np.abs(M), axis=-1)
    elif objective in ("motor_energy", "motor_energy_linear", "total_energy"):
        kind = "linear" if objective == "motor_energy_linear" else "quadratic"
        cm, reason = current_model(motor, kind, with_inverter=objective == "total_energy")
        if cm is None:
            raise ValueError(f"motor {motor.name}: {reason}")
        out = cycle_energy(load, M, flat, cm)
    else:
        raise ValueError(f"unknown objective {objective!r}; expected one of {', '.join(CURVE_OBJECTIVES)}")
    return out.reshape(betas.shape)
