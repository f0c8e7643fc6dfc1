"""The Python API as a notebook uses it: studies built in code, the public names, the card."""

import pytest
import yaml

import neckopt
from neckopt.errors import StudyError

STUDY = {
    "name": "api-branin",
    "seed": 3,
    "parameters": {"x1": {"lower": -5.0, "upper": 10.0, "unit": "m"}, "x2": {"lower": 0.0, "upper": 15.0}},
    "evaluator": {"type": "python", "function": "neckopt.examples.analytic:branin"},
    "responses": {"f": {"scalar": "f"}},
    "objective": {"terms": [{"type": "response", "response": "f"}]},
    "strategy": {"type": "srsm", "iterations": 3},
    "execution": {"jobs": 1},
    "analysis": {"report": False},
    "benchmark": {"truth": {"x1": 3.14159, "x2": 2.275}},
}


@pytest.mark.slow
def test_a_study_mapping_runs_as_its_file_does(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(STUDY, sort_keys=False))
    from_file = neckopt.run_study(path, output=tmp_path / "file")
    from_dict = neckopt.run_study(STUDY, output=tmp_path / "dict")
    from_study = neckopt.run_study(neckopt.load_study(STUDY), output=tmp_path / "study")
    assert from_file.best.parameters == from_dict.best.parameters == from_study.best.parameters
    assert from_file.summary["evaluations"] == from_dict.summary["evaluations"] > 5


def test_a_bad_study_mapping_names_the_key_without_line_numbers():
    bad = {**STUDY, "strategy": {"type": "srsm", "iterations": "many"}}
    with pytest.raises(StudyError) as info:
        neckopt.load_study(bad)
    ((where, line, key, _),) = info.value.problems
    assert (where, line, key) == ("<study mapping>", None, "strategy.iterations")


def test_dir_lists_the_public_api():
    names = dir(neckopt)
    assert {"run_study", "load_study", "open_results", "rebuild_report", "StudyResult"} <= set(names)
    assert all(hasattr(neckopt, n) for n in names)


def test_the_package_offers_exactly_the_api_modules_public_names():
    """``neckopt``'s lazy face and ``neckopt.api.__all__`` list the same names, each the same object."""
    from neckopt import api

    assert set(neckopt.__all__) - {"metrics", "__version__"} == set(api.__all__)
    assert all(getattr(neckopt, n) is getattr(api, n) for n in api.__all__)
    with pytest.raises(AttributeError):
        neckopt.trial  # in neckopt.api for the CLI, not offered by the package


@pytest.mark.slow
def test_a_result_shows_the_results_card_in_a_notebook(tmp_path):
    res = neckopt.run_study(STUDY, output=tmp_path / "out")
    card = res._repr_html_()
    best = res.best.parameters
    assert f"{best['x1']:.4g}" in card and "<td>m</td>" in card  # value with its unit
    assert "truth" in card and "3.142" in card  # benchmark.truth beside it
    assert f"{res.summary['evaluations']} (0 failed)" in card and res.stop_reason.split(":")[0] in card


@pytest.mark.slow
def test_progress_true_shows_a_bar_over_the_iterations(tmp_path, capsys):
    res = neckopt.run_study(STUDY, output=tmp_path / "out", progress=True)
    err = capsys.readouterr().err
    assert f"{res.summary['iterations']}/3" in err and "best" in err
