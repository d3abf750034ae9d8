"""Discrete method, ideal gearbox (selection.discrete), against thesis sec. 4.3 and brute force."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from servosize.electrical import RPM, InverterModel, MotorModel, characterise
from servosize.mechanics.gearbox_load import GearboxLoad
from servosize.numerics import cycle_rms
from servosize.selection import discrete as dm
from servosize.selection.discrete import discrete_selection, objective_curve
from servosize.selection.torque import motor_torque
from servosize.spec import MotorSpec, Settings
from servosize.workbook.json_writer import discrete_json

# the bundled copy of shared/data/thesis/elau-sh-motors.csv (thesis Tables 4.2 + 5.1, copied unchanged)
THESIS = Path(__file__).resolve().parents[1] / "catalogs" / "thesis-elau-sh.csv"
J_L = 1.247e-3  # A_rms / omega_dot_rms of the case study, sec. 4.3.4 (beta*_M3^2 J_m3 = 9.6467^2 * 0.134e-4)
NU = 8.2e4  # load factor of the case study, sec. 4.3.4 [W/s]
T_C, T_RISE, N = 0.12, 0.06, 2000

# Table 4.3: beta*_Mrms and M_rms(beta*_Mrms) as printed; M12's printed 10.02 N m breaks
# M_rms^2 = nu J_m (sqrt(8.2e4 * 12.68e-4) = 10.197): the digits are swapped, 10.20 is tested
# (docs/errata.md, E5).
TABLE_4_3 = {
    "M3": (9.6467, "1.05"),
    "M5": (5.5149, "1.83"),
    "M6": (4.6368, "2.18"),
    "M8": (2.3234, "4.36"),
    "M9": (1.9679, "5.14"),
    "M10": (1.7190, "5.89"),
    "M11": (1.2972, "7.80"),
    "M12": (0.9917, "10.20"),
    "M13": (0.8337, "12.14"),
    "M14": (0.7254, "13.95"),
    "M16": (0.3109, "32.54"),
    "M17": (0.2562, "39.50"),
}
INFEASIBLE = {"M1", "M2", "M4", "M7", "M15"}  # sec. 4.3.4, Fig. 4.4


def _half_unit(printed: str) -> float:
    """Half a unit in the last printed digit: the rounding tolerance of a printed value."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


def case_load(make_inertia_load, nu: float = NU) -> GearboxLoad:
    """Pure inertia J_L, cycloidal rise then dwell, stroke scaled so nu is exactly ``nu``.

    nu = 4 J_L omega_dot_rms^2 for a pure inertia (eq. 4.11 with A = J_L omega_dot), so it
    scales with the stroke squared.
    """
    unit = make_inertia_load(J_L, 1.0, T_RISE, T_C, N)
    return make_inertia_load(J_L, float(np.sqrt(nu / unit.moments().nu_w_per_s)), T_RISE, T_C, N)


def thesis_motors() -> list[MotorModel]:
    """Table 4.2 (M_n, n_n, J_m) with Table 5.1 (k_t1, k_t2, k_f1) through ``characterise``."""
    motors = []
    with THESIS.open() as fh:
        for r in csv.DictReader(fh):
            spec = MotorSpec(
                name=r["Index"],
                M_n_nm=float(r["M_n [N m]"]),
                omega_n_rad_s=float(r["n_n [rpm]"]) * RPM,
                J_m_kg_m2=float(r["J_m [kg cm^2]"]) * 1e-4,
                k_t1=float(r["k_t1 [N m/A]"]),
                k_t2=float(r["k_t2 [N m/A^2]"]),
                k_f1=float(r["k_f1 [W/rpm]"]) / RPM,
            )
            motors.append(characterise(spec, [], 10e3))
    return motors


def energy_load(make_inertia_load) -> GearboxLoad:
    """The case-study inertia plus viscous friction and a gravity-like torque (no symmetry)."""
    base = case_load(make_inertia_load)
    A = base.A + 0.02 * base.omega_l + 0.8 * np.sin(2 * np.pi * base.t_s / T_C) + 0.3
    return GearboxLoad(base.t_s, base.cycle_time_s, base.theta_l, base.omega_l, base.omega_dot_l, A)


INVERTER = InverterModel("inv", I_max_a=30.0, f_s_hz=10e3, k_i0_w=5.0, k_i1_w_a=1.2, k_i2_w_a2=0.3)


def energy_motors(iron: bool = True) -> list[MotorModel]:
    """Thesis motors with a made-up resistance R_pp = 8 / M_n ohm, both current models, an inverter."""
    out = []
    for m in thesis_motors():
        kf1 = m.k_f1 if iron else 0.0
        out.append(
            MotorModel(
                name=m.name,
                J_m_kg_m2=m.J_m_kg_m2,
                M_n_nm=m.M_n_nm,
                k_t_nm_a=m.k_t1,
                k_t1=m.k_t1,
                k_t2=m.k_t2,
                R_pp_ohm=8.0 / m.M_n_nm,
                k_f1=kf1,
                k_f2=0.0,
                k_f1_linear=kf1,
                k_f2_linear=0.0,
                inverter=INVERTER,
            )
        )
    return out


