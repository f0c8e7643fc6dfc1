"""Several objectives: Pareto fronts and hypervolumes against hand-computed ones, the metamodel
MOO and optuna's multi-objective samplers on ZDT1 against its analytic front."""

import numpy as np
import pandas as pd
import pytest
import yaml

import neckopt
from neckopt.examples.moo import true_front, zdt1_f
from neckopt.metrics.pareto import hypervolume, non_dominated

#: ZDT1's front dominates, up to (1.1, 1.1): ∫₀¹ (1.1 − (1 − √f)) df + 0.1 · 1.1
ZDT1_HV = 0.1 + 2 / 3 + 0.11


def test_non_dominated_points_and_hypervolume_by_hand():
    rng = np.random.default_rng(0)
    F = rng.random((60, 3))
    mask = non_dominated(F)
    brute = [not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F))) for i in range(len(F))]
    assert list(mask) == brute
    stair = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    assert hypervolume(stair, [2.0, 2.0]) == pytest.approx(2 * 1 + 1.5 * 0.5 + 1 * 0.5)  # 3.25
    assert hypervolume(true_front("zdt1", 4001), [1.1, 1.1]) == pytest.approx(ZDT1_HV, rel=1e-3)


def _zdt1(tmp_path, strategy, n=4):
    spec = {
        "name": f"zdt1-{strategy['type']}",
        "seed": 1,
        "parameters": {f"x{i}": {"lower": 0.0, "upper": 1.0} for i in range(1, n + 1)},
        "evaluator": {"type": "python", "function": "neckopt.examples.moo:zdt1"},
        "responses": {"f1": {"scalar": "f1"}, "f2": {"scalar": "f2"}},
        "objectives": [
            {"name": "lean", "terms": [{"type": "response", "response": "f1"}]},
            {"name": "stiff", "terms": [{"type": "response", "response": "f2"}]},
        ],
        "strategy": {k: v for k, v in {"reference_point": [1.1, 1.1], **strategy}.items() if v is not None},
        "analysis": {"report": False},
    }
    p = tmp_path / "zdt1.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


