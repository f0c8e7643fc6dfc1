import numpy as np
import pytest

from neckopt.space import Space
from neckopt.strategy.domain_reduction import contraction, next_region

LS = dict(gamma_pan=1.0, gamma_osc=0.6, eta=0.6)


def test_pure_zoom_when_the_optimum_stays_at_the_centre():
    mv = contraction([0.5], [0.5], [1.0], [0.7], **LS)
    assert mv.contraction[0] == pytest.approx(0.6)  # λ = η
    assert mv.range[0] == pytest.approx(0.6)


def test_pure_pan_when_the_optimum_is_on_the_face_again_in_the_same_direction():
    mv = contraction([0.5], [1.0], [1.0], [1.0], **LS)  # d = 1, previous d = 1 -> ĉ = 1
    assert mv.d[0] == pytest.approx(1.0) and mv.c_hat[0] == pytest.approx(1.0)
    assert mv.contraction[0] == pytest.approx(1.0)  # γ_pan = 1: no contraction


def test_full_oscillation_is_damped_by_gamma_osc():
    mv = contraction([0.5], [0.0], [1.0], [1.0], **LS)  # d = -1 after +1
    assert mv.c_hat[0] == pytest.approx(-1.0)
    assert mv.contraction[0] == pytest.approx(0.6)  # λ = γ_osc


def test_worked_example_of_the_reference():
    # d_k = 0.5, d_{k-1} = -0.5, η = 0.6, γ_osc = 0.6: c = -0.25, ĉ = -0.5, γ = 0.70, λ = 0.65
    mv = contraction([0.0], [0.25], [1.0], [-0.5], **LS)
    assert mv.d[0] == pytest.approx(0.5)
    assert mv.c_hat[0] == pytest.approx(-0.5)
    assert mv.gamma[0] == pytest.approx(0.70)
    assert mv.contraction[0] == pytest.approx(0.65)


def test_region_is_shifted_back_inside_keeping_its_size_and_never_below_the_minimum():
    space = Space(("a", "b"), np.array([0.0, 0.0]), np.array([10.0, 1.0]))
    reg, mv = next_region(space, [5.0, 0.5], [9.5, 0.5], [10.0, 1.0], [0.0, 0.0], min_range=0.3, **LS)
    assert reg.width[0] == pytest.approx(mv.range[0])  # size kept
    assert reg.upper[0] == pytest.approx(10.0)
    assert reg.width[1] == pytest.approx(0.6)  # zoom on b
    reg, mv = next_region(space, [5.0, 0.5], [5.0, 0.5], [3.1, 0.31], [0.0, 0.0], min_range=0.3, **LS)
    assert reg.width == pytest.approx([3.0, 0.3])  # clamped at 30 % of the widths
    trimmed = space.region_around([9.5, 0.5], [4.0, 0.5], "trim")
    assert trimmed.lower[0] == pytest.approx(7.5) and trimmed.upper[0] == pytest.approx(10.0)


def test_agrees_with_bayes_opt_sequential_domain_reduction():
    """bayes_opt implements the same Stander–Craig rule (with trimming at the bounds); fed the
    same optima, both give the same regions."""
    from bayes_opt import SequentialDomainReductionTransformer
    from bayes_opt.target_space import TargetSpace

    pbounds = {"x": (-2.0, 3.0), "y": (0.0, 10.0)}
    ts = TargetSpace(None, pbounds)
    g_osc, g_pan, eta = 0.6, 1.0, 0.8
    sdr = SequentialDomainReductionTransformer(gamma_osc=g_osc, gamma_pan=g_pan, eta=eta)
    sdr.initialize(ts)
    space = Space(("x", "y"), np.array([-2.0, 0.0]), np.array([3.0, 10.0]))
    lo, hi = space.lower.copy(), space.upper.copy()
    x_prev = 0.5 * (lo + hi)
    r = eta * (hi - lo)  # bayes_opt's initialise applies one pure zoom
    d_prev = np.zeros(2)
    rng = np.random.default_rng(3)
    target = 0.0
    for step in range(12):
        x_new = rng.uniform(lo, hi)
        if step % 3 == 0:  # some moves to a face, to exercise panning and oscillation
            x_new[0] = hi[0] if step % 2 else lo[0]
        target += 1.0
        ts.register({"x": x_new[0], "y": x_new[1]}, target)
        theirs = sdr.transform(ts)
        reg, mv = next_region(
            space, x_prev, x_new, r, d_prev, gamma_pan=g_pan, gamma_osc=g_osc, eta=eta, min_range=1e-12, boundary="trim"
        )
        assert reg.lower == pytest.approx([theirs["x"][0], theirs["y"][0]], abs=1e-12)
        assert reg.upper == pytest.approx([theirs["x"][1], theirs["y"][1]], abs=1e-12)
        assert mv.range == pytest.approx(sdr.r)
        lo, hi = reg.lower, reg.upper
        x_prev, r, d_prev = x_new, mv.range, mv.d
