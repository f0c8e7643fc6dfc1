"""Kriging, RBF and neural-network surfaces, the sequential strategy and Sobol indices."""

import json
import warnings

import numpy as np
import pytest
from scipy.stats import qmc

import neckopt
from conftest import QUICK_ASA, STUDIES, kill_repeatedly, resume_matches_reference, variant
from neckopt.analysis.sensitivity import sobol_indices
from neckopt.space import Region
from neckopt.surrogate import make_surface

warnings.filterwarnings("ignore", module="sklearn")


def f2(X):
    return np.sin(2 * X[:, 0]) * np.cos(X[:, 1]) + 0.3 * X[:, 0] * X[:, 1]


def f6(X):
    return np.sum(np.sin(X) * np.arange(1, 7) / 6, axis=1) + 0.2 * X[:, 0] * X[:, 5]


# (surface, function, dimension, points, relative RMSE bound on 1000 random points)
ACCURACY = [
    ("kriging", f2, 2, 30, 0.005),
    ("rbf", f2, 2, 30, 0.06),
    ("neural", f2, 2, 30, 0.05),
    ("kriging", f6, 6, 60, 0.05),
    ("rbf", f6, 6, 60, 0.07),
    ("neural", f6, 6, 60, 0.07),
]


@pytest.mark.slow
@pytest.mark.parametrize("kind,f,n,N,bound", ACCURACY, ids=[f"{a[0]}-{a[2]}d-{a[3]}" for a in ACCURACY])
def test_surface_reproduces_a_smooth_function(kind, f, n, N, bound):
    region = Region(-np.ones(n), np.ones(n))
    X = qmc.LatinHypercube(n, optimization="random-cd", rng=0).random(N) * 2 - 1
    Xt = np.random.default_rng(1).uniform(-1, 1, (1000, n))
    s = make_surface(kind, seed=0).fit(X, f(X), region)
    err = np.sqrt(np.mean((s.predict(Xt) - f(Xt)) ** 2)) / np.std(f(Xt))
    assert err < bound, err
    x0 = Xt[0]
    h = 1e-5
    fd = [(s.predict(x0 + h * np.eye(n)[k]) - s.predict(x0 - h * np.eye(n)[k])) / (2 * h) for k in range(n)]
    assert s.gradient(x0) == pytest.approx(fd, rel=1e-3, abs=1e-4)


def _data(n=3, N=25, seed=2):
    X = qmc.LatinHypercube(n, rng=seed).random(N) * 4 - 2
    return X, f6(np.hstack([X, X])[:, :6]), Region(-2 * np.ones(n), 2 * np.ones(n))


@pytest.mark.parametrize(
    "structure,kernel",
    [("single", "gaussian"), ("additive", "gaussian"), ("single", "matern32"), ("additive", "matern52")],
)
@pytest.mark.slow
def test_kriging_leave_one_out_equals_refits_with_its_hyper_parameters(structure, kernel):
    from sklearn.gaussian_process import GaussianProcessRegressor

    from neckopt.surrogate.kriging import KrigingSurface

    X, y, region = _data()
    s = KrigingSurface(seed=0, kernel=kernel, structure=structure).fit(X, y, region)
    x0, h = np.array([0.3, -0.5, 1.1]), 1e-5
    fd = [(s.predict(x0 + h * np.eye(3)[k]) - s.predict(x0 - h * np.eye(3)[k])) / (2 * h) for k in range(3)]
    assert s.gradient(x0) == pytest.approx(fd, rel=1e-4, abs=1e-6)
    assert s.predict(X) == pytest.approx(s.gp.predict(region.to_unit(X)), abs=1e-8)  # our mean = sklearn's
    gp = s.gp
    mu, sd = y.mean(), y.std()
    Z = region.to_unit(X)
    ref = []
    for i in range(len(y)):
        m = np.arange(len(y)) != i
        g = GaussianProcessRegressor(gp.kernel_, optimizer=None, normalize_y=False).fit(Z[m], (y[m] - mu) / sd)
        ref.append(y[i] - (g.predict(Z[i : i + 1])[0] * sd + mu))
    assert s.loo_residuals.ravel() == pytest.approx(ref, rel=1e-5, abs=1e-7)  # numerical tolerance of the inversions


