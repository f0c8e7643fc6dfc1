"""Every registered plug-in of every axis through the same checks (as scikit-learn's
``check_estimator``), and a plug-in registered from outside the package working end to end."""

import json
import typing

import numpy as np
import pytest

import neckopt
from conftest import STUDIES, variant
from neckopt.doe import DESIGNS, make_design
from neckopt.evaluators.readers import READERS, ReaderError
from neckopt.execution import Job
from neckopt.objectives import TERMS
from neckopt.optimize import OPTIMIZERS, Problem, minimize
from neckopt.space import Region
from neckopt.strategy import STRATEGIES
from neckopt.surrogate import SURFACES, Surface, diagnostics, fit_surfaces, make_surface
from neckopt.terms import TERM_SETS

REGION = Region(np.array([0.0, -1.0, 2.0]), np.array([1.0, 1.0, 5.0]))


def _smooth(X):
    return 1.0 + X[:, 0] ** 2 - 0.5 * X[:, 1] + 0.2 * X[:, 0] * X[:, 2]


# ---------------------------------------------------------------------------- surfaces
@pytest.mark.slow
@pytest.mark.parametrize("kind", SURFACES.names())
def test_every_surface_fits_predicts_and_differentiates_consistently(kind):
    rng = np.random.default_rng(0)
    X = rng.uniform(REGION.lower, REGION.upper, (30, 3))
    y = _smooth(X)
    s = make_surface(kind, seed=1).fit(X, y, REGION)
    assert s.design_terms in TERM_SETS and s.min_points(3) <= 30
    Xt = rng.uniform(REGION.lower, REGION.upper, (5, 3))
    assert np.shape(s.predict(Xt)) == (5,) and np.ndim(s.predict(Xt[0])) == 0
    assert np.abs(s.predict(Xt) - _smooth(Xt)).max() < 0.2 * np.ptp(y)  # it learnt something
    g, h = s.gradient(Xt[0]), 1e-5 * REGION.width
    fd = np.array([(s.predict(Xt[0] + h * e) - s.predict(Xt[0] - h * e)) / (2 * h[k]) for k, e in enumerate(np.eye(3))])
    assert g.shape == (3,) and g == pytest.approx(fd, rel=5e-3, abs=1e-4 * np.abs(fd).max())
    assert np.shape(s.loo_residuals) == (30,) and np.shape(s.diagnostics.r2) == (1,)
    Y = np.column_stack([y, 2 * y, -y])  # a history: many outputs
    m = make_surface(kind, seed=1).fit(X, Y, REGION)
    assert m.predict(Xt).shape == (5, 3) and m.gradient(Xt[0]).shape == (3, 3)
    few = s.min_points(3) - 1
    with pytest.raises(ValueError, match=f"{few} successful runs are too few for a {kind} surface"):
        fit_surfaces(kind, X[:few], {"y": y[:few]}, {}, REGION)


# ---------------------------------------------------------------------------- designs
@pytest.mark.parametrize("kind", DESIGNS.names())
def test_every_design_lies_in_its_region_has_its_size_and_follows_its_seed(kind):
    design = DESIGNS.get(kind)
    options = design.Options() if design.Options else None
    expected = design.fixed_count(3, "linear", options) or 7
    X = make_design(kind, REGION, 7, "linear", 5)
    assert X.shape == (expected, 3)
    assert REGION.contains(X).all()
    assert np.array_equal(X, make_design(kind, REGION, 7, "linear", 5))


# ---------------------------------------------------------------------------- optimizers
#: how close each optimiser gets (ASA alone is a global search, not a polish)
PRECISION = {"asa": 0.1}


@pytest.mark.parametrize("method", OPTIMIZERS.names())
def test_every_optimizer_finds_the_projection_onto_an_active_constraint(method):
    """min (x - 0.7)² + (y - 0.2)² with x + y <= 0.6 on [0, 1]²: the projection (0.55, 0.05)."""
    problem = Problem(
        lambda x: (x[0] - 0.7) ** 2 + (x[1] - 0.2) ** 2,
        [0, 0],
        [1, 1],
        grad=lambda x: np.array([2 * (x[0] - 0.7), 2 * (x[1] - 0.2)]),
        constraints=lambda x: np.array([x[0] + x[1] - 0.6]),
        constraints_jac=lambda x: np.array([[1.0, 1.0]]),
    )
    res = minimize(problem, method, x0=np.array([0.2, 0.2]), rng=3)
    assert res.x == pytest.approx([0.55, 0.05], abs=PRECISION.get(method, 2e-3)) and res.max_violation < 1e-3
    again = minimize(problem, method, x0=np.array([0.2, 0.2]), rng=3)
    assert np.array_equal(res.x, again.x)


