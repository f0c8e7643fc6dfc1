"""neckopt export --optuna: the runs as an optuna study that optuna's own tools read."""

import numpy as np
import optuna
import pytest

import neckopt
from conftest import STUDIES
from neckopt.cli import main
from neckopt.export import to_optuna
from test_python_api import STUDY


@pytest.mark.slow
def test_export_writes_every_run_as_an_optuna_trial(tmp_path, capsys):
    study = {
        **STUDY,
        "parameters": {**STUDY["parameters"], "x2": {"type": "integer", "lower": 0, "upper": 15}},
        "evaluator": {**STUDY["evaluator"], "options": {"fail_rate": 0.2}},
    }
    res = neckopt.run_study(study, output=tmp_path / "out")
    url = f"sqlite:///{tmp_path / 'o.db'}"
    assert main(["export", str(tmp_path / "out"), "--optuna", url]) == 0
    exported = optuna.load_study(study_name="api-branin", storage=url)
    assert len(exported.trials) == len(res.runs)
    failed = {t.user_attrs["run"] for t in exported.trials if t.state == optuna.trial.TrialState.FAIL}
    assert failed == set(res.runs.loc[res.runs["status"] != "ok", "run"]) != set()
    assert exported.best_value == pytest.approx(res.best.objective, rel=1e-12)
    assert exported.best_trial.user_attrs["run"] == res.best.run
    assert isinstance(exported.best_trial.params["x2"], int)
    optuna.visualization.matplotlib.plot_optimization_history(exported)  # optuna's own tools read it
    assert main(["export", str(tmp_path / "out"), "--optuna", url]) == 2  # never adds to a study
    assert "already holds" in capsys.readouterr().err


SHIPPED = sorted(STUDIES.glob("**/*.yaml"))


def stored_study(path, out):
    """An output folder of the study file ``path`` made through the store API, as a run leaves it
    (``study.yaml``, the store, the views), without running the study: runs at the lower and upper
    corner, at the lower corner one rounding below it (a design point 1 ulp outside its bounds,
    as SRSM's region arithmetic made them), with the noise variables 10 % of their range outside
    their box (a sample in the tail), and a failed run.  Returns the study and ``{run id: (params,
    objective)}``."""
    from neckopt.api import study_as_run
    from neckopt.fileio import point_key, write_atomic
    from neckopt.results import write_views
    from neckopt.space import Space
    from neckopt.store import Store
    from neckopt.study import load_study

    study = load_study(path, check_evaluator=False)
    space = Space.from_study(study.spec)
    width = space.upper - space.lower
    continuous = np.array([lv is None and not i for lv, i in zip(space.levels, space.integer)])
    below = np.where(continuous, np.nextafter(space.lower, -np.inf), space.lower)
    noise = np.array(space.noise, bool)
    middle = np.array(
        [
            lv[len(lv) // 2] if lv is not None else (round(m) if i else m)
            for lv, i, m in zip(space.levels, space.integer, (space.lower + space.upper) / 2)
        ]
    )
    out.mkdir()
    write_atomic(out / "study.yaml", study_as_run(study))
    store = Store(out)
    stored = {}
    objectives = [o.name for o in study.spec.objectives or []]
    points = [(space.lower, 3.0), (space.upper, 2.0), (below, 1.0), (middle, None)]
    if noise.any():
        points.append((np.where(noise, space.lower - 0.1 * width, space.upper), 4.0))
    for x, objective in points:
        run = store.start_run(point_key(space.names, x), 1, "design", space.as_dict(x))
        terms = {o: objective + i for i, o in enumerate(objectives)} if objective else {}
        store.finish_run(
            run,
            status="ok" if objective else "failed",
            message="" if objective else "solver died",
            raw_scalars={},
            responses={},
            terms=terms,
            objective=objective,
            violation=0.0 if objective else None,
            wall_time=0.1,
            attempts=1,
            histories={},
        )
        stored[run] = (space.as_dict(x), objective)
    write_views(out, store, study)
    store.close()
    return study, stored


@pytest.fixture(scope="module")
def in_memory():
    """One optuna storage in memory for the exports of the shipped studies (opening one costs
    0.3 s, mostly reading optuna's migrations; a file's commits wait on the disk)."""
    return optuna.storages.RDBStorage("sqlite://")


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(STUDIES)) for p in SHIPPED])
def test_every_shipped_study_exports_with_roundings_put_on_the_bounds(path, tmp_path, in_memory):
    study, stored = stored_study(path, tmp_path / "out")
    exported = to_optuna(tmp_path / "out", in_memory, study_name=str(path.relative_to(STUDIES)))
    trials = {t.user_attrs["run"]: t for t in exported.trials}
    assert set(trials) == set(stored)
    clipped = set()
    for run, (params, objective) in stored.items():
        t = trials[run]
        assert t.state == (optuna.trial.TrialState.COMPLETE if objective else optuna.trial.TrialState.FAIL)
        if objective:  # each objective of a multi-objective study
            assert t.values == [objective + i for i in range(len(study.spec.objectives or [None]))]
        for name, p in study.spec.parameters.items():
            v = t.params[name]
            if v != params[name]:
                assert params[name] == np.nextafter(p.lower, -np.inf) and v == p.lower, (name, v)
                clipped.add(name)
        for name, d in t.distributions.items():  # a noise variable's sample in the tail: its range widened
            if study.spec.parameters[name].noise:
                assert d.low == min(pp[name] for pp, _ in stored.values()) < study.spec.parameters[name].lower
    assert clipped == {
        n
        for n, p in study.spec.parameters.items()  # every rounding, on its bound
        if p.type == "continuous" and not p.noise
    }