def brute_force(f, lo: float, hi: float) -> tuple[float, float]:
    """Dense log scan, then a finer scan around the best point (resolution < 1e-4 relative)."""
    grid = np.geomspace(lo, hi, 1201)
    v = f(grid)
    i = int(np.nanargmin(v))
    fine = np.geomspace(grid[max(i - 2, 0)], grid[min(i + 2, grid.size - 1)], 1201)
    vf = f(fine)
    j = int(np.nanargmin(vf))
    return float(fine[j]), float(vf[j])


# --------------------------------------------------------------------------- case study
# both routes of the 1-D problems (dm.DISCRETE_SOLVERS): every physics check below holds for each
@pytest.fixture(scope="module", params=["fast", "ipopt"])
def case_entries(request):
    from conftest import inertia_cycloidal_load

    load = case_load(inertia_cycloidal_load)
    entries = discrete_selection(load, thesis_motors(), Settings(), method=request.param)
    return load, {e.motor: e for e in entries}


def test_case_load_moments(case_entries):
    load, _ = case_entries
    mom = load.moments()
    assert mom.nu_w_per_s == pytest.approx(NU, rel=1e-12)
    assert mom.a_rms_nm / mom.omega_dot_rms_rad_s2 == pytest.approx(J_L, rel=1e-12)


def test_case_study_feasibility_set(case_entries):
    _, entries = case_entries
    assert {name for name, e in entries.items() if not e.feasible} == INFEASIBLE  # sec. 4.3.4
    for name in INFEASIBLE:
        e = entries[name]
        assert e.beta_min is None and e.beta_max is None
        assert e.epsilon_w_per_s <= NU
        assert any("infeasible" in m for m in e.messages)


@pytest.mark.parametrize("name", sorted(TABLE_4_3))
def test_case_study_table_4_3_rms(case_entries, name):
    _, entries = case_entries
    beta_printed, m_printed = TABLE_4_3[name]
    e = entries[name]
    assert e.feasible
    assert e.beta_rms == pytest.approx(beta_printed, rel=1e-4)  # Table 4.3, 5 significant digits
    assert e.m_rms_nm == pytest.approx(np.sqrt(NU * thesis_by_name()[name].J_m_kg_m2), rel=1e-9)  # eq. 4.12 at 4.13
    # nu is printed as 8.2e4 (two digits: +-0.61 %), so M_rms = sqrt(nu J_m) is known to +-0.31 %
    assert e.m_rms_nm == pytest.approx(float(m_printed), rel=0.0031, abs=_half_unit(m_printed))
    assert e.beta_min < e.beta_rms < e.beta_max
    # the energies need R, which the thesis does not give: null, with the reason
    assert e.e_mot_j is None and e.e_tot_j is None
    assert any("R_pp" in m for m in e.messages)
    rms = [s.report for s in e.solver if s.objective == "rms_torque"]
    assert len(rms) == 1 and rms[0].ok
    assert rms[0].termination == "Solve_Succeeded" or rms[0].route == "fast"


NU_TABLE = 8.21065e4
"""The load factor behind Table 4.3's M_rms column. Each printed M_rms (3-4 digits) bounds
nu = M_rms^2 / J_m to an interval; the intervals of M8 [82106, 82483], M16 [82056, 82107],
M17 [82097, 82139] and M13 [82085, 82220] intersect in [82106, 82107], and all twelve
(with M12 = 10.20) contain 8.21065e4, which rounds to the printed 8.2e4."""


def test_case_study_m_rms_column_to_the_printed_digit(make_inertia_load):
    """With nu = NU_TABLE every printed M_rms of Table 4.3 is reproduced to half a unit of its last digit."""
    load = case_load(make_inertia_load, NU_TABLE)
    entries = {e.motor: e for e in discrete_selection(load, thesis_motors(), Settings())}
    assert {n for n, e in entries.items() if not e.feasible} == INFEASIBLE
    for name, (beta_printed, m_printed) in TABLE_4_3.items():
        assert entries[name].m_rms_nm == pytest.approx(float(m_printed), abs=_half_unit(m_printed)), name
        assert entries[name].beta_rms == pytest.approx(beta_printed, rel=1e-4), name


def thesis_by_name() -> dict[str, MotorModel]:
    return {m.name: m for m in thesis_motors()}


