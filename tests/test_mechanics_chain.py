"""The transmission chain (engine/servosize/mechanics/chain.py, forward.py): sec. 2.4 and eq. 4.3."""

from __future__ import annotations

import numpy as np
import pytest

from mechanism_data import CRANK_SLIDER, FOUR_BAR
from servosize.errors import ModelError
from servosize.mechanics.chain import ChainModel, solve_axis
from servosize.mechanics.forward import simulate_forward
from servosize.numerics import cycle_integral
from servosize.spec import AxisSpec, BlockSpec, BlockTable, LoadTerm, MotionPoints, Segment

# ---------------------------------------------------------------- gear - belt - screw, by hand
GEAR = {"z_in": 20.0, "z_out": 80.0, "J_in": 1e-4, "J_out": 3e-3}
BELT = {"d_in": 0.04, "d_out": 0.08, "m_belt": 0.2, "J_in": 2e-5, "J_out": 1e-4}
SCREW = {"lead": 0.01, "J_in": 5e-5}
MASS = 12.0


def _gbs_axis():
    segs = (
        Segment("poly345", 0.2, 0.05),
        Segment("dwell", 0.05, 0.0),
        Segment("poly345", 0.2, -0.05),
        Segment("dwell", 0.05, 0.0),
    )
    blocks = (
        BlockSpec(1, "gear", GEAR, eta_dir=0.95, eta_inv=0.9),
        BlockSpec(2, "belt", BELT),
        BlockSpec(3, "screw", SCREW),
        BlockSpec(4, "inertia", {"J": MASS}),
    )
    loads = (LoadTerm("constant", -100.0), LoadTerm("viscous", 50.0))
    return AxisSpec("Z", 0.5, coordinate="length", segments=segs, loads=loads, blocks=blocks)


@pytest.mark.parametrize("model", ["output_only", "whole_block"])
def test_gear_belt_screw_by_hand(model):
    m = solve_axis(_gbs_axis(), 500, model)
    t = m.nodes["t [s]"]
    for t_k, sign in ((0.07, 1.0), (0.41, -1.0)):  # rise (direct flow) and return (the load drives: inverse)
        k = int(np.argmin(np.abs(t - t_k)))
        u = (t[k] - (0.0 if sign > 0 else 0.25)) / 0.2
        v = sign * 0.05 / 0.2 * (30 * u**2 - 60 * u**3 + 30 * u**4)  # poly345 derivatives
        a = sign * 0.05 / 0.2**2 * (60 * u - 180 * u**2 + 120 * u**3)
        tau_g, tau_b, tau_s = 20 / 80, 0.04 / 0.08, 0.01 / (2 * np.pi)
        c4 = -(-100.0 - 50.0 * v)  # -C_p
        c3 = MASS * a + c4  # inertia block, eq. 2.29 with tau = 1
        w2, wd2 = v / tau_s, a / tau_s
        c2 = 5e-5 * wd2 + tau_s * c3
        w1, wd1 = w2 / tau_b, wd2 / tau_b
        J_belt = 2e-5 + 1e-4 * tau_b**2 + 0.2 * 0.02**2
        c1 = J_belt * wd1 + tau_b * c2
        w0, wd0 = w1 / tau_g, wd1 / tau_g
        J_gear = 1e-4 + 3e-3 * tau_g**2
        if model == "output_only":  # eq. 2.26: direct flow when the power at the gear's output is >= 0
            c0 = J_gear * wd0 + (tau_g * c1 / 0.95 if c1 * w1 >= 0 else tau_g * c1 * 0.9)
        else:  # eq. 2.22: direct flow when the required power is >= 0
            bracket = J_gear * wd0 + tau_g * c1
            c0 = bracket / 0.95 if bracket * w0 >= 0 else bracket * 0.9
        assert (c1 * w1 >= 0) == (sign > 0)
        # tol: 1e-12 relative (the same arithmetic in another order)
        assert m.nodes["v_4 [m/s]"][k] == pytest.approx(v, rel=1e-12)
        assert m.nodes["omega_2 [rad/s]"][k] == pytest.approx(w2, rel=1e-12)
        assert m.nodes["omega_0 [rad/s]"][k] == pytest.approx(w0, rel=1e-12)
        assert m.nodes["omega_dot_1 [rad/s^2]"][k] == pytest.approx(wd1, rel=1e-12)
        assert m.nodes["C_4 [N]"][k] == pytest.approx(c4, rel=1e-12)
        assert m.nodes["C_3 [N]"][k] == pytest.approx(c3, rel=1e-12)
        assert m.nodes["C_2 [N m]"][k] == pytest.approx(c2, rel=1e-12)
        assert m.nodes["C_1 [N m]"][k] == pytest.approx(c1, rel=1e-12)
        assert m.load.A[k] == pytest.approx(c0, rel=1e-12)
        assert m.nodes["P_0 [W]"][k] == pytest.approx(c0 * w0, rel=1e-12)
    assert m.end_effector_force == pytest.approx(-100.0 - 50.0 * m.motion.v, rel=1e-12)


