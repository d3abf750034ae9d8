"""Benchmark: inverse kinematics + dynamics of a 4-block chain (gear, four_bar, inertia, screw).

Prints the median wall time of ``solve_axis`` at 2000 samples (target <= 5 ms), for the motion given
at the end-effector (inverse kinematics with the vectorised Newton inversion of the four-bar) and at
the gearbox output (forward kinematics), and of the backward recursion alone (eq. 2.29).
Run: ``.venv/bin/python bench/bench_chain.py``.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from servosize.mechanics.chain import ChainModel, backward_recursion, solve_axis
from servosize.numerics import cycle_times
from servosize.spec import AxisSpec, BlockSpec, LoadTerm, Segment

FOUR_BAR = dict(
    l_A=0.05,
    l_B=0.15,
    l_C=0.12,
    l_D=0.16,
    m_A=0.3,
    m_B=0.5,
    m_C=0.4,
    J_A=2e-4,
    J_B=1.2e-3,
    J_C=8e-4,
    r_A=0.02,
    r_B=0.07,
    r_C=0.06,
    gamma_A=0.1,
    gamma_B=0.05,
    gamma_C=-0.1,
    branch=1.0,
    g=9.81,
)
BLOCKS = (
    BlockSpec(1, "gear", {"tau": 0.25, "J_in": 1e-4, "J_out": 2e-3}, eta_dir=0.95, eta_inv=0.9),
    BlockSpec(2, "four_bar", FOUR_BAR, eta_dir=0.9, eta_inv=0.85),
    BlockSpec(3, "inertia", {"J": 1e-3}, phase=1.6),  # the rocker angle 1.6 rad is the screw's zero
    BlockSpec(4, "screw", {"lead": 0.01, "J_in": 5e-5}),
)
LOADS = (LoadTerm("viscous", 2e3), LoadTerm("constant", -30.0, 0.05, 0.2))
END_EFFECTOR = AxisSpec(
    "bench",
    0.5,
    coordinate="length",
    loads=LOADS,
    blocks=BLOCKS,
    segments=(
        Segment("cycloidal", 0.2, 0.001),
        Segment("dwell", 0.05, 0.0),
        Segment("cycloidal", 0.2, -0.001),
        Segment("dwell", 0.05, 0.0),
    ),
)
INPUT = AxisSpec(
    "bench",
    0.5,
    motion_of="input",
    coordinate="length",
    loads=LOADS,
    blocks=BLOCKS,
    segments=(Segment("cycloidal", 0.5, 8 * np.pi),),
)


def median_ms(fn, repeats: int = 200) -> tuple[float, float]:
    """(median, minimum) wall time of ``fn`` over ``repeats`` calls. [ms]"""
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times)), 1e3 * float(np.min(times))


def main() -> None:
    samples = 2000
    print(f"python {platform.python_version()}, numpy {np.__version__}, samples {samples}")
    ee = median_ms(lambda: solve_axis(END_EFFECTOR, samples, "output_only"))
    inp = median_ms(lambda: solve_axis(INPUT, samples, "output_only"))
    model = ChainModel(END_EFFECTOR)
    kin, _ = model.kinematics(cycle_times(END_EFFECTOR.cycle_time_s, samples))
    c_end = np.zeros(samples)
    rec = median_ms(
        lambda: backward_recursion(kin.evals, model.blocks, kin.omega[:4], kin.omega_dot[:4], c_end, "output_only"),
        repeats=1000,
    )
    print(
        f"solve_axis, motion of the end-effector (inverse kinematics + dynamics): median {ee[0]:.2f} ms, "
        f"min {ee[1]:.2f} ms"
    )
    print(
        f"solve_axis, motion of the gearbox output (forward kinematics + dynamics): median {inp[0]:.2f} ms, "
        f"min {inp[1]:.2f} ms"
    )
    print(f"backward recursion eq. 2.29 alone: median {rec[0]:.3f} ms, min {rec[1]:.3f} ms")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