# ---------------------------------------------------------------------------- objective terms
@pytest.mark.parametrize("kind", TERMS.names())
def test_every_term_is_the_same_from_a_run_and_from_its_prediction_and_zero_on_the_target(kind, tmp_path):
    from neckopt.objectives import Composite

    term = TERMS.get(kind)
    entry = {"type": kind, "response": "disp" if term.needs == "history" else "disp_max"}
    if "target" in term.Options.model_fields:
        entry["target"] = "truth.disp"
    study = neckopt.load_study(
        variant(
            STUDIES / "twin-oscillator.yaml",
            tmp_path,
            objective={"terms": [entry]},
            responses={"disp": {"history": "disp"}, "disp_max": {"scalar": "disp_max"}},
        ),
        check_evaluator=False,
    )
    t = Composite(study).terms[0]
    tt, yy = study.target_curve("truth.disp")
    histories, scalars = {"disp": (tt, yy)}, {"disp_max": 0.25}
    value = t.from_run(histories, scalars)
    pred = {t.output: yy if term.needs == "history" else np.array([0.25])}
    assert t.from_prediction(pred)[0] == pytest.approx(value, abs=1e-12)
    assert value == pytest.approx(0.0 if term.needs == "history" else 0.25, abs=1e-12)


# ---------------------------------------------------------------------------- readers
def _dummy(model, **given):
    """An instance of a reader's options with every required key filled."""
    values = dict(given)
    for name, f in model.model_fields.items():
        if f.is_required() and name not in values:
            ann = f.annotation
            args = typing.get_args(ann)
            values[name] = args[0] if typing.get_origin(ann) is typing.Literal else (1 if ann is int else "x")
    return model.model_validate(values)


@pytest.mark.slow
@pytest.mark.parametrize("kind", READERS.names())
def test_every_reader_reports_a_missing_or_garbage_file_as_a_reader_error(kind, tmp_path, monkeypatch):
    """... and nothing else: no traceback on stderr when what a reader half-built is collected
    (lasso's binout reader printed one for a damaged file)."""
    import gc
    import sys

    reader = READERS.get(kind)
    opts = _dummy(reader.Options, reader=kind, file="out.dat")
    with pytest.raises(ReaderError, match="."):
        reader.read(opts, tmp_path)
    (tmp_path / "out.dat").write_bytes(b"\x00\xffnot a result file\n" * 5)
    unraisable = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    with pytest.raises(ReaderError, match="."):
        reader.read(opts, tmp_path)
    gc.collect()
    assert not unraisable, [(u.exc_type, u.object) for u in unraisable]


# ---------------------------------------------------------------------------- executors
@pytest.mark.slow
@pytest.mark.parametrize(
    "backend,extra",
    [
        ("local", {"workers": "threads", "jobs": 2}),
        ("local", {"workers": "processes", "jobs": 2}),
        ("dask", {"jobs": 2}),
        ("slurm", {"slurm": {"cluster": "local"}}),
    ],
    ids=["threads", "processes", "dask", "slurm-local"],
)
@pytest.mark.slow
def test_every_executor_returns_each_jobs_result_by_its_index(backend, extra, tmp_path):
    from neckopt import evaluators, execution
    from neckopt.examples.analytic import hartmann3_f

    study = neckopt.load_study(variant(STUDIES / "hartmann3.yaml", tmp_path, execution={"backend": backend, **extra}))
    points = np.random.default_rng(0).uniform(0, 1, (5, 3))
    jobs = [
        Job(dict(zip(("x1", "x2", "x3"), map(float, x))), tmp_path / "runs" / str(i), {"run": i})
        for i, x in enumerate(points)
    ]
    with execution.create(study.spec.execution, tmp_path) as ex:
        out = {i: (r.scalars["f"], a) for i, r, a in ex.run(evaluators.create(study), jobs)}
    assert out == {i: (pytest.approx(hartmann3_f(x), abs=1e-12), 1) for i, x in enumerate(points)}


# ---------------------------------------------------------------------------- strategies
@pytest.mark.slow
# bayes samples a posterior from target curves (no start point to improve on): tests/test_bayes.py
@pytest.mark.parametrize("kind", [k for k in STRATEGIES.names() if k != "bayes"])
def test_every_strategy_improves_on_the_start_point_and_resumes_to_the_same_summary(kind, tmp_path):
    extra = {
        "direct": {"budget": 24, "batch": 6},
        "doe": {"points": 12},
        "moo": {"iterations": 2, "points": 6, "population": 16, "generations": 10},
        "single_stage": {},
        "monte_carlo": {"samples": 2000, "surface": "quadratic"},
    }.get(kind, {"iterations": 3})
    if "asa" in STRATEGIES.get(kind).uses:  # a key the strategy does not read is refused
        extra["asa"] = {"limit_acceptances": 200}
    if STRATEGIES.get(kind).stochastic:  # it samples distributions: every variable scatters
        extra["parameters"] = {
            f"x{i}": {"noise": True, "distribution": {"type": "uniform", "lower": 0.0, "upper": 1.0}} for i in (1, 2, 3)
        }
    several = (
        {
            "objectives": [
                {"name": "low", "terms": [{"type": "response", "response": "f", "name": "f_low"}]},
                {"name": "high", "goal": "max", "terms": [{"type": "response", "response": "f", "name": "f_high"}]},
            ],
            "objective": None,
        }
        if kind == "moo"
        else {}
    )  # a strategy that needs several objectives
    params = {"parameters": extra.pop("parameters")} if "parameters" in extra else {}
    study = variant(
        STUDIES / "hartmann3.yaml", tmp_path, name=f"conf-{kind}", strategy={"type": kind, **extra}, **several, **params
    )
    from neckopt.examples.analytic import hartmann3_f

    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.best is not None and not res.failed
    if getattr(STRATEGIES.get(kind), "start_run", True):  # it ran the start point first
        assert res.best.objective <= hartmann3_f([0.5, 0.5, 0.5])
    again = neckopt.run_study(study, output=tmp_path / "out", resume=True)
    assert again.summary == json.loads((tmp_path / "out" / "summary.json").read_text()) == res.summary