@pytest.mark.slow
def test_metamodel_moo_approaches_the_analytic_front_of_zdt1(tmp_path):
    study = _zdt1(
        tmp_path, {"type": "moo", "iterations": 5, "points": 8, "surface": "rbf", "population": 40, "generations": 40}
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    its = res.iterations
    assert list(its["hypervolume"]) == sorted(its["hypervolume"])  # the front only grows
    assert its["hypervolume"].iloc[-1] > 0.85 * ZDT1_HV, its["hypervolume"].tolist()
    front = pd.read_csv(tmp_path / "out" / "pareto.csv")
    ok = res.runs[res.runs["status"] == "ok"]
    F = ok[["lean", "stiff"]].to_numpy()
    assert set(front["run"]) == set(ok["run"][non_dominated(F)])  # pareto.csv is the front
    gap = np.array([zdt1_f(np.array([f1, 0, 0, 0]))[1] for f1 in front["lean"]])  # f2 on the true front
    assert np.median(front["stiff"] - gap) < 0.1 and (front["stiff"] - gap >= -1e-9).all()
    assert res.summary["pareto"]["runs"] == list(front["run"])


@pytest.mark.parametrize("sampler", ["nsga2", "tpe"])
def test_optuna_multi_objective_samplers_through_direct(tmp_path, sampler):
    """The reference point from the first round's runs (none given): the later rounds only add."""
    study = _zdt1(tmp_path, {"type": "direct", "sampler": sampler, "budget": 40, "batch": 8, "reference_point": None})
    res = neckopt.run_study(study, output=tmp_path / "out")
    hv = res.iterations["hypervolume"]
    assert len(res.runs) <= 40 and list(hv) == sorted(hv) and hv.iloc[-1] > hv.iloc[0] > 0
    assert len(pd.read_csv(tmp_path / "out" / "pareto.csv")) == res.iterations["front_size"].iloc[-1]


@pytest.mark.parametrize(
    "strategy,where,fragment",
    [
        ({"type": "srsm", "reference_point": None}, "objectives", "several objectives need strategy moo or direct"),
        ({"type": "direct", "sampler": "cmaes", "budget": 10}, "strategy.sampler", "cmaes follows one objective"),
        ({"type": "moo", "reference_point": [1.0]}, "strategy.reference_point", "1 values for 2 objectives"),
        ({"type": "moo", "space_filling": 3}, "strategy.space_filling", "read with front_infill: hypervolume"),
        (
            {"type": "moo", "front_infill": "hypervolume", "points": 5, "space_filling": 11},
            "strategy.space_filling",
            "11 space-filling points, more than the 10 of an iteration",
        ),
    ],
)
def test_multi_objective_mistakes_are_located_errors(tmp_path, capsys, strategy, where, fragment):
    from neckopt.cli import main

    assert main(["check", str(_zdt1(tmp_path, strategy))]) == 2
    err = capsys.readouterr().err
    assert f": {where}: " in err and fragment in err, err


def test_a_maximised_objective_is_kept_as_it_is_and_minimised_inside(tmp_path):
    """goal: max on f2: the stored objective is f2 itself, the front is the one of (f1, -f2)."""
    study = _zdt1(tmp_path, {"type": "direct", "sampler": "random", "budget": 24, "batch": 8})
    data = yaml.safe_load(study.read_text())
    data["objectives"][1]["goal"] = "max"
    study.write_text(yaml.safe_dump(data, sort_keys=False))
    res = neckopt.run_study(study, output=tmp_path / "out")
    ok = res.runs[res.runs["status"] == "ok"]
    assert np.allclose(ok["stiff"], ok["f2"])
    front = pd.read_csv(tmp_path / "out" / "pareto.csv")
    expect = ok[non_dominated(np.column_stack([ok["f1"], -ok["f2"]]))]
    assert set(front["run"]) == set(expect["run"])


@pytest.mark.slow
def test_bench_on_several_objectives_compares_hypervolumes_with_the_peers(tmp_path):
    from neckopt.bench import bench

    study = _zdt1(
        tmp_path,
        {"type": "moo", "iterations": 3, "points": 6, "surface": "rbf", "population": 24, "generations": 20},
        n=3,
    )
    res = bench(study, budget=30, seeds=1, against=("optuna-nsga2", "pymoo-nsga2"), batch=6, output=tmp_path / "b")
    s = res.summary.set_index("method")
    assert list(s.index) == ["neckopt", "optuna-nsga2", "pymoo-nsga2"]
    assert (s["evaluations"] <= 30).all() and s.loc["neckopt", "rounds"] < s.loc["pymoo-nsga2", "rounds"]
    assert s["best_median"].between(0, ZDT1_HV).all() and s.loc["optuna-nsga2", "best_median"] > 0  # all scored
    assert s.loc["neckopt", "best_median"] > s.loc[["optuna-nsga2", "pymoo-nsga2"], "best_median"].max()
    runs = pd.read_csv(tmp_path / "b" / "bench_runs.csv")
    assert set(runs["front_size"]) and (runs["best"] >= 0).all()
    with pytest.raises(neckopt.errors.NeckoptError, match="follow one objective"):
        bench(study, budget=30, seeds=1, against=("scipy-dual-annealing",), output=tmp_path / "c")


def test_the_knee_of_zdt1s_front_is_where_its_slope_is_minus_one():
    """Front f2 = 1 − √f1 on [0, 1] (both ranges 1): the least f1 + f2 is at f1 = 1/4."""
    from neckopt.metrics.pareto import knee_point

    f1 = np.linspace(0.0, 1.0, 4001)
    F = np.column_stack([f1, 1 - np.sqrt(f1)])
    assert F[knee_point(F), 0] == pytest.approx(0.25, abs=1e-3)
    assert knee_point(F * [3.0, 0.01]) == knee_point(F)  # scaled to the front: units do not move it


@pytest.mark.slow
def test_a_study_of_two_objectives_is_shown_as_its_front_in_card_csv_plots_and_terminal(tmp_path):
    from conftest import STUDIES, run_cli, variant

    study = variant(STUDIES / "zdt1-moo.yaml", tmp_path, strategy__iterations=2, analysis__report=True)
    out = tmp_path / "out"
    r = run_cli("run", study, "--output", out)
    assert r.returncode == 0, r.stderr
    runs = pd.read_csv(out / "runs.csv")
    ok = runs[runs["status"] == "ok"]
    F = ok[["f1_obj", "f2_obj"]].to_numpy()
    on_front = ok[non_dominated(F)]
    front = pd.read_csv(out / "pareto.csv")  # one column per objective
    assert set(front["run"]) == set(on_front["run"])
    assert {"f1_obj", "f2_obj"} <= set(front) and not {"f1", "f2", "response_f1", "objective"} & set(front)
    lines = r.stdout.splitlines()  # the terminal: the front, no single best
    assert (
        lines[-5] == f"Pareto front: {len(on_front)} non-dominated runs, hypervolume "
        f"{yaml.safe_load((out / 'summary.json').read_text())['pareto']['hypervolume']:.6g} (every one in pareto.csv)"
    )
    best_f1 = ok.loc[ok["f1_obj"].idxmin()]
    assert lines[-4].startswith(f"  best f1_obj: run {int(best_f1['run'])}: f1_obj {best_f1['f1_obj']:.6g}")
    assert lines[-2].startswith("  knee: run ") and not any(line.startswith("best:") for line in lines)
    page = (out / "report.html").read_text()
    card = page[page.index("<h2>Summary</h2>") : page.index("<h2>Iterations</h2>")]
    assert "Pareto front" in card and ">knee<" in card and "best run" not in card
    assert f"{len(on_front)} non-dominated runs" in card
    assert "the Pareto front's red" in page  # the scatter matrix by non-dominance


def test_hypervolume_improvement_is_the_hypervolume_a_point_adds():
    """The infill's score against pymoo's hypervolume of the front with and without the point (2 and
    3 objectives); a dominated point scores minus the margin by which it is dominated."""
    from neckopt.optimize.front_infill import improvement

    rng = np.random.default_rng(3)
    for m in (2, 3):
        P = rng.random((12, m))
        P = P[non_dominated(P)]
        ref = np.full(m, 1.1)
        Y = rng.random((80, m))
        score = improvement(Y, P, ref)
        added = np.array([hypervolume(np.vstack([P, y]), ref) - hypervolume(P, ref) for y in Y])
        assert (score > 0).any() and (score <= 0).any()
        assert np.allclose(score[score > 0], added[score > 0], atol=1e-12)
        assert np.all(added[score <= 0] <= 1e-12)
    P = np.array([[0.2, 0.6], [0.5, 0.3]])
    assert improvement(np.array([[0.6, 0.7]]), P, [1.1, 1.1])[0] == pytest.approx(-0.1)  # dominated by 0.1
    assert improvement(np.array([[0.1, 0.1]]), P, [1.1, 1.1])[0] == pytest.approx(1.0 - 0.63)  # all of P dominated


def _nsga2_hypervolume(f, n_var, budget, seed, population=20, batch=10):
    """optuna's NSGA-II on ``f`` over [0, 1]ⁿ in rounds of ``batch``: its front's hypervolume."""
    import optuna
    from optuna.distributions import FloatDistribution

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        directions=["minimize"] * 2, sampler=optuna.samplers.NSGAIISampler(seed=seed, population_size=population)
    )
    dists = {f"x{i}": FloatDistribution(0.0, 1.0) for i in range(n_var)}
    F = []
    while len(F) < budget:
        trials = [study.ask(dists) for _ in range(min(batch, budget - len(F)))]
        for t in trials:
            y = f(np.array([t.params[f"x{i}"] for i in range(n_var)]))
            study.tell(t, list(map(float, y)))
            F.append(y)
    F = np.array(F)
    return hypervolume(F[non_dominated(F)], [1.1, 1.1])


