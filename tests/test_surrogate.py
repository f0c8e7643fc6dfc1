import numpy as np
import pytest

from neckopt.space import Region
from neckopt.surrogate import PolynomialSurface


def _data(n=20, seed=0, noise=0.0):
    rng = np.random.default_rng(seed)
    X = rng.uniform([0, -1, 10], [2, 1, 20], (n, 3))
    y = 3 + 2 * X[:, 0] - X[:, 1] + 0.1 * X[:, 2] + 0.5 * X[:, 0] * X[:, 1] + X[:, 1] ** 2 - 0.01 * X[:, 2] ** 2
    return X, y + noise * rng.normal(size=n), Region(np.array([0.0, -1, 10]), np.array([2.0, 1, 20]))


def test_exact_recovery_of_a_known_quadratic():
    X, y, region = _data()
    s = PolynomialSurface("quadratic").fit(X, y, region)
    Xt, yt, _ = _data(50, seed=1)
    assert np.allclose(s.predict(Xt), yt, atol=1e-9)
    assert s.diagnostics.r2[0] == pytest.approx(1.0)
    assert s.diagnostics.rmse[0] < 1e-10


def test_press_equals_explicit_leave_one_out_refits():
    X, y, region = _data(18, noise=0.3)
    for kind in ("linear", "elliptic", "interaction", "quadratic"):
        s = PolynomialSurface(kind).fit(X, y, region)
        loo = []
        for i in range(len(y)):
            m = np.arange(len(y)) != i
            loo.append(y[i] - PolynomialSurface(kind).fit(X[m], y[m], region).predict(X[i]))
        assert s.diagnostics.press[0] == pytest.approx(np.sum(np.square(loo)), rel=1e-9, abs=1e-12)


def test_adjusted_r2_and_t_values_match_statsmodels_formulas():
    X, y, region = _data(25, noise=0.5)
    s = PolynomialSurface("linear").fit(X, y, region)
    F = np.column_stack([np.ones(len(X)), region.to_unit(X)])
    beta, res, *_ = np.linalg.lstsq(F, y, rcond=None)
    sse = float(res[0])
    sst = float(np.sum((y - y.mean()) ** 2))
    N, p = F.shape
    assert s.diagnostics.r2_adj[0] == pytest.approx(1 - (sse / (N - p)) / (sst / (N - 1)))
    cov = sse / (N - p) * np.linalg.inv(F.T @ F)
    t = beta / np.sqrt(np.diag(cov))
    table = s.coefficient_table(["a", "b", "c"])
    assert [r["t_value"] for r in table] == pytest.approx(list(t))


def test_gradient_matches_finite_differences():
    X, y, region = _data(30, noise=0.1)
    s = PolynomialSurface("quadratic").fit(X, y, region)
    x0 = np.array([0.7, 0.2, 13.0])
    h = 1e-6 * region.width
    fd = [(s.predict(x0 + np.eye(3)[k] * h[k]) - s.predict(x0 - np.eye(3)[k] * h[k])) / (2 * h[k]) for k in range(3)]
    assert s.gradient(x0) == pytest.approx(fd, rel=1e-6)


def test_history_surface_equals_one_surface_per_sample():
    X, y, region = _data(15, noise=0.2)
    t = np.linspace(0, 1, 40)
    Y = np.outer(y, np.sin(3 * t)) + np.outer(X[:, 0], t)
    H = PolynomialSurface("linear").fit(X, Y, region)
    for j in (0, 17, 39):
        single = PolynomialSurface("linear").fit(X, Y[:, j], region)
        assert H.predict(X[3])[j] == pytest.approx(single.predict(X[3]))
        assert H.diagnostics.press[j] == pytest.approx(single.diagnostics.press[0])
    assert H.gradient(X[0]).shape == (40, 3)


def test_fit_surfaces_returns_scalars_then_curves_as_it_takes_them():
    """The scalar surface predicts a number, the history surface the history (40 samples)."""
    from neckopt.surrogate import fit_surfaces

    X, y, region = _data(15)
    Y = np.outer(y, np.ones(40))
    scalars, curves = fit_surfaces("linear", X, {"s": y}, {"h": Y}, region)
    assert list(scalars) == ["s"] and list(curves) == ["h"]
    assert np.shape(scalars["s"].predict(X[0])) == () and np.shape(curves["h"].predict(X[0])) == (40,)
    assert fit_surfaces("linear", X, {"s": y}, {"h": Y}, region).curves["h"].predict(X[2]) == pytest.approx(
        PolynomialSurface("linear").fit(X, Y, region).predict(X[2])
    )


def test_too_few_or_degenerate_points_are_errors():
    X, y, region = _data(5)
    with pytest.raises(ValueError, match="5 points cannot fit a quadratic surface of 10 terms"):
        PolynomialSurface("quadratic").fit(X, y, region)
    Xd = np.tile(X[:1], (8, 1))
    with pytest.raises(ValueError, match=r"the points do not determine a linear surface \(rank 1 of 4\)"):
        PolynomialSurface("linear").fit(Xd, y[:1].repeat(8), region)


def test_metamodel_objective_shortcut_equals_the_mse_of_the_predicted_curves():
    """The optimiser's MSE (QR form on the model row) against the mean squared residual of the
    predicted curves, term by term, and its gradient against finite differences."""
    from types import SimpleNamespace

    from neckopt.objectives import CurveTerm, ScalarTerm, SurrogateObjective

    rng = np.random.default_rng(4)
    region = Region(np.array([0.0, 1.0, -2.0]), np.array([1.0, 3.0, 2.0]))
    X = rng.uniform(region.lower, region.upper, (15, 3))
    t = np.linspace(0, 1, 200)
    curves, terms = {}, []
    for j, (w, scale) in enumerate([(1.0, 2.0), (0.3, 0.5)]):
        Y = np.sin(2 * np.pi * (t[None, :] - 0.1 * X[:, :1])) * (1 + X[:, 1:2] * X[:, 2:3] * (j + 1))
        curves[f"c{j}"] = PolynomialSurface("quadratic").fit(X, Y, region)
        terms.append(CurveTerm(f"c{j}", w, f"c{j}", t, np.cos(3 * t) * (j + 1), scale))
    scalars = {"s": PolynomialSurface("quadratic").fit(X, X[:, 0] ** 2 - X[:, 2], region)}
    terms.append(ScalarTerm("s", 0.7, "s", 1.0))
    model = SurrogateObjective(SimpleNamespace(terms=terms, constraints=[]), scalars, curves)
    for x in rng.uniform(region.lower, region.upper, (5, 3)):
        pred = model.predict(x)
        ref = sum(tt.weight * tt.from_prediction(pred)[0] for tt in terms)
        assert model.fun(x) == pytest.approx(ref, rel=1e-12)
        h = 1e-6
        fd = [(model.fun(x + h * e) - model.fun(x - h * e)) / (2 * h) for e in np.eye(3)]
        assert model.grad(x) == pytest.approx(fd, rel=1e-6, abs=1e-8)
        values = model.term_values_many(x[None, :])
        assert {k: v[0] for k, v in values.items()} == pytest.approx(
            {tt.name: tt.from_prediction(pred)[0] for tt in terms}, rel=1e-12
        )
