"""Limit states of the reliability literature with closed-form or published answers, as study
evaluators (``x1``, ``x2``, ...): ``linear`` = 3 x1 − 2 x2 (normal inputs: FORM is exact),
``cubic`` = x1³ + x2³ (Grooteman 2008, Struct. Saf. 30:533, with x_i ~ N(10, 5), N(9.9, 5) and
failure below 18)."""

from __future__ import annotations

from . import instrument
from .analytic import _vector


def limit_states(params, **options):
    done = instrument(params, **options)
    x = _vector(params)
    return done({"scalars": {"linear": float(3.0 * x[0] - 2.0 * x[1]), "cubic": float(x[0] ** 3 + x[1] ** 3)}})


def linear_capacity(params, **options):
    """A reliability-based design with a closed-form answer: cost x1² + x2², capacity
    x1 + 2 x2 − x3.  With x1, x2 ~ N(d_i, 0.5) and x3 ~ N(0, 1), P(capacity < 10) ≤ Φ(−3) means
    d1 + 2 d2 ≥ 10 + 3·√(0.25 + 1 + 1) = 14.5, so the optimum is d = 14.5 (1, 2) / 5 = (2.9, 5.8)
    with cost 42.05."""
    done = instrument(params, **options)
    x = _vector(params)
    return done({"scalars": {"cost": float(x[0] ** 2 + x[1] ** 2), "capacity": float(x[0] + 2.0 * x[1] - x[2])}})


def youn_choi(params, **options):
    """The two-variable, three-constraint RBDO benchmark (Youn & Choi 2004, Struct. Multidisc.
    Optim. 27:... as recalled [R]; also Youn, Choi & Du 2005): cost x1 + x2, limit states
    G1 = x1² x2 / 20 − 1, G2 = (x1 + x2 − 5)² / 30 + (x1 − x2 − 12)² / 120 − 1,
    G3 = 80 / (x1² + 8 x2 + 5) − 1, failure G_i < 0, x_i ~ N(d_i, 0.3)."""
    done = instrument(params, **options)
    x1, x2 = _vector(params)[:2]
    return done(
        {
            "scalars": {
                "cost": float(x1 + x2),
                "g1": float(x1**2 * x2 / 20 - 1),
                "g2": float((x1 + x2 - 5) ** 2 / 30 + (x1 - x2 - 12) ** 2 / 120 - 1),
                "g3": float(80 / (x1**2 + 8 * x2 + 5) - 1),
            }
        }
    )


def robust_quadratic(params, **options):
    """A robust design with a closed-form answer: r = (x1 − 3)² + x1 x2 with x2 ~ N(0, 1) noise;
    to first order mean (x1 − 3)² and standard deviation |x1|, so mean + 3 std is smallest at
    x1 = 1.5 (value 6.75)."""
    done = instrument(params, **options)
    x1, x2 = _vector(params)[:2]
    return done({"scalars": {"r": float((x1 - 3.0) ** 2 + x1 * x2)}})