def test_admissible_range_is_the_rms_limit(case_entries):
    """Derived range (eq. 4.10): M_rms(beta_min) = M_rms(beta_max) = M_n, centred in log on eq. 4.13."""
    load, entries = case_entries
    for m in thesis_motors():
        e = entries[m.name]
        if not e.feasible:
            continue
        m_rms = cycle_rms(motor_torque(load, np.array([[e.beta_min], [e.beta_max]]), m.J_m_kg_m2))
        np.testing.assert_allclose(m_rms, m.M_n_nm, rtol=1e-10)
        assert e.beta_min * e.beta_max == pytest.approx(e.beta_rms**2, rel=1e-8)


def test_m3_range_against_table_4_3(make_inertia_load):
    """Sec. 4.3.4 prints 9.41 < beta < 9.89 for M3.

    M3's epsilon exceeds nu by 0.3 %, so its range depends strongly on nu, printed with two
    digits (8.2e4): nu = 8.2e4 exactly gives 9.10..10.22. Solving for the nu that gives the
    printed beta_min, the derivation must then predict the printed beta_max, and that nu must
    round to the printed 8.2e4. (It is 8.2225e4, not the 8.21065e4 of the M_rms column: the
    range is too sensitive to nu for the thesis' own rounding to agree beyond that.)
    """
    m3 = thesis_by_name()["M3"]
    mom = dm.rms_moments(case_load(make_inertia_load), m3.J_m_kg_m2)

    def beta_min(nu: float) -> float:
        scale = nu / NU  # c, A scale with the stroke: moments with nu
        scaled = dm.RmsMoments(mom.c2 * scale, mom.a2 * scale, mom.ca * scale)
        return dm.admissible_range(scaled, m3.M_n_nm)[0]

    nu_star = brentq(lambda nu: beta_min(nu) - 9.41, 8.0e4, 8.2275e4, xtol=1e-6)
    assert 8.15e4 <= nu_star < 8.25e4
    load = case_load(make_inertia_load, nu_star)
    (e,) = discrete_selection(load, [m3], Settings())
    assert e.beta_min == pytest.approx(9.41, abs=1e-6)
    assert e.beta_max == pytest.approx(9.89, abs=0.005)  # printed to 2 decimals


def test_torque_margin_shrinks_the_range(case_entries):
    load, entries = case_entries
    m3 = thesis_by_name()["M3"]
    (e,) = discrete_selection(load, [m3], Settings(torque_margin=0.01))
    # M3's epsilon exceeds nu by 0.34 %: a 1 % margin (epsilon_lim = eps / 1.01^2) makes it infeasible
    assert entries["M3"].feasible and not e.feasible
    assert e.epsilon_w_per_s == pytest.approx(entries["M3"].epsilon_w_per_s, rel=1e-15)
    assert e.epsilon_limit_w_per_s == pytest.approx(e.epsilon_w_per_s / 1.01**2, rel=1e-12)


def test_peak_torque_pure_inertia_by_hand(case_entries):
    """Pure inertia: M = omega_dot (beta J_m + J_L / beta), minimal at beta = sqrt(J_L / J_m) where
    max |M| = 2 sqrt(J_m J_L) max |omega_dot| (sec. 4.3.5); max |omega_dot| = 2 pi h / t_rise^2."""
    load, entries = case_entries
    wd_max = float(np.max(np.abs(load.omega_dot_l)))
    for m in thesis_motors():
        e = entries[m.name]
        assert e.beta_peak == pytest.approx(np.sqrt(J_L / m.J_m_kg_m2), rel=1e-6)
        assert e.m_peak_nm == pytest.approx(2 * np.sqrt(m.J_m_kg_m2 * J_L) * wd_max, rel=1e-9)


# --------------------------------------------------------------------------- energies
@pytest.fixture(scope="module", params=["fast", "ipopt"])
def energy_case(request):
    from conftest import inertia_cycloidal_load

    load = energy_load(inertia_cycloidal_load)
    motors = energy_motors()
    return load, motors, discrete_selection(load, motors, Settings(), method=request.param)


OBJECTIVES = [
    ("rms_torque", "beta_rms", "m_rms_nm"),
    ("motor_energy", "beta_e_mot", "e_mot_j"),
    ("motor_energy_linear", "beta_e_mot_linear", "e_mot_linear_j"),
    ("total_energy", "beta_e_tot", "e_tot_j"),
    ("peak_torque", "beta_peak", "m_peak_nm"),
]


@pytest.mark.parametrize(("objective", "key_beta", "key_value"), OBJECTIVES)
def test_ipopt_optimum_matches_brute_force(energy_case, objective, key_beta, key_value):
    """Each optimum (Pyomo/Ipopt and the fast route) against a brute-force 1-D scan of the objective: 1e-4 relative."""
    load, motors, entries = energy_case
    checked = 0
    for m, e in zip(motors, entries, strict=True):
        beta = getattr(e, key_beta)
        if beta is None:
            assert not e.feasible and objective in ("motor_energy", "total_energy")
            continue
        lo, hi = (e.beta_min, e.beta_max) if e.feasible else (e.beta_rms / 100, e.beta_rms * 100)
        if objective in ("motor_energy", "total_energy"):  # trimmed by the saturation torque when needed
            assert lo <= beta <= hi

        def f(b, m=m):
            return objective_curve(load, m, objective, b)

        b_scan, f_scan = brute_force(f, lo, hi)
        value = getattr(e, key_value)
        assert value == pytest.approx(float(f(np.array([beta]))[0]), rel=1e-12)
        assert value == pytest.approx(f_scan, rel=1e-4)
        assert value <= f_scan * (1 + 1e-9) + 1e-12  # not worse than the scan
        assert beta == pytest.approx(b_scan, rel=1e-3)  # flat at the optimum: beta to 1e-3
        checked += 1
    assert checked == sum(e.feasible for e in entries) >= 10 or objective not in ("motor_energy", "total_energy")
    assert checked >= 10


