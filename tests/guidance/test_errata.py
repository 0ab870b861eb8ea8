"""The errata as data (guidance/errata.py): each names its equations, and the claims that
can be checked against the code are (Eq. 55's third derivative of sin(2 pi s))."""

import math

import numpy as np

from auvdock.guidance.errata import IDVD_DECISIONS, Decision
from auvdock.guidance.idvd import _basis
from auvdock.reproduce.writer import errata


def test_every_entry_names_its_equations_and_kind():
    assert len(IDVD_DECISIONS) >= 8
    for d in IDVD_DECISIONS:
        assert d.equations.startswith("Eq") and "(" in d.equations and d.kind in ("erratum", "decision") and len(d.text) > 40
    assert errata() == [f"- {d.equations} ({d.kind}): {d.text}" for d in IDVD_DECISIONS]
    try:
        Decision("Eq. (1)", "typo", "x")
    except ValueError:
        pass
    else:
        raise AssertionError("an unknown kind is refused")


def test_eq55_uses_the_true_third_derivative_of_sin_2pi_s():
    """The erratum says the paper's -8 pi^2 is wrong: the basis's third derivative of
    sin(2 pi s) (column 7) is -8 pi^3 cos(2 pi s), and of sin(pi s) (column 6) -pi^3 cos(pi s)."""
    s = np.linspace(0.0, 1.0, 11)
    d3 = _basis(s, 3)
    assert np.allclose(d3[:, 7], -8 * math.pi**3 * np.cos(2 * math.pi * s), rtol=0, atol=1e-9)
    assert np.allclose(d3[:, 6], -(math.pi**3) * np.cos(math.pi * s), rtol=0, atol=1e-9)
