"""Bayesian calibration (strategy ``bayes``): the likelihood against closed forms, the sampler's
posterior against a closed-form and a grid-integrated posterior, and a killed study resumed to
the same posterior."""

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import logged_points, resume_flag, run_and_kill_after, run_cli
from neckopt.probabilistic.posterior import (
    CurveLikelihood,
    EnsembleChain,
    Prior,
    diagnostics,
    effective_count,
    marginal_log_likelihood,
)


def test_unknown_noise_quadrature_equals_the_student_t_closed_form_and_a_dense_integral():
    """Without emulator variance the marginal over a log-uniform σ is ∝ SSR^(−n/2) (Gelman et al.,
    BDA3 §3.2): the quadrature's differences between residual vectors equal the closed form's;
    with variance it equals a 20 001-node trapezoid over the prior's whole range."""
    rng = np.random.default_rng(1)
    r = rng.normal(0.0, 0.3, (3, 200)) * np.array([[1.0], [2.0], [0.5]])
    span = (1e-4, 10.0)
    tiny = marginal_log_likelihood(r, np.full_like(r, 1e-14), None, span)
    closed = -100.0 * np.log(np.sum(r * r, axis=1))
    assert np.allclose(tiny - tiny[0], closed - closed[0], atol=1e-6)
    v = rng.uniform(0.0, 0.2, r.shape)
    got = marginal_log_likelihood(r, v, None, span)
    u = np.linspace(np.log(span[0]), np.log(span[1]), 20_001)
    for i in range(3):
        f = np.concatenate(
            [
                -0.5
                * np.sum(
                    r[i] ** 2 / (np.exp(2 * uu)[:, None] + v[i]) + np.log(2 * np.pi * (np.exp(2 * uu)[:, None] + v[i])),
                    axis=1,
                )
                for uu in np.array_split(u, 20)
            ]
        )
        ref = f.max() + np.log(np.trapezoid(np.exp(f - f.max()), u))
        assert got[i] == pytest.approx(ref, abs=3e-3)


def test_emulator_error_along_a_basis_gives_the_dense_gaussian_and_its_sigma_marginal():
    """An emulator's error Vᵀz along k orthonormal basis curves (z ~ N(0, diag d)): the
    likelihood through Woodbury's identity equals scipy's dense N(r; 0, σ²I + Vᵀ diag(d) V), and
    with σ unknown the marginal equals a 1201-node trapezoid of that dense density over log σ."""
    from scipy.stats import multivariate_normal

    from neckopt.probabilistic.posterior import gaussian_log_likelihood

    rng = np.random.default_rng(4)
    n, k = 40, 4
    V = np.linalg.qr(rng.normal(size=(n, k)))[0].T  # k x n, orthonormal rows
    d = rng.uniform(0.01, 2.0, (3, k))
    r = rng.normal(0.0, 0.3, (3, n)) + rng.normal(0.0, 1.0, (3, k)) @ V
    sigma = 0.3
    got = gaussian_log_likelihood(r, sigma, d, None, V)
    dense = [
        multivariate_normal(np.zeros(n), sigma**2 * np.eye(n) + V.T @ np.diag(di) @ V).logpdf(ri)
        for ri, di in zip(r, d)
    ]
    assert np.allclose(got, dense, rtol=0, atol=1e-8)
    span = (1e-3, 10.0)
    marginal = marginal_log_likelihood(r, d, None, span, V)
    u = np.linspace(np.log(span[0]), np.log(span[1]), 1201)
    for i in range(3):
        f = np.array(
            [
                multivariate_normal(np.zeros(n), np.exp(2 * uu) * np.eye(n) + V.T @ np.diag(d[i]) @ V).logpdf(r[i])
                for uu in u
            ]
        )
        ref = f.max() + np.log(np.trapezoid(np.exp(f - f.max()), u))
        assert marginal[i] == pytest.approx(ref, abs=3e-3)