def test_linear_energy_is_the_quartic_root(energy_case):
    """eq. 4.29: beta*_Emot (linear model) is the positive root of 2 W b^4 + Q b^3 - 2 U."""
    load, motors, entries = energy_case
    for m, e in zip(motors, entries, strict=True):
        cm, _ = dm.current_model(m, "linear")
        W, Q, _S, U = dm.linear_energy_coefficients(load, m.J_m_kg_m2, m.b_m, cm)
        root = dm.quartic_root(W, Q, U)
        assert 2 * W * root**4 + Q * root**3 - 2 * U == pytest.approx(0.0, abs=1e-12 * U)
        lo, hi = (e.beta_min, e.beta_max) if e.feasible else (e.beta_rms / 100, e.beta_rms * 100)
        assert e.beta_e_mot_linear == pytest.approx(np.clip(root, lo, hi), rel=1e-6)
        # E = b^2 W + b Q + S + U / b^2 is the sampled energy (eq. 4.28)
        b = e.beta_e_mot_linear
        assert b**2 * W + b * Q + _S + U / b**2 == pytest.approx(e.e_mot_linear_j, rel=1e-10)


def test_linear_energy_without_iron_and_damping_is_beta_rms(make_inertia_load):
    """Sec. 4.3.2: with q = 0 and b_m = 0, beta*_Emot = beta*_Mrms (int omega_dot omega dt = 0)."""
    load = energy_load(make_inertia_load)
    entries = discrete_selection(load, energy_motors(iron=False), Settings())
    for m, e in zip(energy_motors(iron=False), entries, strict=True):
        cm, _ = dm.current_model(m, "linear")
        W, Q, _S, U = dm.linear_energy_coefficients(load, m.J_m_kg_m2, 0.0, cm)
        assert Q == 0.0
        # closed forms: the rectangle rule leaves mean(omega_dot omega) ~ 1e-13 of W, not exactly 0
        assert dm.quartic_root(W, Q, U) == pytest.approx(dm.rms_moments(load, m.J_m_kg_m2).beta_star, rel=1e-10)
        # Ipopt's optima (tol 1e-12): the same
        assert e.beta_e_mot_linear == pytest.approx(e.beta_rms, rel=1e-8)


def test_quadratic_model_moves_the_energy_optimum(energy_case):
    """Sec. 4.3.4 (M9): the quadratic model's optimum differs from the linear one; both differ from
    beta*_Mrms once iron losses are in (eq. 4.29, q > 0 lowers the root)."""
    _, _, entries = energy_case
    for e in entries:
        if e.feasible:
            assert e.beta_e_mot_linear < e.beta_rms
            assert abs(e.beta_e_mot - e.beta_e_mot_linear) > 1e-4 * e.beta_e_mot
            assert e.e_tot_j > e.e_mot_j  # inverter losses are positive


def test_saturation_limits_the_energy_range(make_inertia_load):
    """A motor whose quadratic model saturates inside the admissible range: energies only where
    max |M| <= M_sat = -k_t1^2 / (4 k_t2) (eq. 3.20), the curve is NaN beyond."""
    load = energy_load(make_inertia_load)
    base = energy_motors()[4]  # M5
    (e0,) = discrete_selection(load, [base], Settings())
    peak = [np.max(np.abs(dm.ideal_torque(load, base, b))) for b in (e0.beta_min, e0.beta_rms, e0.beta_max)]
    m_sat = 0.5 * (peak[1] + min(peak[0], peak[2]))  # saturates towards the ends of the range
    m = MotorModel(**{**base.__dict__, "k_t2": -(base.k_t1**2) / (4 * m_sat), "name": "M5-sat"})
    (e,) = discrete_selection(load, [m], Settings())
    assert e.feasible and e.beta_e_mot is not None
    assert any("saturation" in msg for msg in e.messages)
    peak_at_opt = np.max(np.abs(dm.ideal_torque(load, m, e.beta_e_mot)))
    assert peak_at_opt <= m_sat
    curve = objective_curve(load, m, "motor_energy", np.array([e.beta_min, e.beta_e_mot, e.beta_max]))
    peaks = [np.max(np.abs(dm.ideal_torque(load, m, b))) for b in (e.beta_min, e.beta_max)]
    assert any(p > m_sat for p in peaks)
    for b, p, v in zip((e.beta_min, e.beta_max), peaks, curve[[0, 2]], strict=True):
        assert np.isnan(v) == (p > m_sat), b