@pytest.mark.slow
@pytest.mark.timeout(300)  # 30 s here on a lightly loaded 2-core machine, 171 s beside a CI run
def test_hypervolume_infill_beats_nsga2_where_the_pareto_set_is_inside_the_box(tmp_path):
    """ZDT1 with its Pareto set moved inside the box (x₂…x₄ optimal at 0.3, 0.65, 0.45): moo with
    front_infill hypervolume against optuna's NSGA-II (population 20, rounds of 10) at the same
    budget, median hypervolume of 3 seeds each, both computed here."""
    from neckopt.bench import bench
    from neckopt.examples.moo import VARIANTS, pareto_set

    X = pareto_set("zdt1_shifted", 4, np.linspace(0, 1, 2001)[:, None])  # the front is ZDT1's
    F = np.array([VARIANTS["zdt1_shifted"](x) for x in X])
    assert hypervolume(F, [1.1, 1.1]) == pytest.approx(ZDT1_HV, rel=1e-3)
    study = _zdt1(
        tmp_path,
        {
            "type": "moo",
            "points": 10,
            "front_infill": "hypervolume",
            "surface": "rbf",
            "population": 32,
            "generations": 40,
        },
    )
    data = yaml.safe_load(study.read_text())
    data["evaluator"]["function"] = "neckopt.examples.moo:zdt1_shifted"
    study.write_text(yaml.safe_dump(data, sort_keys=False))
    budget = 50  # 10 space-filling points, then 2 iterations of 20 (NSGA-II: 5 rounds)
    res = bench(study, budget=budget, seeds=3, against=(), batch=10, output=tmp_path / "b")
    ours = res.runs["best"]
    assert (res.runs["evaluations"] <= budget).all()
    theirs = [_nsga2_hypervolume(VARIANTS["zdt1_shifted"], 4, budget, seed) for seed in (1, 2, 3)]
    assert np.median(ours) > np.median(theirs), (list(ours), theirs)
    assert np.median(ours) < ZDT1_HV


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3", "dtlz2"])
def test_the_moved_variants_keep_the_classic_front_with_the_pareto_set_inside_the_box(name):
    """The shifted and rotated problems: their Pareto sets (pareto_set) lie strictly inside [0, 1]ⁿ
    in the distance variables, map onto the classic front (its hypervolume), and any step off them
    worsens the objectives (g > its minimum)."""
    from neckopt.examples.moo import VARIANTS, pareto_set

    m = 2 if name == "dtlz2" else 1
    n, ref = 5, [1.1] * (m + 1)
    t = (
        np.linspace(0, 1, 1001)[:, None]
        if m == 1
        else np.stack(np.meshgrid(*[np.linspace(0, 1, 31)] * 2), -1).reshape(-1, 2)
    )
    classic = hypervolume(true_front(name, 1001 if m == 1 else 961), ref)
    rng = np.random.default_rng(0)
    for kind in ("shifted", "rotated"):
        f = VARIANTS[f"{name}_{kind}"]
        X = pareto_set(f"{name}_{kind}", n, t)
        assert X.min() >= 0 and X.max() <= 1
        assert X[:, m:].min() > 0.05 and X[:, m:].max() < 0.95  # not on the boundary
        F = np.array([f(x) for x in X])
        assert hypervolume(F[non_dominated(F)], ref) == pytest.approx(classic, rel=1e-3)
        optimal = non_dominated(F)  # ZDT3's set has dominated pieces
        for x, fx in zip(X[optimal][::37], F[optimal][::37]):
            y = np.clip(x + rng.normal(0, 0.05, n), 0, 1)
            off = y - x
            if kind == "shifted":
                off[:m] = 0  # stay at the same position
            fy = f(np.clip(x + off, 0, 1))
            assert not np.all(fy <= fx) or np.allclose(off, 0), (kind, x, fy, fx)
