"""Motor efficiency, eq. 3.46, and its map over the operating range (figs. 3.10, 3.11)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from servosize.electrical.losses import electric_power

if TYPE_CHECKING:
    from servosize.electrical.motor_model import MotorModel

ArrayLike = float | np.ndarray


def efficiency(M: ArrayLike, omega: ArrayLike, model: MotorModel) -> np.ndarray:
    """Motor efficiency at (M, omega), eq. 3.46 (inverter excluded, as in eq. 3.45).

    Motoring (P_m = M omega > 0): eta = P_m / (P_m + P_Cu + P_Fe), in (0, 1).
    Generating (P_m < 0): eta = P_el / P_m, the electric power returned per mechanical
    power absorbed, when the motor does return power (P_el < 0); 0 when its losses eat the
    whole braking power. Standstill or zero torque (P_m = 0): 0.

    Parameters
    ----------
    M : float or ndarray
        Torque. [N m]
    omega : float or ndarray
        Speed, broadcastable with ``M``. [rad/s]
    model : MotorModel
        Needs k_t1, k_t2, R_pp, k_f1, k_f2 (else ``MissingMotorData``).

    Returns
    -------
    ndarray
        Efficiency in [0, 1). [-]
    """
    p = electric_power(M, omega, model)
    p_m = p.p_mech_w
    p_el = p.p_el_w
    motoring = p_m > 0.0
    generating = (p_m < 0.0) & (p_el < 0.0)
    safe_el = np.where(motoring, p_el, 1.0)
    safe_m = np.where(generating, p_m, 1.0)
    return np.where(motoring, p_m / safe_el, np.where(generating, p_el / safe_m, 0.0))


def efficiency_at_rated(model: MotorModel) -> float | None:
    """Efficiency at the rated point (M_n, omega_n), eq. 3.46; None when data lack. [-]"""
    needed = (model.M_n_nm, model.omega_n_rad_s, model.k_t1, model.k_t2, model.R_pp_ohm, model.k_f1, model.k_f2)
    if any(v is None for v in needed):
        return None
    return float(efficiency(model.M_n_nm, model.omega_n_rad_s, model))