def test_skipped_analyses_are_honoured(make_inertia_load):
    load = energy_load(make_inertia_load)
    base = energy_motors()[8]
    no_inv = MotorModel(**{**base.__dict__, "name": "no-inverter", "inverter": None})
    skipped = MotorModel(**{**base.__dict__, "name": "skipped", "skipped": {"motor_energy": "no R in catalog"}})
    no_j = MotorModel(name="no-J", M_n_nm=5.0)
    e1, e2, e3 = discrete_selection(load, [no_inv, skipped, no_j], Settings())
    assert e1.e_mot_j is not None and e1.e_tot_j is None and any("inverter" in m for m in e1.messages)
    assert e2.e_mot_j is None and any("no R in catalog" in m for m in e2.messages)
    assert e2.m_rms_nm is not None
    assert e3.m_rms_nm is None and e3.beta_peak is None and any("J_m" in m for m in e3.messages)
    assert discrete_json(e3)["feasible"] is False


def test_solver_failure_is_reported_per_motor(make_inertia_load):
    load = energy_load(make_inertia_load)
    motors = energy_motors()[7:10]
    entries = discrete_selection(load, motors, Settings(), solver_options={"max_iter": 1}, method="ipopt")
    for e in entries:
        j = discrete_json(e)
        assert j["beta_rms"] is None and j["beta_e_mot"] is None and j["beta_peak"] is None
        assert j["solver"] and all(not s["ok"] for s in j["solver"])
        assert {s["objective"] for s in j["solver"]} >= {"rms_torque", "motor_energy", "total_energy", "peak_torque"}
        assert any("Maximum_Iterations_Exceeded" in m for m in j["messages"])
        # each failure is attributed to its motor: the joint solve was repeated per motor
        assert all(s["motors"] == 1 for s in j["solver"])


def test_entry_json_has_the_contract_keys(energy_case):
    _, _, entries = energy_case
    contract = [
        "motor", "epsilon_w_s", "feasible", "beta_min", "beta_max", "beta_rms", "m_rms_nm",
        "beta_e_mot", "e_mot_j", "beta_e_tot", "e_tot_j", "beta_peak", "m_peak_nm",
    ]  # fmt: skip
    j = discrete_json(entries[9])
    assert list(j)[: len(contract)] == contract
    assert {"solver", "messages", "beta_e_mot_linear"} <= set(j)
    import json

    json.dumps([discrete_json(e) for e in entries], allow_nan=False)


def test_objective_curve_uses_the_shared_torque(energy_case):
    load, motors, _ = energy_case
    m = motors[9]
    betas = np.array([0.8, 1.5, 3.0])
    M = motor_torque(load, betas[:, None], m.J_m_kg_m2)
    np.testing.assert_allclose(objective_curve(load, m, "rms_torque", betas), cycle_rms(M), rtol=1e-14)
    np.testing.assert_allclose(objective_curve(load, m, "peak_torque", betas), np.abs(M).max(axis=1), rtol=1e-14)
    with pytest.raises(ValueError, match="unknown objective"):
        objective_curve(load, m, "price", betas)
    with pytest.raises(ValueError, match="R_pp"):
        objective_curve(load, thesis_motors()[9], "motor_energy", betas)


# --------------------------------------------------------------------------- shared formulas
def test_torque_parts_add_up_to_motor_torque_bit_for_bit(energy_case):
    from servosize.selection.torque import rotor_torque, torque_parts

    load, motors, _ = energy_case
    betas = np.array([[0.5], [2.0], [7.0]])
    J_m, J_r, eta, b_m = 1.3e-4, 2e-5, 0.93, 1e-3
    M = motor_torque(load, betas, J_m, J_r, eta, b_m)
    parts = torque_parts(load, J_m, J_r, eta, b_m)
    np.testing.assert_array_equal(M, parts.at(betas))
    np.testing.assert_array_equal(parts.c, rotor_torque(load, 1.0, J_m + J_r, b_m))
    np.testing.assert_array_equal(parts.a, np.where(load.direct_flow, load.A / eta, load.A * eta))  # eq. 4.2
    # the ideal-gearbox form of eq. 4.15, M = beta c + A / beta with c = rotor_torque at beta = 1
    c = rotor_torque(load, 1.0, J_m, b_m)
    np.testing.assert_array_equal(motor_torque(load, betas, J_m, 0.0, 1.0, b_m), betas * c + load.A / betas)
    m = motors[9]
    np.testing.assert_array_equal(dm.ideal_torque(load, m, betas), motor_torque(load, betas, m.J_m_kg_m2))


