"""The thesis' four-bar example (sec. 2.5.2): single-block model (eq. 2.47) against the three-block model
(Table 2.2, eqs. 2.49-2.50).

Block decomposition in the engine: the single block is one ``four_bar``; the three-block model is a
``four_bar`` carrying members A and B only (blocks 1 and 2 of Table 2.2: J_1, J_1', V_1' and the lossy
transmission tau_2 = phi_3') followed by a ``table`` block for member C alone (block 3: tau = 1, J_3 = J_C,
dV_3/dphi_3 = g m_C r_C cos(phi_3 + gamma_C)).
"""

from __future__ import annotations

import numpy as np
import pytest

from mechanism_data import FOUR_BAR, G
from servosize.mechanics.blocks import build_block
from servosize.mechanics.chain import solve_axis
from servosize.spec import AxisSpec, BlockSpec, BlockTable, LoadTerm, Segment

P = FOUR_BAR
AB = dict(P, m_C=0.0, J_C=0.0)  # members A and B only
T_C = 0.25
LOADS = (LoadTerm("constant", -1.5), LoadTerm("viscous", 0.2))  # C_C on the rocker [N m], [N m s/rad]


def _member_c_table():
    th = np.linspace(1.3, 2.7, 2801)  # covers the rocker's range [pi/2, 2.467] rad
    one = np.ones_like(th)
    cols = {
        "theta_in": th,
        "theta_out": th,
        "tau": one,
        "dtau": 0 * one,
        "J": P["J_C"] * one,
        "dV": G * P["m_C"] * P["r_C"] * np.cos(th + P["gamma_C"]),
    }
    return BlockTable("MemberC", cols)


def _axes(eta_dir, eta_inv):
    seg = (Segment("cycloidal", T_C, 2 * np.pi),)  # the crank turns once, smoothly
    single = (BlockSpec(1, "four_bar", P, eta_dir=eta_dir, eta_inv=eta_inv),)
    three = (
        BlockSpec(1, "four_bar", AB, eta_dir=eta_dir, eta_inv=eta_inv),
        BlockSpec(2, "table", {}, table=_member_c_table()),
    )
    mk = lambda blocks: AxisSpec("F", T_C, motion_of="input", segments=seg, loads=LOADS, blocks=blocks)  # noqa: E731
    return mk(single), mk(three)


def test_block_quantities_split_as_table_2_2():
    # Sec. 2.5.2: J = J_1 + J_3 phi_3'^2, J' = J_1' + 2 J_3 phi_3' phi_3'', V' = V_1' + phi_3' dV_3/dphi_3;
    # tol 1e-12 relative (identities).
    q = np.linspace(0.0, 2 * np.pi, 97)
    full = build_block(BlockSpec(1, "four_bar", P)).evaluate(q)
    ab = build_block(BlockSpec(1, "four_bar", AB)).evaluate(q)
    dV3 = G * P["m_C"] * P["r_C"] * np.cos(full.out + P["gamma_C"])
    assert full.J == pytest.approx(ab.J + P["J_C"] * full.tau**2, rel=1e-12)
    assert full.dJ == pytest.approx(ab.dJ + 2 * P["J_C"] * full.tau * full.dtau, rel=1e-10, abs=1e-15)
    assert full.dV == pytest.approx(ab.dV + full.tau * dV3, rel=1e-12, abs=1e-15)


def _thesis_forms(m, eta_dir, eta_inv):
    """eqs. 2.47 and 2.50 written out from the block quantities of Table 2.2."""
    phi1, w1, a1 = m.load.theta_l, m.load.omega_l, m.load.omega_dot_l
    ab = build_block(BlockSpec(1, "four_bar", AB)).evaluate(phi1)
    full = build_block(BlockSpec(1, "four_bar", P)).evaluate(phi1)
    tau, dtau, phi3 = full.tau, full.dtau, full.out
    w3, a3 = tau * w1, tau * a1 + dtau * w1**2  # eq. 2.28
    C_C = -1.5 - 0.2 * w3  # the rocker load
    dV3 = G * P["m_C"] * P["r_C"] * np.cos(phi3 + P["gamma_C"])
    J3 = P["J_C"]

    def inv_eta(power):  # 1/eta_hat of eq. 2.23
        return np.where(power >= 0, 1 / eta_dir, eta_inv)

    # eq. 2.47: the single block; its output delivers -C_C at speed w3
    e1 = inv_eta(-C_C * w3)
    A_single = full.J * a1 + 0.5 * full.dJ * w1**2 + full.dV - tau * e1 * C_C
    # eq. 2.50: block 2's output delivers C_3 = J_3 phi3'' + dV_3 - C_C (eq. 2.49) at speed w3
    c3 = J3 * a3 + dV3 - C_C
    e3 = inv_eta(c3 * w3)
    A_three = ab.J * a1 + 0.5 * ab.dJ * w1**2 + ab.dV + tau * e3 * c3
    return A_single, A_three, e1, e3, tau * (J3 * a3 + dV3)


def test_single_and_three_block_agree_without_losses():
    # eta = 1: eqs. 2.47 and 2.50 coincide (sec. 2.5.2); the member-C table is a cubic spline of cos
    # (h = 5e-4 rad): tol 1e-9 relative to the torque scale.
    single, three = _axes(1.0, 1.0)
    a, b = solve_axis(single, 1000).load.A, solve_axis(three, 1000).load.A
    assert a == pytest.approx(b, abs=1e-9 * np.max(np.abs(a)))


def test_single_and_three_block_differ_as_the_thesis_states():
    # eta < 1: the engine reproduces eq. 2.47 and eq. 2.50, and where both flows agree the difference is
    # (1/eta_hat - 1) tau (J_C phi_3'' + dV_3/dphi_3): eta_hat acts on member C's inertia and weight in the
    # three-block model only (text after eq. 2.50). tol 1e-9 of the torque scale.
    eta_dir, eta_inv = 0.8, 0.7
    single, three = _axes(eta_dir, eta_inv)
    m1, m3 = solve_axis(single, 1000), solve_axis(three, 1000)
    A_single, A_three, e1, e3, member_c = _thesis_forms(m1, eta_dir, eta_inv)
    scale = np.max(np.abs(A_single))
    assert m1.load.A == pytest.approx(A_single, abs=1e-9 * scale)
    assert m3.load.A == pytest.approx(A_three, abs=1e-9 * scale)
    same = e1 == e3
    assert np.mean(same) > 0.5 and np.any(~same)  # both cases occur over the cycle
    diff = (m3.load.A - m1.load.A)[same]
    assert diff == pytest.approx(((e1 - 1) * member_c)[same], abs=1e-9 * scale)
    assert np.max(np.abs(diff)) > 1e-3 * scale  # the difference is real
