"""neckopt export --optuna: the runs as an optuna study that optuna's own tools read."""
import optuna
import pytest

import neckopt
from neckopt.cli import main

from test_python_api import STUDY


def test_export_writes_every_run_as_an_optuna_trial(tmp_path, capsys):
    study = {**STUDY, "parameters": {**STUDY["parameters"], "x2": {"type": "integer", "lower": 0, "upper": 15}},
             "evaluator": {**STUDY["evaluator"], "options": {"fail_rate": 0.2}}}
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
    optuna.visualization.matplotlib.plot_optimization_history(exported)      # optuna's own tools read it
    assert main(["export", str(tmp_path / "out"), "--optuna", url]) == 2         # never adds to a study
    assert "already holds" in capsys.readouterr().err