def test_cycle_energy_is_the_integral_of_power_components(energy_case):
    from servosize.electrical import power_components
    from servosize.numerics import cycle_integral

    load, motors, _ = energy_case
    m = motors[9]
    cm, _ = dm.current_model(m, "quadratic", with_inverter=True)
    betas = np.array([[0.8], [1.5], [3.0]])
    M = dm.ideal_torque(load, m, betas)
    inv = (cm.k_i0, cm.k_i1, cm.k_i2)
    pc = power_components(M, betas * load.omega_l, cm.k_t1, cm.k_t2, cm.R_pp, cm.k_f1, cm.k_f2, inv)
    # moment form (geared_mean_power, shared with the sweep) against the per-sample powers
    np.testing.assert_allclose(
        dm.cycle_energy(load, M, betas, cm), cycle_integral(pc.p_el_tot_w, load.cycle_time_s), rtol=1e-13
    )
    # beyond the saturation torque the cycle energy is undefined (policy of electrical.losses)
    tiny = dm.CurrentModel("quadratic", cm.k_t1, -(cm.k_t1**2) / (4 * 0.5 * np.abs(M).max()), cm.R_pp, cm.k_f1, cm.k_f2)
    assert np.isnan(dm.cycle_energy(load, M, betas, tiny)).any()


# --------------------------------------------------------------------------- unbounded optima
def constant_speed_load(A: float = 4.0, omega: float = 10.0, t_c: float = 1.0, samples: int = 500) -> GearboxLoad:
    """A conveyor at constant speed against constant friction: omega_dot_l = 0, A > 0."""
    from servosize.numerics import cycle_times

    t = cycle_times(t_c, samples)
    w = np.full(t.size, omega)
    return GearboxLoad(t, t_c, w * t, w, np.zeros_like(t), np.full(t.size, A))


def _conveyor_motor(name: str, k_f1: float, k_f2: float) -> MotorModel:
    return MotorModel(
        name=name, J_m_kg_m2=1e-4, M_n_nm=1.0, M_max_nm=3.0, k_t_nm_a=1.0, k_t1=1.0, k_t2=0.0, R_pp_ohm=2.0,
        k_f1=k_f1, k_f2=k_f2, k_f1_linear=k_f1, k_f2_linear=k_f2, inverter=INVERTER,
    )  # fmt: skip


def test_constant_speed_load_optima_on_the_artificial_bound_are_unbounded():
    """omega_dot_l = 0: beta_max = inf and M = A / beta falls for ever with beta.

    The peak and RMS torques (and, without iron losses, the energies) have no optimum: their
    search stops at the artificial wide-range bound, which must not be reported as one. With
    iron losses the energy has a true interior optimum, which is reported.
    """
    import json

    A, w, R = 4.0, 10.0, 2.0
    load = constant_speed_load(A, w)
    plain, iron = discrete_selection(
        load, [_conveyor_motor("plain", 0.0, 0.0), _conveyor_motor("iron", 2e-3, 1e-5)], Settings()
    )
    for e in (plain, iron):
        assert e.feasible and e.beta_min == pytest.approx(A * (1.0 + Settings().torque_margin) / 1.0)  # A_rms / M_lim
        assert e.beta_max is None and "beta_max" in e.unbounded
        assert e.beta_peak is None and e.m_peak_nm is None and "beta_peak" in e.unbounded
        assert e.beta_rms is None and e.m_rms_nm is None and "beta_rms" in e.unbounded
        assert any("peak_torque: unbounded" in msg and "artificial upper search bound" in msg for msg in e.messages)
        assert any("beta_max unbounded" in msg for msg in e.messages)
        j = json.loads(json.dumps(discrete_json(e), allow_nan=False))
        assert j["beta_peak"] is None and j["unbounded"] == list(e.unbounded)
    for key in ("beta_e_mot", "beta_e_tot", "beta_e_mot_linear"):
        assert getattr(plain, key) is None and key in plain.unbounded
    assert plain.e_mot_j is None and plain.e_tot_j is None
    # with iron losses: E(beta)/t_c = A w + 1.5 R (A / beta)^2 + k_f1 beta w + k_f2 beta^2 w^2, a true minimum
    assert not {"beta_e_mot", "beta_e_tot", "beta_e_mot_linear"} & set(iron.unbounded)

    def dE(b: float) -> float:
        return -3.0 * R * A**2 / b**3 + 2e-3 * w + 2.0 * 1e-5 * b * w**2

    b_ref = brentq(dE, 1.0, 1e3)
    assert 4.0 < b_ref < 100.0
    assert iron.beta_e_mot == pytest.approx(b_ref, rel=1e-6)
    assert iron.beta_e_mot_linear == pytest.approx(b_ref, rel=1e-6)  # k_t2 = 0: both models agree
    e_ref = A * w + 1.5 * R * (A / b_ref) ** 2 + 2e-3 * b_ref * w + 1e-5 * (b_ref * w) ** 2  # t_c = 1 s
    assert iron.e_mot_j == pytest.approx(e_ref)