@pytest.mark.parametrize(
    "kernel,outputs,nugget",
    [
        ("single", 1, "fitted"),
        ("single", 3, "fitted"),
        ("additive", 1, "fitted"),
        ("additive", 3, "fitted"),
        ("single", 1, 1e-4),
        ("additive", 3, 0.0),
    ],
)
def test_the_closed_form_likelihood_equals_scikit_learns_value_and_gradient(kernel, outputs, nugget):
    """The Kriging hyper-parameter search evaluates the log marginal likelihood in closed form;
    scikit-learn's kernel objects give the same value and gradient at random hyper-parameters
    inside the bounds, for one output and for several (a history's basis scores)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    from neckopt.surrogate.kriging import _gp_class, _kernel

    rng = np.random.default_rng(4)
    Z = rng.uniform(-1, 1, (30, 3))
    T = (
        np.column_stack([f6(np.hstack([Z, Z])) + k * Z[:, 0] for k in range(outputs)])
        if outputs > 1
        else f6(np.hstack([Z, Z]))
    )
    ref = GaussianProcessRegressor(_kernel(kernel, 3, nugget=nugget), normalize_y=True, optimizer=None).fit(Z, T)
    fast = _gp_class()(_kernel(kernel, 3, nugget=nugget), normalize_y=True, optimizer=None).fit(Z, T)
    assert fast._closed is not None  # the closed form, not sklearn's own
    bounds = ref.kernel_.bounds
    for theta in rng.uniform(bounds[:, 0], np.minimum(bounds[:, 1], 2.0), (5, len(bounds))):
        value, grad = ref.log_marginal_likelihood(theta, eval_gradient=True)
        assert fast.log_marginal_likelihood(theta, eval_gradient=True)[0] == pytest.approx(value, rel=1e-9)
        assert fast.log_marginal_likelihood(theta, eval_gradient=True)[1] == pytest.approx(grad, rel=1e-6, abs=1e-6)
        assert fast.log_marginal_likelihood(theta) == pytest.approx(value, rel=1e-9)


@pytest.mark.slow
def test_a_linear_trend_kriging_reproduces_a_linear_function_away_from_its_points():
    """Regression-kriging with a linear trend is exact for a linear function everywhere in the
    region, its slope is the gradient and every leave-one-out residual vanishes; with the constant
    trend the GP only approximates it away from the points (the runs cover a corner of the region)."""
    from neckopt.surrogate.kriging import KrigingSurface

    rng = np.random.default_rng(5)
    lo, hi = np.array([0.0, 10.0, -1.0]), np.array([2.0, 20.0, 1.0])
    b = np.array([3.0, -0.5, 2.0])
    X = lo + (hi - lo) * rng.uniform(0.0, 0.4, (15, 3))  # a corner of the region
    Xt = lo + (hi - lo) * rng.uniform(0.6, 1.0, (50, 3))  # the opposite corner
    f = lambda P: 4.0 + P @ b  # noqa: E731
    region = Region(lo, hi)
    lin = KrigingSurface(seed=0, trend="linear").fit(X, f(X), region)
    assert lin.predict(Xt) == pytest.approx(f(Xt), rel=1e-9, abs=1e-9)
    assert lin.gradient(Xt[0]) == pytest.approx(b, rel=1e-8)
    assert np.abs(lin.loo_residuals).max() < 1e-9
    const = KrigingSurface(seed=0).fit(X, f(X), region)
    assert np.abs(const.predict(Xt) - f(Xt)).max() > 1e-4


def test_linear_trend_leave_one_out_equals_refits_of_trend_and_gp():
    """Each leave-one-out residual of regression-kriging is that of the trend refitted without the
    point and the GP (its hyper-parameters fixed) refitted to the other points' residuals."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    from neckopt.surrogate.kriging import KrigingSurface

    X, y, region = _data()
    s = KrigingSurface(seed=0, trend="linear", kernel="matern52").fit(X, y, region)
    Z = region.to_unit(X)
    F = np.column_stack([np.ones(len(Z)), Z])
    mu, sd = s.gp._y_train_mean, s.gp._y_train_std
    ref = []
    for i in range(len(y)):
        m = np.arange(len(y)) != i
        beta = np.linalg.lstsq(F[m], y[m], rcond=None)[0]
        r = y - F @ beta
        g = GaussianProcessRegressor(s.gp.kernel_, optimizer=None, normalize_y=False).fit(Z[m], (r[m] - mu) / sd)
        ref.append(y[i] - F[i] @ beta - (g.predict(Z[i : i + 1])[0] * sd + mu))
    assert s.loo_residuals == pytest.approx(ref, rel=1e-5, abs=1e-7)


