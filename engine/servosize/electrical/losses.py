"""Loss model of motor and inverter (thesis sec. 3.4, eqs. 3.27-3.41) and the electric power.

P_el,tot = M omega + P_Cu + P_Fe + P_inv (eqs. 3.1, 3.32), with
P_Cu = 1.5 R_pp I^2 (eq. 3.28), P_Fe = k_f1 |omega| + k_f2 omega^2 (eqs. 3.29-3.31),
P_inv = k_i0 + k_i1 |I| + k_i2 I^2 (eq. 3.27). Energies per cycle: eqs. 4.6 (total) and
4.7 (motor). Everything SI: the iron-loss coefficients are [W s/rad] and [W s^2/rad^2];
the thesis tables give them per rpm, converted only at the edges (``RPM``).

The functions broadcast: candidate arrays of shape (P, 1) against samples of shape (N,).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from servosize.electrical.torque_current import current_from_torque
from servosize.numerics import cycle_integral

if TYPE_CHECKING:
    from servosize.electrical.motor_model import MotorModel

ArrayLike = float | np.ndarray

RPM = 2.0 * math.pi / 60.0
"""One revolution per minute in rad/s: omega = n * RPM. [rad/s]"""


class MissingMotorData(ValueError):
    """The motor model lacks data a computation needs (see ``MotorModel.skipped``)."""


# --------------------------------------------------------------------------- pure losses
def copper_loss_w(I: ArrayLike, R_pp: ArrayLike) -> np.ndarray:
    """Winding (copper) losses, eq. 3.28: P_Cu = 1.5 R_pp I^2.

    Parameters
    ----------
    I : float or ndarray
        RMS phase current. [A]
    R_pp : float or ndarray
        Phase-to-phase winding resistance (the thesis' R; 1.5 R_pp = 3 R_ph). [ohm]

    Returns
    -------
    ndarray
        Copper losses. [W]
    """
    i = np.asarray(I, dtype=float)
    return 1.5 * np.asarray(R_pp, dtype=float) * i * i


def iron_loss_w(omega: ArrayLike, k_f1: ArrayLike, k_f2: ArrayLike) -> np.ndarray:
    """Iron losses, eqs. 3.29-3.30: P_Fe = k_f1 |omega| + k_f2 omega^2.

    Parameters
    ----------
    omega : float or ndarray
        Motor speed. [rad/s]
    k_f1 : float or ndarray
        Hysteresis coefficient. [W s/rad]
    k_f2 : float or ndarray
        Eddy-current coefficient. [W s^2/rad^2]

    Returns
    -------
    ndarray
        Iron losses. [W]
    """
    w = np.asarray(omega, dtype=float)
    return np.asarray(k_f1, dtype=float) * np.abs(w) + np.asarray(k_f2, dtype=float) * w * w


def inverter_loss_w(I: ArrayLike, k_i0: ArrayLike, k_i1: ArrayLike, k_i2: ArrayLike) -> np.ndarray:
    """Inverter losses, eq. 3.27: P_inv = k_i0 + k_i1 |I| + k_i2 I^2.

    Parameters
    ----------
    I : float or ndarray
        RMS motor current. [A]
    k_i0, k_i1, k_i2 : float or ndarray
        Coefficients at the switching frequency. [W], [W/A], [W/A^2]

    Returns
    -------
    ndarray
        Inverter losses. [W]
    """
    i = np.asarray(I, dtype=float)
    return (
        np.asarray(k_i0, dtype=float)
        + np.asarray(k_i1, dtype=float) * np.abs(i)
        + np.asarray(k_i2, dtype=float) * i * i
    )


# --------------------------------------------------------------------------- coefficient fit
@dataclass(frozen=True)
class IronLossFit:
    """Iron-loss coefficients from the continuous-duty curve (sec. 3.4.3).

    Attributes
    ----------
    method : str
        ``"three_point"`` (eq. 3.40, stall + rated + (M_2, n_2)) or ``"two_point"``
        (eq. 3.41, k_f2 = 0).
    p_loss_star_w : float
        Admissible continuous losses P*_loss = 1.5 R_pp I'_0^2 (eq. 3.38). [W]
    k_f1 : float
        [W s/rad]
    k_f2 : float
        [W s^2/rad^2]
    """

    method: str
    p_loss_star_w: float
    k_f1: float
    k_f2: float

    @property
    def k_f1_w_rpm(self) -> float:
        """k_f1 per rpm, as the thesis tables give it. [W/rpm]"""
        return self.k_f1 * RPM

    @property
    def k_f2_w_rpm2(self) -> float:
        """k_f2 per rpm^2, as the thesis tables give it. [W/rpm^2]"""
        return self.k_f2 * RPM * RPM


def fit_iron_losses(
    R_pp: float,
    I_0: float,
    I_n: float,
    omega_n: float,
    I_2: float | None = None,
    omega_2: float | None = None,
) -> IronLossFit:
    """Iron-loss coefficients from stationary points of the continuous-duty curve (sec. 3.4.3).

    Along the continuous-duty curve the motor losses equal the admissible dissipation,
    P*_loss = 1.5 R I'_0^2 (eqs. 3.36, 3.38). At the rated point and, if given, at a third
    point (M_2, n_2) this gives (eq. 3.39)
    ``1.5 R (I'_0^2 - I'_k^2) = k_f1 omega_k + k_f2 omega_k^2``, k = n, 2.

    Parameters
    ----------
    R_pp : float
        Phase-to-phase resistance. [ohm]
    I_0, I_n : float
        Currents of the stall and rated points, I' = g^-1(M) of the torque-current model
        in use (eqs. 3.21, 3.22). [A]
    omega_n : float
        Rated speed, > 0. [rad/s]
    I_2, omega_2 : float, optional
        Current and speed of the third point; both or neither. [A], [rad/s]

    Returns
    -------
    IronLossFit

    Notes
    -----
    Three points: the 2 x 2 system of eq. 3.39 solved as
    ``k_f2 = (D_n/omega_n - D_2/omega_2) / (omega_n - omega_2)``, ``k_f1 = D_n/omega_n - k_f2 omega_n``
    with ``D_k = 1.5 R (I'_0^2 - I'_k^2)``. The k_f1 of eq. 3.40 as printed agrees with this;
    its k_f2 has ``n_n`` where ``n_2`` belongs in the denominator of the last term (as
    printed it even gives the wrong sign); the solution above reproduces Table 3.3.
    Two points (eq. 3.41): ``k_f1 = 1.5 R (I'_0^2 - I'_n^2) / omega_n``, ``k_f2 = 0``.
    """
    p_star = 1.5 * R_pp * I_0 * I_0
    d_n = 1.5 * R_pp * (I_0 * I_0 - I_n * I_n)
    if I_2 is None or omega_2 is None:
        return IronLossFit("two_point", p_star, d_n / omega_n, 0.0)
    if omega_2 <= 0.0 or omega_2 == omega_n:
        raise ValueError("the third point needs a speed > 0 distinct from the rated speed")
    d_2 = 1.5 * R_pp * (I_0 * I_0 - I_2 * I_2)
    k_f2 = (d_n / omega_n - d_2 / omega_2) / (omega_n - omega_2)
    k_f1 = d_n / omega_n - k_f2 * omega_n
    return IronLossFit("three_point", p_star, k_f1, k_f2)


# --------------------------------------------------------------------------- power and energy
@dataclass(frozen=True)
class PowerComponents:
    """Instantaneous powers of eqs. 3.1 / 3.32, broadcast shape of the inputs. [W]

    Attributes
    ----------
    current_a : ndarray
        RMS current magnitude |I| = g^-1(M). [A]
    p_mech_w : ndarray
        Mechanical power M omega (negative when braking). [W]
    p_cu_w, p_fe_w : ndarray
        Copper and iron losses. [W]
    p_inv_w : ndarray or None
        Inverter losses; None when the motor has no matched inverter. [W]
    """

    current_a: np.ndarray
    p_mech_w: np.ndarray
    p_cu_w: np.ndarray
    p_fe_w: np.ndarray
    p_inv_w: np.ndarray | None

    @property
    def p_loss_w(self) -> np.ndarray:
        """Motor losses P_Cu + P_Fe (eq. 3.31). [W]"""
        return self.p_cu_w + self.p_fe_w

    @property
    def p_el_w(self) -> np.ndarray:
        """Electric power into the motor, P_m + P_Cu + P_Fe (eqs. 3.45, 5.7). [W]"""
        return self.p_mech_w + self.p_cu_w + self.p_fe_w

    @property
    def p_el_tot_w(self) -> np.ndarray | None:
        """Electric power into motor and inverter, eq. 3.32; None without an inverter. [W]"""
        if self.p_inv_w is None:
            return None
        return self.p_el_w + self.p_inv_w


def _need(model: MotorModel, names: tuple[str, ...], purpose: str) -> None:
    missing = [n for n in names if getattr(model, n) is None]
    if missing:
        raise MissingMotorData(f"motor {model.name}: {purpose} needs {', '.join(missing)}")


def electric_power(M: ArrayLike, omega: ArrayLike, model: MotorModel) -> PowerComponents:
    """Electric power and its components for a motor working at (M, omega), eq. 3.32.

    Uses the quadratic torque-current model (``k_t1, k_t2``) and the iron-loss coefficients
    consistent with it (``k_f1, k_f2``), and the matched inverter when there is one.

    Parameters
    ----------
    M : float or ndarray
        Motor torque. [N m]
    omega : float or ndarray
        Motor speed, broadcastable with ``M``. [rad/s]
    model : MotorModel
        The characterised motor.

    Returns
    -------
    PowerComponents

    Raises
    ------
    MissingMotorData
        When the model lacks k_t1, k_t2, R_pp, k_f1 or k_f2 (then ``motor_energy`` is in
        ``model.skipped``).
    """
    _need(model, ("k_t1", "k_t2", "R_pp_ohm", "k_f1", "k_f2"), "the electric power")
    M = np.asarray(M, dtype=float)
    omega = np.asarray(omega, dtype=float)
    current = current_from_torque(M, model.k_t1, model.k_t2)  # eq. 3.20
    p_inv = None
    if model.inverter is not None:
        inv = model.inverter
        p_inv = inverter_loss_w(current, inv.k_i0_w, inv.k_i1_w_a, inv.k_i2_w_a2)  # eq. 3.27
    return PowerComponents(
        current_a=current,
        p_mech_w=M * omega,
        p_cu_w=copper_loss_w(current, model.R_pp_ohm),  # eq. 3.28
        p_fe_w=iron_loss_w(omega, model.k_f1, model.k_f2),  # eqs. 3.29-3.30
        p_inv_w=p_inv,
    )


def cycle_energy_j(power_w: np.ndarray, cycle_time_s: float, axis: int = -1) -> np.ndarray:
    """Energy over one periodic cycle of uniform samples (eqs. 4.6, 4.7): int_0^t_c P dt. [J]

    The samples follow ``numerics.cycle_times`` (end point excluded); the rectangle rule
    is the periodic trapezoidal rule there.
    """
    return cycle_integral(np.asarray(power_w, dtype=float), cycle_time_s, axis=axis)