def test_feasible_bounds_are_genuine_optima(case_entries):
    """Optima on beta_min / beta_max (real constraints) are never marked unbounded."""
    _, entries = case_entries
    assert all(not e.unbounded for e in entries.values())


def test_peak_refinement_from_a_minimal_sample_set_reaches_the_same_optimum(monkeypatch):
    """The epigraph (sec. 4.3.5) seeded with one sample, the largest |M| at the best grid ratio: the
    active-set refinement adds the samples the exact check finds above z and re-solves from the grid
    start, so the optimum is the default one (1e-9) and no worse than a brute-force scan.

    Load: a sinusoidal acceleration against pure inertia, then a dwell against a constant process
    torque of 30 N m, so that the peak optimum is the kink where beta c + a / beta of the
    accelerating peak meets 30 / beta (two patterns t_i(beta) active): one seed sample cannot hold it.
    """
    N, t_c = 400, 0.2
    t = np.arange(N) * t_c / N
    rise = t < t_c / 2
    omega_dot = np.where(rise, 2000.0 * np.sin(2 * np.pi * t / (t_c / 2)), 0.0)
    omega = np.where(rise, np.cumsum(omega_dot) * t_c / N, 0.5)
    A = 2e-3 * omega_dot + np.where(rise, 0.0, 30.0)
    load = GearboxLoad(t, t_c, np.cumsum(omega) * t_c / N, omega, omega_dot, A)
    motors = energy_motors()
    default = discrete_selection(load, motors, Settings(), method="ipopt")
    fast = discrete_selection(load, motors, Settings(), method="fast")
    kinks = 0
    for m, e, f in zip(motors, default, fast, strict=True):
        # the fast route's bisection over every sample reaches the same kink (issue 16: beta to 1e-8);
        # the optimum is a kink, so the value is first order in beta: Ipopt's epigraph stops up to
        # 5e-9 away and the fast route's peak is never higher
        assert f.beta_peak == pytest.approx(e.beta_peak, rel=1e-8)
        assert f.m_peak_nm <= e.m_peak_nm * (1 + 1e-15)
        assert f.m_peak_nm == pytest.approx(e.m_peak_nm, rel=1e-8)
        # and it is the exact crossing |b c_i + a_i / b| = |b c_j + a_j / b| of the two largest samples
        parts = dm.torque_parts(load, m.J_m_kg_m2, 0.0, 1.0, m.b_m)
        M, c, a = parts.at(f.beta_peak), parts.c, parts.a
        i = int(np.argmax(np.abs(M)))
        slope = np.sign(M) * (c - a / f.beta_peak**2)  # d|M_k|/d beta
        other = np.flatnonzero((np.abs(M) >= np.abs(M[i]) * (1 - 1e-12)) & (np.sign(slope) != np.sign(slope[i])))
        if other.size:  # a kink of two samples, one rising, one falling
            j = int(other[0])
            sigma = np.sign(M[i]) * np.sign(M[j])
            crossing = np.sqrt(-(a[i] - sigma * a[j]) / (c[i] - sigma * c[j]))
            assert f.beta_peak == pytest.approx(crossing, rel=1e-13)
            kinks += 1
    assert kinks >= len(motors) // 2  # the load was built for kink optima
    monkeypatch.setattr(dm, "_PEAK_WINDOW", 0)
    monkeypatch.setattr(dm, "_PEAK_NEIGHBOURS", 0)
    rounds = []
    solve = dm.pd.solve_batched

    def counted(build, problems, *args):
        if build is dm.pd.peak_model:
            rounds.append(len(problems))
        return solve(build, problems, *args)

    monkeypatch.setattr(dm.pd, "solve_batched", counted)
    narrow = discrete_selection(load, motors, Settings(), method="ipopt")
    assert len(rounds) >= 2  # the refinement did run
    for m, e, n in zip(motors, default, narrow, strict=True):
        assert n.beta_peak == pytest.approx(e.beta_peak, rel=1e-9)
        assert n.m_peak_nm == pytest.approx(e.m_peak_nm, rel=1e-9)
        lo, hi = (e.beta_min, e.beta_max) if e.feasible else (e.beta_rms / 100, e.beta_rms * 100)
        _, f_scan = brute_force(lambda b, m=m: objective_curve(load, m, "peak_torque", b), lo, hi)
        assert n.m_peak_nm <= f_scan * (1 + 1e-9)