@pytest.mark.parametrize("kernel,nu", [("gaussian", None), ("matern32", 1.5), ("matern52", 2.5)])
def test_the_kriging_mean_and_gradient_are_scikit_learns_for_each_kernel(kernel, nu):
    """With the hyper-parameters the fit found, scikit-learn's GaussianProcessRegressor on its own
    RBF or Matern kernel (not neckopt's) predicts what the surface predicts, and the surface's
    analytic gradient is the central difference of scikit-learn's mean."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

    from neckopt.surrogate.kriging import KrigingSurface

    X, y, region = _data()
    s = KrigingSurface(seed=0, kernel=kernel, structure="single").fit(X, y, region)
    p = s.gp.kernel_.get_params()
    c, ell, noise = p["k1__k1__constant_value"], p["k1__k2__length_scale"], p["k2__noise_level"]
    rho = RBF(ell, "fixed") if nu is None else Matern(ell, "fixed", nu=nu)
    assert type(s.gp.kernel_.k1.k2) is type(rho) and (nu is None or s.gp.kernel_.k1.k2.nu == nu)
    ref = GaussianProcessRegressor(
        ConstantKernel(c, "fixed") * rho + WhiteKernel(noise, "fixed"), optimizer=None, normalize_y=True
    ).fit(region.to_unit(X), y)
    Xt = np.random.default_rng(3).uniform(-2, 2, (40, 3))
    assert s.predict(Xt) == pytest.approx(ref.predict(region.to_unit(Xt)), rel=1e-9, abs=1e-9)
    h = 1e-6
    for x in Xt[:3]:
        fd = [
            (ref.predict(region.to_unit(x + h * e)[None])[0] - ref.predict(region.to_unit(x - h * e)[None])[0])
            / (2 * h)
            for e in np.eye(3)
        ]
        assert s.gradient(x) == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_a_fixed_nugget_is_kept_and_a_zero_nugget_interpolates_the_runs():
    from neckopt.surrogate.kriging import KrigingSurface

    X, y, region = _data()
    y = y + 0.05 * np.random.default_rng(8).standard_normal(len(y))  # noisy runs
    fixed = KrigingSurface(seed=0, nugget=0.01, structure="single").fit(X, y, region)
    assert fixed.gp.kernel_.k2.noise_level == 0.01
    exact = KrigingSurface(seed=0, nugget=0.0, structure="single").fit(X, y, region)
    assert exact.predict(X) == pytest.approx(y, abs=1e-6 * np.ptp(y))
    assert np.abs(fixed.predict(X) - y).max() > 1e-3 * np.ptp(y)  # smooths, does not interpolate


def test_rbf_leave_one_out_by_rippa_equals_scipy_refits():
    from scipy.interpolate import RBFInterpolator

    X, y, region = _data()
    s = make_surface("rbf").fit(X, y, region)
    Z = region.to_unit(X)
    ref = [
        y[i]
        - RBFInterpolator(
            np.delete(Z, i, 0), np.delete(y, i), kernel="thin_plate_spline", degree=1, smoothing=s.smoothing_
        )(Z[i : i + 1])[0]
        for i in range(len(y))
    ]
    assert s.loo_residuals == pytest.approx(ref, rel=1e-8, abs=1e-10)


@pytest.mark.slow
def test_neural_leave_one_out_is_the_refit_of_each_left_out_point():
    from neckopt.surrogate.neural import NeuralSurface

    X, y, region = _data(N=14)
    s = NeuralSurface(seed=3, members=2, loo=True).fit(X, y, region)
    for i in (0, 7):
        m = np.arange(len(y)) != i
        other = NeuralSurface(seed=3, members=2, loo=False).fit(X[m], y[m], region)
        assert s.loo_residuals[i] == pytest.approx(y[i] - other.predict(X[i]), rel=1e-9)


@pytest.mark.slow
def test_history_surfaces_through_a_reduced_basis():
    t = np.linspace(0, 1, 400)
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (30, 2))
    Y = np.array([np.sin(2 * np.pi * (t - 0.2 * a)) * (1 + b) for a, b in X])
    region = Region(np.zeros(2), np.ones(2))
    for kind in ("kriging", "neural", "rbf"):
        s = make_surface(kind, seed=0).fit(X, Y, region)
        x = np.array([0.4, 0.6])
        truth = np.sin(2 * np.pi * (t - 0.08)) * 1.6
        assert np.sqrt(np.mean((s.predict(x) - truth) ** 2)) < 0.05, kind
        assert s.gradient(x).shape == (400, 2)
        assert s.diagnostics.press.shape == (400,)


def ishigami(X, a=7.0, b=0.1):
    return np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])


@pytest.mark.slow
def test_sobol_indices_of_ishigami_on_a_kriging_surface():
    """Analytic: S1 = 0.314, 0.442, 0; ST = 0.558, 0.442, 0.244, from 100 points.  (A single
    product kernel gives ST of x2 ≈ 0.50 here; the evidence picks the additive kernel.)"""
    lo, hi = -np.pi * np.ones(3), np.pi * np.ones(3)
    X = qmc.LatinHypercube(3, optimization="random-cd", rng=0).random(100) * 2 * np.pi - np.pi
    s = make_surface("kriging", seed=0).fit(X, ishigami(X), Region(lo, hi))
    r = sobol_indices(lambda P: {"y": s.predict(P)}, ["x1", "x2", "x3"], lo, hi, n_base=8192, seed=1)["y"]
    assert list(r["S1"]) == pytest.approx([0.314, 0.442, 0.0], abs=0.02)
    assert list(r["ST"]) == pytest.approx([0.558, 0.442, 0.244], abs=0.02)


def test_sobol_indices_of_a_linear_function_are_the_squared_standardised_coefficients():
    lo, hi = np.array([0.0, -1.0, 10.0]), np.array([1.0, 3.0, 11.0])
    b = np.array([2.0, 1.0, -3.0])
    X = np.random.default_rng(0).uniform(lo, hi, (20, 3))
    s = make_surface("linear").fit(X, X @ b, Region(lo, hi))
    r = sobol_indices(lambda P: {"y": s.predict(P)}, ["a", "b", "c"], lo, hi, n_base=16384, seed=2)["y"]
    var = b**2 * (hi - lo) ** 2 / 12
    assert list(r["S1"]) == pytest.approx(list(var / var.sum()), abs=0.01)
    assert list(r["ST"]) == pytest.approx(list(var / var.sum()), abs=0.01)


@pytest.mark.slow
def test_kriging_sequential_study_finds_hartmann3_and_writes_sensitivity(tmp_path):
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="h3-kriging",
        analysis__report=True,
        strategy__type="sequential",
        strategy__surface="kriging",
        strategy__points=10,
        strategy__iterations=5,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.best.objective < -3.8
    import pandas as pd

    sens = pd.read_csv(tmp_path / "out" / "sensitivity.csv")
    assert set(sens["parameter"]) == {"x1", "x2", "x3"} and set(sens["response"]) >= {"f"}
    assert "Global sensitivity" in (tmp_path / "out" / "report.html").read_text()


@pytest.mark.slow
def test_kriging_sequential_resumes_after_sigkill_without_running_a_point_twice(tmp_path):
    log, ref_log = tmp_path / "killed.log", tmp_path / "ref.log"
    (tmp_path / "ref").mkdir()
    common = dict(
        strategy__type="sequential",
        strategy__surface="kriging",
        strategy__points=8,
        strategy__iterations=4,
        **QUICK_ASA,
    )
    ref = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path / "ref",
        name="h3-ks",
        evaluator__options={"delay": 0.05, "log": str(ref_log)},
        **common,
    )
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="h3-ks",
        evaluator__options={"delay": 0.05, "log": str(log)},
        **common,
    )
    neckopt.run_study(ref, output=tmp_path / "ref-out")
    reference = json.loads((tmp_path / "ref-out" / "summary.json").read_text())
    out = tmp_path / "out"
    in_flight = kill_repeatedly(study, out, log, (5, 11))
    resume_matches_reference(study, out, log, reference, in_flight)