def test_effective_count_of_ar1_residuals_gives_the_variance_of_their_mean():
    """For AR(1) residuals (ρ = 0.8) a constant offset's posterior sd with the thinned likelihood
    equals the sd of the mean of an AR(1) series, σ √((1+ρ)/((1−ρ) n)) (Wilks eq. 5.12), measured
    over 400 series, within 10 %; with every sample independent it is √9 = 3 times too small."""
    rng = np.random.default_rng(5)
    n, rho, sigma = 2000, 0.8, 1.0
    means, sds = [], []
    for _ in range(400):
        e = np.empty(n)
        e[0] = rng.normal()
        for i in range(1, n):
            e[i] = rho * e[i - 1] + np.sqrt(1 - rho**2) * rng.normal()
        e *= sigma
        n_eff = effective_count(e - e.mean())
        curve = CurveLikelihood("c", e, sigma=sigma, n_eff=n_eff)
        # log L is quadratic in the offset c (model = c): its curvature gives the posterior sd
        ll = curve.log_likelihood(np.array([[-0.1] * n, [0.0] * n, [0.1] * n]))
        sds.append(1.0 / np.sqrt(-(ll[0] - 2 * ll[1] + ll[2]) / 0.01))
        means.append(e.mean())
    expected = sigma * np.sqrt((1 + rho) / ((1 - rho) * n))
    assert np.std(means) == pytest.approx(expected, rel=0.1)  # the formula holds for these series
    assert np.mean(sds) == pytest.approx(expected, rel=0.1)


def _normal(mean, sd):
    import openturns as ot

    return ot.Normal(mean, sd)


def test_linear_gaussian_posterior_mean_and_covariance_equal_the_closed_form():
    """y = a + b t, known noise σ = 0.2 at 15 times, Gaussian prior N(0.5, 1) × N(1, 2) truncated
    far out (±8 sd): the posterior is N(μ, Σ) with Σ = (AᵀA/σ² + Σ₀⁻¹)⁻¹, μ = Σ(Aᵀy/σ² + Σ₀⁻¹μ₀)
    (Bishop, PRML eq. 3.50-3.51).  Tolerances from the ESS ArviZ reports: each mean within 4
    Monte Carlo standard errors sd/√ESS, each variance within 4 √(2/ESS) relatively, the
    correlation within 4 (1 − ρ²)/√ESS."""
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 1.0, 15)
    A = np.column_stack([np.ones_like(t), t])
    sigma, mu0, sd0 = 0.2, np.array([0.5, 1.0]), np.array([1.0, 2.0])
    y = A @ np.array([0.8, 1.7]) + rng.normal(0.0, sigma, len(t))
    S = np.linalg.inv(A.T @ A / sigma**2 + np.diag(1 / sd0**2))
    mu = S @ (A.T @ y / sigma**2 + mu0 / sd0**2)

    curve = CurveLikelihood("y", y, sigma=sigma)
    prior = Prior(mu0 - 8 * sd0, mu0 + 8 * sd0, [_normal(m, s) for m, s in zip(mu0, sd0)])
    chain = EnsembleChain(lambda X: prior.log_pdf(X) + curve.log_likelihood(X @ A.T), prior.draw(128, 3), seed=4)
    chain.advance(800)
    samples, _ = chain.draws(300)
    diag = diagnostics(samples)
    flat = samples.reshape(-1, 2)
    ess = np.minimum(diag["ess_bulk"], diag["ess_tail"])
    assert ess.min() > 1000
    sd = np.sqrt(np.diag(S))
    assert np.all(np.abs(flat.mean(axis=0) - mu) < 4 * sd / np.sqrt(ess))
    assert np.all(np.abs(flat.var(axis=0) / sd**2 - 1) < 4 * np.sqrt(2 / ess))
    rho = S[0, 1] / (sd[0] * sd[1])
    assert abs(np.corrcoef(flat.T)[0, 1] - rho) < 4 * (1 - rho**2) / np.sqrt(ess.min())