def test_axis_without_blocks_is_the_gearbox_output():
    # No Transmission rows: the end-effector is the gearbox output, A = -C_p (eq. 4.3 with no blocks).
    ax = AxisSpec(
        "R",
        0.3,
        segments=(Segment("cycloidal", 0.2, 1.0), Segment("cycloidal", 0.1, -1.0)),
        loads=(LoadTerm("viscous", 0.4),),
    )
    m = solve_axis(ax, 300)
    assert np.array_equal(m.load.theta_l, m.motion.p) and np.array_equal(m.load.omega_l, m.motion.v)
    assert m.load.A == pytest.approx(0.4 * m.motion.v, rel=1e-14)


# ---------------------------------------------------------------- energy balance and forward dynamics
def _crank_axis(blocks, loads, turns, t_c=0.4, segments=None):
    # One full-cycle cycloidal rise of the gearbox output: all node motions are smooth and periodic.
    segs = segments or (Segment("cycloidal", t_c, 2 * np.pi * turns),)
    return AxisSpec("K", t_c, motion_of="input", coordinate="length", segments=segs, loads=loads, blocks=blocks)


def test_periodic_energy_balance_with_unit_efficiency():
    # eq. 2.12 over one cycle with eta = 1: Delta T = Delta V = 0, so int A omega_l dt = -int C_p v dt.
    # The rectangle rule is spectrally exact on the smooth periodic d(T+V)/dt; tol 1e-8 relative.
    blocks = (
        BlockSpec(1, "gear", {"tau": 0.25, "J_in": 1e-4, "J_out": 2e-3}),
        BlockSpec(2, "four_bar", FOUR_BAR),
        BlockSpec(3, "inertia", {"J": 1e-3}),
        BlockSpec(4, "screw", {"lead": 0.01}),
        BlockSpec(5, "inertia", {"J": 8.0}),
    )
    loads = (LoadTerm("viscous", 2e4), LoadTerm("coulomb", 30.0, 0.05, 0.25), LoadTerm("constant", -20.0))
    ax = _crank_axis(blocks, loads, turns=4)
    m = solve_axis(ax, 2000)
    w_in = cycle_integral(m.load.A * m.load.omega_l, ax.cycle_time_s)
    w_ext = cycle_integral(m.end_effector_force * m.motion.v, ax.cycle_time_s)
    gross = cycle_integral(np.abs(m.load.A * m.load.omega_l), ax.cycle_time_s)
    assert w_in > 0 and abs(w_ext) > 0.05 * gross  # a real load, not a trivial balance
    assert w_in == pytest.approx(-w_ext, rel=1e-8)
    # with losses the gearbox must supply more than the process absorbs
    lossy = (blocks[0], BlockSpec(2, "four_bar", FOUR_BAR, eta_dir=0.9, eta_inv=0.8), *blocks[2:])
    m2 = solve_axis(_crank_axis(lossy, loads, turns=4), 2000)
    w2 = cycle_integral(m2.load.A * m2.load.omega_l, ax.cycle_time_s)
    assert w2 > w_in * 1.01


