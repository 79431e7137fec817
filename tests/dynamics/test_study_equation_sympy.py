"""The study's equation (1) is written in absolute segment angles: its M1 + M2 is our
relative-coordinate shoulder moment, and tau_shoulder + tau_elbow counts the elbow twice.

Both Lagrangians of a planar two-link arm with a hand load are derived with sympy
(docs/model.md, "The study's M1, M2 and our relative-coordinate moments").
"""

from __future__ import annotations

import pytest
import sympy as sp

t = sp.symbols("t")
m1, m2, m, l1, l2, i1, i2, g = sp.symbols("m1 m2 m l1 l2 I1 I2 g", positive=True)
UPPER_COM = sp.Rational(449, 1000)  # the study's Table 1
FORE_COM = sp.Rational(382, 1000)


def _lagrangian(phi1: sp.Expr, phi2: sp.Expr) -> sp.Expr:
    """T - V with the study's Table 1 geometry; phi1, phi2 are the absolute segment angles
    (from the vertical), the load m a point mass at the forearm's end."""

    def point(*terms: tuple[sp.Expr, sp.Expr]) -> tuple[sp.Expr, sp.Expr]:
        return (
            sum(r * sp.sin(a) for r, a in terms),
            sum(r * sp.cos(a) for r, a in terms),
        )

    com1 = point((UPPER_COM * l1, phi1))
    com2 = point((l1, phi1), (FORE_COM * l2, phi2))
    hand = point((l1, phi1), (l2, phi2))

    def speed2(p: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
        return sp.diff(p[0], t) ** 2 + sp.diff(p[1], t) ** 2

    kinetic = (
        (m1 * speed2(com1) + m2 * speed2(com2) + m * speed2(hand)) / 2
        + i1 * sp.diff(phi1, t) ** 2 / 2
        + i2 * sp.diff(phi2, t) ** 2 / 2
    )
    potential = g * (m1 * com1[1] + m2 * com2[1] + m * hand[1])
    return kinetic - potential


def _generalized_forces(lagrangian: sp.Expr, coordinates: list[sp.Function]) -> list[sp.Expr]:
    return [
        sp.diff(sp.diff(lagrangian, sp.diff(q, t)), t) - sp.diff(lagrangian, q) for q in coordinates
    ]


def _derive() -> tuple[list[sp.Expr], list[sp.Expr], dict]:
    th1, th2 = sp.Function("theta1")(t), sp.Function("theta2")(t)
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    absolute = _generalized_forces(_lagrangian(th1, th2), [th1, th2])
    relative = _generalized_forces(_lagrangian(q1, q1 + q2), [q1, q2])
    # the absolute-angle forces along the relative motion theta1 = q1, theta2 = q1 + q2
    to_relative = {th1: q1, th2: q1 + q2}
    absolute_on_relative = [sp.expand(expr.subs(to_relative).doit()) for expr in absolute]
    return absolute, relative, {"absolute_on_relative": absolute_on_relative, "th": (th1, th2)}


@pytest.fixture(scope="module")
def derived() -> tuple[list[sp.Expr], list[sp.Expr], dict]:
    """The derivation (seconds of sympy), run once by the worker that runs this module
    rather than at import, which every xdist worker pays while collecting."""
    return _derive()


def _zero(expr: sp.Expr) -> bool:
    """Whether ``expr`` is identically zero (trigonometric sums expanded, then collected)."""
    expanded = sp.expand(sp.expand_trig(sp.expand(expr)))
    return expanded == 0 or sp.trigsimp(expanded) == 0


def test_study_m1_plus_m2_is_the_relative_shoulder_moment(derived) -> None:
    _, relative, extra = derived
    m1_abs, m2_abs = extra["absolute_on_relative"]
    tau_shoulder, tau_elbow = relative
    assert _zero(tau_shoulder - (m1_abs + m2_abs))
    assert _zero(tau_elbow - m2_abs)
    assert _zero(m1_abs - (tau_shoulder - tau_elbow))


def test_shoulder_plus_elbow_counts_the_elbow_twice(derived) -> None:
    _, relative, extra = derived
    m1_abs, m2_abs = extra["absolute_on_relative"]
    tau_shoulder, tau_elbow = relative
    assert _zero(tau_shoulder + tau_elbow - (m1_abs + 2 * m2_abs))
    assert not _zero(tau_shoulder + tau_elbow - (m1_abs + m2_abs))


def test_absolute_equation_has_the_studys_terms(derived) -> None:
    absolute, _, extra = derived
    th1, th2 = extra["th"]
    dd1, dd2 = sp.diff(th1, t, 2), sp.diff(th2, t, 2)
    m1_abs, m2_abs = (sp.expand(expr) for expr in absolute)
    m11 = sp.expand(m1_abs.coeff(dd1))
    m12 = sp.expand(m1_abs.coeff(dd2))
    m21 = sp.expand(m2_abs.coeff(dd1))
    # 0.2016 = 0.449^2: the upper arm's COM term of M11
    assert _zero(m11 - (i1 + UPPER_COM**2 * m1 * l1**2 + (m2 + m) * l1**2))
    assert sp.Rational(201601, 1000000) == UPPER_COM**2  # printed as 0.2016
    # the coupling is P l1 l2 cos(theta1 - theta2) with P l2 the composite COM moment
    p_l2 = FORE_COM * m2 * l2 + m * l2
    assert _zero(m12 - p_l2 * l1 * sp.cos(th1 - th2))
    assert _zero(m12 - m21)
    # gravity: separate sin(theta1) and sin(theta2) terms
    still = {sp.diff(th1, t): 0, sp.diff(th2, t): 0, dd1: 0, dd2: 0}
    g1 = sp.expand(m1_abs.subs(still))
    g2 = sp.expand(m2_abs.subs(still))
    assert _zero(g1 + (UPPER_COM * m1 + m2 + m) * g * l1 * sp.sin(th1))
    assert _zero(g2 + p_l2 * g * sp.sin(th2))
