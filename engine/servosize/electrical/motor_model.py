"""The electrical model of one catalog motor, built from datasheet values only (chapter 3).

``MotorModel`` is what the selection methods consume. A field is ``None`` when the
datasheet lacks what it needs; ``skipped`` then says which analyses cannot be served and
why, and the selection skips exactly those for this motor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from servosize.spec import MotorSpec

# Analyses a motor may or may not support, by the data it has.
ANALYSES = ("rms_torque", "peak_torque", "speed", "motor_energy", "total_energy")


@dataclass(frozen=True)
class InverterModel:
    """The inverter matched to a motor (sec. 5.6.1) at the project's switching frequency.

    P_inv = k_i0 + k_i1 |I| + k_i2 I^2 (eq. 3.27). [W], [W/A], [W/A^2]; I_max [A] RMS.
    """

    name: str
    I_max_a: float | None
    f_s_hz: float
    k_i0_w: float
    k_i1_w_a: float
    k_i2_w_a2: float


@dataclass(frozen=True)
class MotorModel:
    """One motor, SI.

    Attributes
    ----------
    name : str
        Catalog name.
    J_m_kg_m2 : float or None
        Rotor inertia. [kg m^2]
    M_n_nm, M_max_nm : float or None
        Rated (continuous) and peak torque. [N m]
    omega_n_rad_s, omega_max_rad_s : float or None
        Rated and maximum speed. [rad/s]
    I_max_a : float or None
        Peak current, RMS. [A]
    k_t_nm_a : float or None
        Linear torque constant, M = k_t I (eq. 3.15). [N m/A]
    k_t1, k_t2 : float or None
        Quadratic model |M| = k_t1 |I| + k_t2 I^2 (eq. 3.18). [N m/A], [N m/A^2]
    R_pp_ohm : float or None
        Phase-to-phase resistance; P_Cu = 1.5 R_pp I^2 (eq. 3.28). [ohm]
    k_f1, k_f2 : float or None
        Iron losses P_Fe = k_f1 |omega| + k_f2 omega^2 (eqs. 3.29-3.30), coefficients
        consistent with the quadratic torque-current model. [W s/rad], [W s^2/rad^2]
    k_f1_linear, k_f2_linear : float or None
        The same coefficients consistent with the linear torque-current model.
    b_m : float
        Viscous damping (eq. 2.39); catalogs do not give it, 0 by default. [N m s/rad]
    M_sat_nm : float or None
        Torque at the vertex of the quadratic model when k_t2 < 0: no current gives more
        (a saturation limit). None when k_t2 >= 0. [N m]
    inverter : InverterModel or None
        Matched inverter (sec. 5.6.1).
    skipped : dict of str to str
        Analysis name (see ``ANALYSES``) -> why it cannot be run for this motor.
    spec : MotorSpec or None
        The catalog row it was built from.
    """

    name: str
    J_m_kg_m2: float | None = None
    M_n_nm: float | None = None
    M_max_nm: float | None = None
    omega_n_rad_s: float | None = None
    omega_max_rad_s: float | None = None
    I_max_a: float | None = None
    k_t_nm_a: float | None = None
    k_t1: float | None = None
    k_t2: float | None = None
    R_pp_ohm: float | None = None
    k_f1: float | None = None
    k_f2: float | None = None
    k_f1_linear: float | None = None
    k_f2_linear: float | None = None
    b_m: float = 0.0
    M_sat_nm: float | None = None
    inverter: InverterModel | None = None
    skipped: dict[str, str] = field(default_factory=dict)
    spec: MotorSpec | None = None

    def supports(self, analysis: str) -> bool:
        """True when the motor has the data ``analysis`` needs."""
        return analysis not in self.skipped