def test_banana_posterior_quantiles_equal_a_dense_grid_integration():
    """Observations θ₁ + θ₂² = 1 (σ 0.3) and θ₂ = 0 (σ 1), uniform prior on [−4, 2] × [−3, 3]: a
    curved (banana) posterior.  Each marginal's 5, 25, 50, 75 and 95 % quantiles from the sampler
    (256 walkers: the ensemble's size buys the effective samples a 2 % quantile needs, ~10³)
    equal those of a 1201 × 1201 grid of the exact posterior within 2 % of its 90 % interval."""
    c1 = CurveLikelihood("sum", np.array([1.0]), sigma=0.3)
    c2 = CurveLikelihood("second", np.array([0.0]), sigma=1.0)
    lower, upper = np.array([-4.0, -3.0]), np.array([2.0, 3.0])
    prior = Prior(lower, upper)

    def log_post(X):
        X = np.atleast_2d(X)
        return prior.log_pdf(X) + c1.log_likelihood((X[:, 0] + X[:, 1] ** 2)[:, None]) + c2.log_likelihood(X[:, 1:2])

    chain = EnsembleChain(log_post, prior.draw(256, 1), seed=2)
    chain.advance(1500)
    samples, _ = chain.draws(375)
    assert diagnostics(samples)["ess_bulk"].min() > 1000
    flat = samples.reshape(-1, 2)
    g1, g2 = np.linspace(lower[0], upper[0], 1201), np.linspace(lower[1], upper[1], 1201)
    T1, T2 = np.meshgrid(g1, g2, indexing="ij")
    lp = log_post(np.column_stack([T1.ravel(), T2.ravel()])).reshape(T1.shape)
    p = np.exp(lp - lp.max())
    levels = [0.05, 0.25, 0.5, 0.75, 0.95]
    for axis, grid in ((1, g1), (0, g2)):
        cdf = np.cumsum(p.sum(axis=axis))
        cdf /= cdf[-1]
        exact = np.interp(levels, cdf, grid)
        got = np.quantile(flat[:, 0 if axis == 1 else 1], levels)
        width = exact[-1] - exact[0]
        assert np.all(np.abs(got - exact) < 0.02 * width), (got, exact)


LINE_MODEL = """
import numpy as np
from neckopt.examples import instrument
T = np.linspace(0.0, 1.0, 21)
def line(params, **options):
    done = instrument(params, **options)
    a, b = float(params["a"]), float(params["b"])
    return done({"histories": {"y": (T, a + b * T)}})
"""


