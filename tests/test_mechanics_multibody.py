"""Generic mechanisms from tables (sec. 2.6.1): the multibody characterisation of eqs. 2.51-2.56."""

from __future__ import annotations

import numpy as np
import pytest

from mechanism_data import CRANK_SLIDER
from servosize.errors import ModelError
from servosize.mechanics.blocks import build_block
from servosize.spec import BlockSpec, BlockTable

SLIDER = CRANK_SLIDER
W1, W2, ALPHA3 = 20.0, 5.0, 50.0


def _runs(rows=2049):
    """Three synthetic multibody runs of a known crank-slider, by its equation of motion (eq. 2.11, eta = 1,
    no external load): constant speeds omega_1, omega_2 and a constant acceleration alpha_3 from rest at
    theta_0 (speed^2 = 2 alpha_3 (theta - theta_0))."""
    known = build_block(BlockSpec(1, "crank_slider", SLIDER))
    th = np.linspace(0.0, 2 * np.pi, rows)  # one turn, last row = first + 2 pi (periodic table)
    ev = known.evaluate(th)
    c_w1 = 0.5 * ev.dJ * W1**2 + ev.dV  # eq. 2.51
    c_w2 = 0.5 * ev.dJ * W2**2 + ev.dV  # eq. 2.52
    c_acc = ev.J * ALPHA3 + 0.5 * ev.dJ * 2 * ALPHA3 * (th - th[0]) + ev.dV  # eq. 2.11 along run 3
    cols = {"theta_in": th, "theta_out": ev.out, "C_w1": c_w1, "C_w2": c_w2, "C_acc": c_acc}
    return known, cols


def test_multibody_characterisation_recovers_the_crank_slider():
    # eqs. 2.53-2.56 recover J, J', V', tau of the known mechanism; checked between the table rows
    # (interpolation included), tol 1e-6 relative to each quantity's scale (cubic splines, h = 2 pi/2048).
    known, cols = _runs()
    mb = build_block(
        BlockSpec(2, "multibody", {"omega_1": W1, "omega_2": W2, "alpha_3": ALPHA3}, table=BlockTable("MB", cols))
    )
    q = np.linspace(-1.0, 7.0, 301) + 0.0013  # off the rows, over more than one turn
    ref, got = known.evaluate(q), mb.evaluate(q)
    for name in ("out", "tau", "J", "dJ", "dV"):
        r, g = getattr(ref, name), getattr(got, name)
        assert g == pytest.approx(r, abs=1e-6 * np.max(np.abs(r))), name
    assert got.dtau == pytest.approx(ref.dtau, abs=1e-4 * np.max(np.abs(ref.dtau)))  # second spline derivative


def test_table_block_outside_its_range_is_a_model_error():
    th = np.linspace(0.0, 1.0, 11)
    blk = build_block(BlockSpec(3, "table", {}, table=BlockTable("T", {"theta_in": th, "theta_out": 2 * th})))
    assert blk.evaluate(np.array([0.25, 0.5])).tau == pytest.approx([2.0, 2.0], rel=1e-12)  # spline of a line
    with pytest.raises(ModelError, match="outside the table range") as err:
        blk.evaluate(np.array([0.5, 1.5]), t_s=np.array([0.0, 0.1]))
    assert err.value.place == "Transmission block 3 (table)" and err.value.t_s == 0.1