def test_bad_storage_urls_folders_and_files_are_messages_and_create_nothing(tmp_path, capsys):
    stored_study(STUDIES / "twin-oscillator.yaml", tmp_path / "out")
    (tmp_path / "notes.txt").write_text("not a database\n")
    cases = {
        "notaurl": "is not a storage URL",
        f"sqlite:///{tmp_path / 'missing' / 'o.db'}": "does not exist",
        f"sqlite:///{tmp_path / 'notes.txt'}": "is not an SQLite database",
        f"sqlite:///{tmp_path}": "is a folder",
    }
    for url, message in cases.items():
        assert main(["export", str(tmp_path / "out"), "--optuna", url]) == 2, url
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (url, err)
    assert (tmp_path / "notes.txt").read_text() == "not a database\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "out"]
    for folder in (tmp_path / "nowhere", tmp_path / "notes.txt"):  # the folder itself
        assert main(["export", str(folder), "--optuna", f"sqlite:///{tmp_path / 'o.db'}"]) == 2
        assert "not a neckopt output folder" in capsys.readouterr().err
    assert not (tmp_path / "o.db").exists()


def test_export_refuses_the_studys_own_store_and_any_other_neckopt_store(tmp_path, capsys):
    import shutil
    import sqlite3

    stored_study(STUDIES / "twin-oscillator.yaml", tmp_path / "out")
    own = tmp_path / "out" / "neckopt.db"

    def tables(db):
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            return sorted(r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'"))
        finally:
            con.close()

    before = tables(own)
    shutil.copy(own, tmp_path / "copy.db")
    for url in (
        f"sqlite:///{own}",
        f"sqlite:///{tmp_path / 'out' / '..' / 'out' / 'neckopt.db'}",
        f"sqlite:///{tmp_path / 'copy.db'}",
    ):
        assert main(["export", str(tmp_path / "out"), "--optuna", url]) == 2, url
        err = capsys.readouterr().err
        assert ("the study's own store" in err or "is a neckopt store" in err) and "Traceback" not in err, err
    assert tables(own) == tables(tmp_path / "copy.db") == before and "studies" not in before