def _line_study(tmp_path, name, log, **strategy):
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 21)
    pd.DataFrame({"time": t, "y": 1.0 + 2.0 * t + rng.normal(0, 0.1, len(t))}).to_csv(tmp_path / "obs.csv", index=False)
    (tmp_path / "bayes_line.py").write_text(LINE_MODEL)
    study = {
        "name": name,
        "seed": 1,
        "parameters": {"a": {"lower": -2.0, "upper": 4.0}, "b": {"lower": -1.0, "upper": 5.0}},
        "evaluator": {"type": "python", "function": "bayes_line:line", "options": {"log": str(log)}},
        "responses": {"y": {"history": "y"}},
        "targets": {"obs": {"file": "obs.csv", "noise": 0.1}},
        "objective": {"terms": [{"type": "curve_mse", "response": "y", "target": "obs.y"}]},
        "ratings": [],  # no CORA / ISO 18571 of every run: ISO's 0.3 s a run would be most of the time
        "strategy": {"type": "bayes", **strategy},
        "analysis": {"report": False},
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


DIRECT = {
    "mode": "direct",
    "walkers": 6,
    "steps": 20,
    "iterations": 3,
    "ess": 10,
    "predictive_runs": 5,
    "correlation": "none",
}


@pytest.mark.slow
def test_direct_study_killed_twice_resumes_to_the_same_posterior(tmp_path):
    """The same seed replays the same chain: a study killed with SIGKILL twice and resumed writes
    the posterior.csv of the uninterrupted study, and its stored runs are reused."""
    ref = _line_study(tmp_path, "line-ref", tmp_path / "ref.log", **DIRECT)
    res = run_cli("run", ref, "--output", tmp_path / "ref")
    assert res.returncode == 0, res.stderr
    reference = pd.read_csv(tmp_path / "ref" / "posterior.csv")
    n_runs = len(set(logged_points(tmp_path / "ref.log")))
    assert len(reference) == 6 * (60 - 60 // 2) and n_runs > 300  # the burn-in: the first half

    log = tmp_path / "killed.log"
    study = _line_study(tmp_path, "line-killed", log, **DIRECT)
    out = tmp_path / "killed"
    kills = sum(run_and_kill_after(study, out, log, n) for n in (60, 150))
    res = run_cli("run", study, "--output", out, *resume_flag(out))
    assert res.returncode == 0, res.stderr
    assert kills == 2
    pd.testing.assert_frame_equal(pd.read_csv(out / "posterior.csv"), reference)
    assert len(set(logged_points(log))) == n_runs  # the same points, none added
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == n_runs


@pytest.mark.slow
def test_metamodel_study_posterior_of_a_line_matches_least_squares(tmp_path):
    """On the emulator of y = a + b t (21 times, σ = 0.1 given, uniform prior far wider than the
    posterior) the posterior is the least-squares one, N(β̂, σ²(AᵀA)⁻¹): means within 0.25 sd and
    sds within 15 % (the emulator's own variance may only widen it), with under 40 runs."""
    path = _line_study(
        tmp_path,
        "line-mm",
        tmp_path / "mm.log",
        mode="metamodel",
        steps=200,
        iterations=3,
        ess=150,
        predictive_runs=0,
        correlation="none",
        initial_points=10,
        refine_points=3,
    )
    res = run_cli("run", path, "--output", tmp_path / "mm")
    assert res.returncode == 0, res.stderr
    obs = pd.read_csv(tmp_path / "obs.csv")
    A = np.column_stack([np.ones(len(obs)), obs["time"]])
    beta = np.linalg.lstsq(A, obs["y"], rcond=None)[0]
    sd = 0.1 * np.sqrt(np.diag(np.linalg.inv(A.T @ A)))
    s = pd.read_csv(tmp_path / "mm" / "posterior_summary.csv").set_index("parameter")
    assert np.all(np.abs(s["mean"].to_numpy() - beta) < 0.25 * sd)
    assert np.all(np.abs(s["sd"].to_numpy() / sd - 1) < 0.15)
    assert len(set(logged_points(tmp_path / "mm.log"))) < 40


@pytest.mark.slow
def test_credible_intervals_under_ar1_noise_cover_the_truth_at_their_level():
    """Coverage: y = a + b t + AR(1) noise (ρ 0.7, σ 0.1 unknown, 200 samples) with 20 noise seeds.
    With the effective count from the residuals at the least-squares fit (``correlation: auto``)
    the 90 % credible intervals of a and b each contain the truth in 15–20 of the 20 (the
    binomial(20, 0.9) range holding 99 %); with every sample counted as independent they are
    about √((1+ρ)/(1−ρ)) = 2.4 times too narrow, and the 40 intervals cover it fewer than 31 times
    (the binomial(40, 0.9) 1 % quantile)."""
    t = np.linspace(0.0, 1.0, 200)
    A = np.column_stack([np.ones_like(t), t])
    truth, rho = np.array([1.0, 2.0]), 0.7
    prior = Prior(np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    hits = {"auto": np.zeros(2, int), "none": np.zeros(2, int)}
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        e = np.empty(len(t))
        e[0] = rng.normal()
        for i in range(1, len(t)):
            e[i] = rho * e[i - 1] + np.sqrt(1 - rho**2) * rng.normal()
        y = A @ truth + 0.1 * e
        fit = np.linalg.lstsq(A, y, rcond=None)[0]
        for mode in hits:
            n_eff = effective_count(y - A @ fit) if mode == "auto" else None
            curve = CurveLikelihood("y", y, sigma=None, n_eff=n_eff)
            chain = EnsembleChain(
                lambda X: prior.log_pdf(X) + curve.log_likelihood(X @ A.T),
                fit + 0.01 * rng.standard_normal((32, 2)),
                seed=seed,
            )
            chain.advance(500)
            flat = chain.draws(150)[0].reshape(-1, 2)
            lo, hi = np.quantile(flat, [0.05, 0.95], axis=0)
            hits[mode] += (lo <= truth) & (truth <= hi)
    assert np.all((15 <= hits["auto"]) & (hits["auto"] <= 20)), hits
    assert hits["none"].sum() < 31, hits


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_report_sets_credible_beside_linearised_intervals_and_renders_in_headless_chromium(tmp_path):
    """The report of a line's calibration (y = a + b t, σ = 0.1 given) in headless Chromium: the
    posterior's sections are drawn with every image decoded and nothing fetched, and the table of
    credible against linearised intervals holds both for a and b.  For a line both are exact:
    their widths' ratio is 1.96 σ / (t₀.₉₇₅,₁₉ s) (s² = SSR / 19, the linearised interval's noise
    estimate), which the table shows within 10 % (the Monte Carlo error of a 95 % interval)."""
    from scipy import stats

    from neckopt.report.browser import inspect

    path = _line_study(
        tmp_path,
        "line-report",
        tmp_path / "report.log",
        mode="metamodel",
        steps=200,
        iterations=3,
        ess=150,
        predictive_runs=5,
        correlation="none",
        initial_points=10,
        refine_points=3,
    )
    data = yaml.safe_load(path.read_text())
    data["analysis"] = {"report": True}
    data["benchmark"] = {"truth": {"a": 1.0, "b": 2.0}}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out"
    res = run_cli("run", path, "--output", out)
    assert res.returncode == 0, res.stderr
    page = inspect(out / "report.html")
    for title in ("Posterior of the parameters", "Credible against linearised intervals", "Posterior predictive bands"):
        assert title in page["titles"], page["titles"]
    assert page["images"][0] == page["images"][1] and page["resources"] == 0
    assert (out / "plots" / "posterior_intervals.png").stat().st_size > 5000
    table = _html_table(out / "report.html", "width credible / linearised").set_index("parameter")
    obs = pd.read_csv(tmp_path / "obs.csv")
    A = np.column_stack([np.ones(len(obs)), obs["time"]])
    ssr = float(np.sum((obs["y"] - A @ np.linalg.lstsq(A, obs["y"], rcond=None)[0]) ** 2))
    expected = 1.96 * 0.1 / (stats.t.ppf(0.975, 19) * np.sqrt(ssr / 19))
    ratios = table.loc[["a", "b"], "width credible / linearised"].astype(float)
    assert np.all(np.abs(ratios / expected - 1) < 0.10), (ratios, expected)


def _html_table(page, header: str) -> pd.DataFrame:
    """The first table of the HTML file ``page`` with a column ``header``, its cells as text."""
    import html
    import re

    for t in re.findall(r"<table.*?</table>", page.read_text(encoding="utf-8"), flags=re.S):
        rows = [
            [html.unescape(c).strip() for c in re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", r, flags=re.S)]
            for r in re.findall(r"<tr[^>]*>(.*?)</tr>", t, flags=re.S)
        ]
        if rows and header in rows[0]:
            return pd.DataFrame(rows[1:], columns=rows[0])
    raise AssertionError(f"no table with a column {header!r} in {page}")


def test_bad_bayes_settings_are_named_at_their_lines(tmp_path):
    """A noise for a column the target lacks, an unknown predicted case and a scalar term are
    refused before any run, each at its key."""
    from neckopt.errors import StudyError
    from neckopt.study import load_study

    path = _line_study(tmp_path, "line-bad", tmp_path / "bad.log", predict=["v1"])
    data = yaml.safe_load(path.read_text())
    data["targets"]["obs"]["noise"] = {"yy": 0.1}
    data["responses"]["y_max"] = {"from": "y", "op": "max"}
    data["objective"]["terms"].append({"type": "response", "response": "y_max"})
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(StudyError) as err:
        load_study(path)
    text = str(err.value)
    assert "targets.obs.noise.yy: column 'yy' not in obs.csv" in text
    assert "strategy.predict[0]: unknown load case 'v1'" in text
    assert "objective.terms[1]: strategy bayes builds its likelihood from curve terms" in text