@pytest.mark.parametrize("model", ["output_only", "whole_block"])
def test_inverse_then_forward_dynamics_reproduces_the_motion(model):
    # Inverse dynamics gives A(t); integrating eq. 2.40 (RK45) under that A from the same initial state must
    # return the motion: max error <= 1e-6 of the stroke over a cycle (gravity and losses included).
    slider = CRANK_SLIDER
    blocks = (
        BlockSpec(1, "gear", {"tau": 0.5, "J_in": 2e-4}, eta_dir=0.92, eta_inv=0.88),
        BlockSpec(2, "crank_slider", slider),
    )
    # (losses on the slider too would make A(t) jump where the slider stops under load: correct, but
    # RK45 then crawls through every jump; the gear's flow reverses only where its torque passes zero)
    ax = _crank_axis(blocks, (LoadTerm("viscous", 30.0), LoadTerm("constant", 5.0)), turns=2)
    chain = ChainModel(ax)
    m = chain.inverse_dynamics(np.linspace(0.0, 0.4, 81), model)

    def torque(t):
        return float(chain.inverse_dynamics(np.array([t]), model).load.A[0])

    sol = simulate_forward(
        ax,
        torque,
        m.load.theta_l[0],
        m.load.omega_l[0],
        efficiency_model=model,
        t_eval_s=m.load.t_s,
        rtol=1e-8,
        atol=1e-10,
    )
    stroke = np.ptp(m.motion.p)
    assert np.max(np.abs(sol.p - m.motion.p)) <= 1e-6 * stroke
    assert np.max(np.abs(sol.theta_l - m.load.theta_l)) <= 1e-6 * np.ptp(m.load.theta_l)


def test_forward_dynamics_from_sampled_torque_lossless():
    # A torque history given as samples (periodic cubic spline, O(h^4)) drives a lossless gear + inertia axis:
    # the motion comes back to 1e-6 of the stroke.
    blocks = (BlockSpec(1, "gear", {"tau": 0.2, "J_in": 3e-4}), BlockSpec(2, "inertia", {"J": 0.05}))
    ax = AxisSpec(
        "L",
        0.3,
        segments=(Segment("poly4567", 0.15, 1.0), Segment("poly4567", 0.15, -1.0)),
        loads=(LoadTerm("viscous", 0.5),),
        blocks=blocks,
    )
    m = solve_axis(ax, 2000)
    sol = simulate_forward(
        ax,
        (m.load.t_s, m.load.A),
        m.load.theta_l[0],
        m.load.omega_l[0],
        t_eval_s=m.load.t_s[::50],
        rtol=1e-9,
        atol=1e-11,
    )
    assert np.max(np.abs(sol.p - m.motion.p[::50])) <= 1e-6
    # with a motor reflected on the shaft (eq. 2.40: J_m and b_m omega added), driven by A + J_m w' + b_m w
    J_m, b_m = 2e-3, 0.01
    motor = m.load.A + J_m * m.load.omega_dot_l + b_m * m.load.omega_l
    sol_m = simulate_forward(
        ax,
        (m.load.t_s, motor),
        m.load.theta_l[0],
        m.load.omega_l[0],
        t_eval_s=m.load.t_s[::50],
        rtol=1e-9,
        atol=1e-11,
        J_node0_kg_m2=J_m,
        b_node0_nm_s=b_m,
    )
    assert np.max(np.abs(sol_m.p - m.motion.p[::50])) <= 1e-6


# ---------------------------------------------------------------- motion of the input, nodes
def test_motion_of_input_gives_the_end_effector_by_forward_kinematics():
    slider = dict(l_A=0.04, l_B=0.13)
    ax = _crank_axis((BlockSpec(1, "crank_slider", slider),), (), turns=1)
    m = solve_axis(ax, 400)
    phi = m.load.theta_l
    x = 0.04 * np.cos(phi) + np.sqrt(0.13**2 - (0.04 * np.sin(phi)) ** 2)  # h = 0, branch +1
    assert m.motion.p == pytest.approx(x, abs=1e-14)
    assert list(m.nodes)[:2] == ["t [s]", "theta_0 [rad]"] and "v_1 [m/s]" in m.nodes and "C_1 [N]" in m.nodes
    assert m.node_kinds == ("angle", "length")


# ---------------------------------------------------------------- singular configurations
def test_four_bar_that_cannot_assemble_raises_with_block_and_time():
    bad = dict(FOUR_BAR, l_A=0.1, l_B=0.05, l_C=0.05, l_D=0.12)  # non-Grashof: the crank cannot turn round
    ax = _crank_axis((BlockSpec(1, "gear", {"tau": 1.0}), BlockSpec(2, "four_bar", bad)), (), turns=1)
    with pytest.raises(ModelError, match="cannot assemble") as err:
        solve_axis(ax, 200)
    assert err.value.place == "Transmission block 2 (four_bar)"
    assert err.value.t_s is not None and 0.0 <= err.value.t_s < 0.4
    assert "at t = " in str(err.value)