# ---------------------------------------------------------------------------- a plug-in from outside
class MeanSurface(Surface):
    """The one-line surface of the house issue: the mean of the outputs, everywhere."""

    def fit(self, X, Y, region):
        Y = np.asarray(Y, float)
        self.region, self.mean = region, Y.mean(axis=0)
        self.loo_residuals = Y - (Y.sum(axis=0) - Y) / (len(Y) - 1)  # leave-one-out, exactly
        self.diagnostics = diagnostics(Y, np.broadcast_to(self.mean, Y.shape), self.loo_residuals, 1)
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        return self.mean if X.ndim == 1 else np.tile(self.mean, (len(X),) + (1,) * np.ndim(self.mean))

    def gradient(self, x):
        return np.zeros(np.shape(self.mean) + (len(x),))


def test_a_surface_registered_from_outside_is_a_study_value_in_the_schema_and_runs(tmp_path):
    from neckopt.study import json_schema

    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="mean",
        strategy={"type": "doe", "surface": "mean", "design": "lhs", "points": 8},
    )
    with pytest.raises(neckopt.errors.StudyError, match="Input should be 'linear'"):
        neckopt.load_study(study)
    SURFACES.register("mean", MeanSurface)
    try:
        assert "mean" in json.dumps(json_schema())
        res = neckopt.run_study(study, output=tmp_path / "out")
        assert res.summary["evaluations"] == 8 and res.iterations.loc[0, "note"] == "design of experiments"
        fit = neckopt.open_results(tmp_path / "out")
        assert (tmp_path / "out" / "anova.csv").exists() and fit.summary["state"] == "finished"
    finally:
        SURFACES.unregister("mean")
    with pytest.raises(neckopt.errors.StudyError, match="Input should be 'linear'"):
        neckopt.load_study(study)


def test_an_iteration_record_is_stored_as_its_row_and_told_as_its_event():
    """``conclude_iteration``: the row holds the region, the optimum and its verification run's
    objective, then the strategy's own columns; the event tells the same numbers (NaN where the
    iteration has none); ``announce=False`` stores without telling."""
    import math
    from types import SimpleNamespace

    from neckopt.strategy.base import IterationRecord, conclude_iteration

    names = ["a", "b"]
    stored, told = {}, []
    ctx = SimpleNamespace(
        space=SimpleNamespace(names=names, as_dict=lambda x: dict(zip(names, map(float, x)))),
        store=SimpleNamespace(save_iteration=stored.__setitem__),
        progress=told.append,
    )
    run = SimpleNamespace(id=7, status="ok", ok=True, objective=0.25, terms={"t": 0.25})
    region = Region(np.array([0.0, 1.0]), np.array([2.0, 3.0]))
    row = conclude_iteration(
        ctx,
        IterationRecord(
            3,
            region,
            12,
            1,
            "a note",
            x_opt=np.array([0.5, 1.5]),
            predicted=0.2,
            verify=run,
            design_change=0.1,
            fit={"f": {}},
            columns={"own": 1},
            event={"own": 2},
        ),
    )
    assert stored == {3: row}
    assert list(row)[:7] == ["iteration", "lower_a", "lower_b", "upper_a", "upper_b", "a", "b"]
    assert (row["lower_b"], row["upper_a"], row["b"]) == (1.0, 2.0, 1.5) and list(row)[-1] == "own"
    assert (row["predicted_objective"], row["computed_objective"], row["verify_run"]) == (0.2, 0.25, 7)
    assert row["analysed"] is True and math.isnan(row["objective_change"])
    assert row["computed_terms"] == {"t": 0.25}
    (event,) = told
    assert event["event"] == "iteration_done"
    assert (event["iteration"], event["computed"], event["failed"]) == (3, 0.25, 1)
    assert event["design_change"] == 0.1 and math.isnan(event["objective_change"]) and event["own"] == 2
    bare = conclude_iteration(ctx, IterationRecord(4, region, 5, note="gave up"), announce=False)
    assert len(told) == 1 and bare["computed_objective"] is None and bare["analysed"] is False
