"""Motor torque behind a gearbox, vectorised over candidates and time samples.

Shared by the discrete method, the exact sweep, the continuous method and the profiles of
the selected pair, so that every route computes the same number.
"""

from __future__ import annotations

import numpy as np

from servosize.mechanics.gearbox_load import GearboxLoad


def motor_torque(
    load: GearboxLoad,
    beta: np.ndarray | float,
    J_m: np.ndarray | float,
    J_r: np.ndarray | float = 0.0,
    eta: np.ndarray | float = 1.0,
    b_m: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Motor torque M(t) of eq. 4.1 with the efficiency switch of eq. 4.2.

    M = beta [(J_m + J_r) omega_dot_l + b_m omega_l] + A / (beta eta_hat), where
    eta_hat = eta when A omega_l > 0 (direct flow) and 1/eta otherwise (inverse flow).
    The flow direction depends on the load only, not on the candidate.

    Parameters
    ----------
    load : GearboxLoad
        Gearbox-output load, N samples.
    beta : float or ndarray
        Gear ratio (input / output speed). Candidate arrays broadcast against the samples:
        give them shape (P, 1) for P candidates.
    J_m : float or ndarray
        Motor rotor inertia. [kg m^2]
    J_r : float or ndarray
        Gearbox inertia reflected to the motor shaft. [kg m^2]
    eta : float or ndarray
        Gearbox efficiency (eta_dir = eta_inv, eq. 4.2).
    b_m : float or ndarray
        Motor viscous damping (eq. 2.39). [N m s/rad]

    Returns
    -------
    ndarray
        M(t), shape broadcast of the candidates with (N,). [N m]
    """
    beta = np.asarray(beta, dtype=float)
    eta = np.asarray(eta, dtype=float)
    direct = load.direct_flow
    # eq. 4.2: A/(beta eta_hat) is A/(beta eta) in direct flow and A eta/beta in inverse flow
    transmitted = np.where(direct, load.A / eta, load.A * eta) / beta
    return beta * ((np.asarray(J_m) + np.asarray(J_r)) * load.omega_dot_l + np.asarray(b_m) * load.omega_l) + (
        transmitted
    )