def test_output_demanded_beyond_a_dead_point_raises():
    # Crank 0.04 m, rod 0.13 m, h = 0: the slider reaches x in [0.09, 0.17] m between its dead points.
    segs = (Segment("cycloidal", 0.2, 0.1), Segment("cycloidal", 0.2, -0.1))
    slider = BlockSpec(1, "crank_slider", dict(l_A=0.04, l_B=0.13), place="Transmission!B9")
    # p from 0 to 0.1 m demanded directly: x = 0 is out of reach from the first sample
    with pytest.raises(ModelError, match="not reached") as err:
        solve_axis(AxisSpec("S", 0.4, coordinate="length", segments=segs, blocks=(slider,)), 200)
    assert err.value.place == "Transmission!B9" and err.value.t_s == 0.0
    # shifted by a table x = p + 0.1: x in [0.1, 0.2] passes the dead point x = 0.17 when p > 0.07
    th = np.linspace(0.0, 1.0, 11)
    shift = BlockSpec(2, "table", {}, table=BlockTable("T", {"theta_in": th, "theta_out": th - 0.1}))
    ax = AxisSpec("S", 0.4, coordinate="length", segments=segs, blocks=(slider, shift))
    with pytest.raises(ModelError, match="not reached") as err:
        solve_axis(ax, 200)
    t = np.arange(200) * 0.002
    u = np.clip(t / 0.2, 0, 1)
    first = t[np.argmax(0.1 * (u - np.sin(2 * np.pi * u) / (2 * np.pi)) > 0.07)]  # cycloidal rise
    assert err.value.place == "Transmission!B9" and err.value.t_s == pytest.approx(first, abs=1e-12)


def test_dead_point_demanded_at_the_output():
    # A gear of ratio 0 cannot drive its output.
    ax = AxisSpec("D", 0.4, segments=(Segment("cycloidal", 0.4, 1.0),), blocks=(BlockSpec(1, "gear", {"tau": 0.0}),))
    with pytest.raises(ModelError, match="non-zero") as err:
        solve_axis(ax, 100)
    assert err.value.place == "Transmission block 1 (gear)"


def test_geneva_asked_to_move_while_locked():
    # An end-effector law moving the wheel from 0 (mid-index) to -pi/2: it has to pass the lock position -pi/4,
    # where the crank cannot drive it (it leaves the slot); ModelError at that instant.
    blocks = (BlockSpec(1, "geneva", {"slots": 4.0, "a": 0.1}),)
    ax = AxisSpec("G", 0.4, segments=(Segment("cycloidal", 0.3, -np.pi / 2), Segment("dwell", 0.1, 0.0)), blocks=blocks)
    with pytest.raises(ModelError, match="locked") as err:
        solve_axis(ax, 100)
    # the wheel reaches -pi/4 half-way through the cycloidal move, t = 0.15 s (to one sample, 0.004 s)
    assert err.value.place == "Transmission block 1 (geneva)" and err.value.t_s == pytest.approx(0.15, abs=0.004)
    # a wheel held at a lock position (pi/4): the crank angle is undetermined
    t = np.arange(8) * 0.05
    held = AxisSpec("G", 0.4, motion_points=MotionPoints(t, np.full(8, np.pi / 4)), blocks=blocks)
    with pytest.raises(ModelError, match="locked"):
        solve_axis(held, 40)
    # a small move inside one index (|psi| < pi/4) is feasible
    inside = AxisSpec(
        "G", 0.4, segments=(Segment("cycloidal", 0.2, 0.3), Segment("cycloidal", 0.2, -0.3)), blocks=blocks
    )
    assert np.max(np.abs(solve_axis(inside, 40).load.theta_l)) < np.pi / 4
    # driven from the crank it indexes by -2 pi / 4 per turn and dwells
    ok = AxisSpec("G", 0.4, motion_of="input", segments=(Segment("cycloidal", 0.4, 2 * np.pi),), blocks=blocks)
    m = solve_axis(ok, 400)
    assert m.motion.p[-1] == pytest.approx(-np.pi / 2, abs=1e-3) and np.any(m.motion.v == 0.0)