def test_energy_start_with_kept_grid_currents_is_the_plain_grid_start(make_inertia_load):
    """``_energy_start`` (grid torques and currents computed once per motor, the grid energies of both
    objectives from them) picks the start ``_start`` picks on the exact cycle energy, from values equal bit for bit, for
    the motor and the total energy (the second call re-uses the first one's grid)."""
    load = energy_load(make_inertia_load)
    settings = Settings()
    checked = exact = 0
    for m in energy_motors():
        case = dm._Case(motor=m, index=0)
        dm._prepare(case, load, settings)
        if not case.feasible:
            continue
        for with_inverter in (False, True):
            cm, _ = dm.current_model(m, "quadratic", with_inverter)
            guesses = [np.nan if not with_inverter else 1.01 * case.mom.beta_star, 0.97 * case.mom.beta_star, 2.0]
            plain = dm._start(dm._energy_function(load, case, cm), case.lo, case.hi, guesses)
            kept = dm._energy_start(load, case, cm, case.lo, case.hi, guesses)
            assert kept == plain
            grid = dm._log_grid(case.lo, case.hi)
            cand = np.concatenate([grid, np.clip([g for g in guesses if np.isfinite(g)], case.lo, case.hi)])
            kept_grid, grid_energy = case.grid_energy[(case.lo, case.hi, cm.k_t1, cm.k_t2, with_inverter)]
            np.testing.assert_array_equal(kept_grid, grid)
            expected = dm._energy_function(load, case, cm)(cand)
            # the grid rows and the guesses' rows are evaluated apart (no (grid + guesses) x samples copy)
            M_extra = case.parts.at(cand[grid.size :].reshape(-1, 1))
            I_extra = dm.current_from_torque(M_extra, cm.k_t1, cm.k_t2)
            got = np.concatenate(
                [grid_energy, dm.cycle_energy(load, M_extra, cand[grid.size :].reshape(-1, 1), cm, I_extra)]
            )
            # per-row reductions (einsum, sum, the BLAS product M @ omega_l) do not depend on the row count
            # here; a BLAS that blocked rows differently could move a value by an ulp, never the start by more
            # than a tie within rounding
            np.testing.assert_allclose(got, expected, rtol=4e-16, atol=0.0)
            checked += 1
            exact += int(np.array_equal(got, expected))
    assert checked >= 20
    assert exact == checked  # bit for bit on this machine's numpy/OpenBLAS


def _saturation_interval_by_grid(case, m_sat, start):
    """``discrete._saturation_interval`` before the end-point shortcut (main 54b1827), verbatim in effect."""
    lo, hi = case.lo, case.hi
    limit = m_sat * (1.0 - dm._SAT_MARGIN)

    def peak(b):
        b = np.asarray(b, dtype=float).reshape(-1, 1)
        return np.max(np.abs(case.parts.at(b)), axis=-1)

    grid = dm._log_grid(lo, hi, 2 * dm._GRID)
    ok = peak(grid) <= limit
    if ok.all():
        return lo, hi
    if not ok.any():
        return None
    i0 = int(np.argmin(np.abs(np.log(grid) - np.log(start))))
    if not ok[i0]:
        i0 = int(np.flatnonzero(ok)[np.argmin(np.abs(np.flatnonzero(ok) - i0))])
    i_lo = i0
    while i_lo > 0 and ok[i_lo - 1]:
        i_lo -= 1
    i_hi = i0
    while i_hi < grid.size - 1 and ok[i_hi + 1]:
        i_hi += 1

    def edge(inside, outside):
        for _ in range(60):
            mid = float(np.sqrt(inside * outside))
            if peak(mid)[0] <= limit:
                inside = mid
            else:
                outside = mid
        return inside

    a = grid[i_lo] if i_lo == 0 else edge(grid[i_lo], grid[i_lo - 1])
    b = grid[i_hi] if i_hi == grid.size - 1 else edge(grid[i_hi], grid[i_hi + 1])
    return float(a), float(b)


def test_saturation_interval_end_point_shortcut_changes_nothing(make_inertia_load):
    """max_t |M| over [lo, hi] sits at an end (each |M_k| is quasi-convex in beta): testing the two
    ends first returns the interval the 192-point grid returns, for saturation torques below, inside
    and above the range's peak torques."""
    load = energy_load(make_inertia_load)
    checked = {"whole": 0, "limited": 0, "none": 0}
    for m in energy_motors()[::2]:
        case = dm._Case(motor=m, index=0)
        dm._prepare(case, load, Settings())
        ends = [np.max(np.abs(case.parts.at(b))) for b in (case.lo, case.hi)]
        middle = np.max(np.abs(case.parts.at(np.sqrt(case.lo * case.hi))))
        start = float(np.sqrt(case.lo * case.hi))
        for m_sat in (np.inf, 1.5 * max(ends), 0.5 * (middle + min(ends)), 0.5 * middle):
            new = dm._saturation_interval(case, load, m_sat, start)
            old = _saturation_interval_by_grid(case, m_sat, start) if np.isfinite(m_sat) else (case.lo, case.hi)
            assert new == old, (m.name, m_sat)
            checked["none" if new is None else "whole" if new == (case.lo, case.hi) else "limited"] += 1
    assert min(checked.values()) >= 3, checked
