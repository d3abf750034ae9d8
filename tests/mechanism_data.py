"""Parameters of the test mechanisms shared by several test modules (SI units).

A four-bar of packaging-machine size with gravity (thesis sec. 2.5.2 layout, fig. 2.11
conventions): it is Grashof (the crank l_A turns round), so every test can drive it round.
"""

from __future__ import annotations

G = 9.81  # gravity along -y [m/s^2]

FOUR_BAR: dict[str, float] = dict(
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
    g=G,
)

CRANK_SLIDER: dict[str, float] = dict(
    l_A=0.04,
    l_B=0.13,
    h=0.01,
    m_A=0.25,
    m_B=0.35,
    m_C=0.6,
    J_A=1e-4,
    J_B=6e-4,
    r_A=0.01,
    r_B=0.05,
    gamma_A=0.2,
    gamma_B=-0.1,
    branch=1.0,
    g=G,
)
