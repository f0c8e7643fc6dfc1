"""Small pieces: YAML loading, responses, curve MSE, evaluator failures, store, CLI surface."""

import json
import subprocess
import sys

import numpy as np
import pytest

from neckopt.errors import StudyError
from neckopt.evaluators.base import RunResult
from neckopt.evaluators.python import PythonEvaluator, _convert
from neckopt.fileio import point_key, write_atomic
from neckopt.metrics import curve_mse
from neckopt.responses import derive, extract
from neckopt.store import Store
from neckopt.study.spec import PythonEvaluator as PythonSpec, Response
from neckopt.study.yamlload import load_yaml


def test_yaml_1_2_scalars_and_line_index():
    data, lines = load_yaml("a: 1e-3\nb: true\nc: y\nd:\n  - {e: 2}\n", "f.yaml")
    assert data == {"a": 0.001, "b": True, "c": "y", "d": [{"e": 2}]}
    assert lines[("d", 0, "e")] == 5
    for bad, why in (
        ("a: NO\n", "'NO' is a boolean in YAML 1.1"),
        ("a: on\n", "'on' is a boolean in YAML 1.1"),
        ("a: 1\na: 2\n", r"f.yaml:2: a: duplicate key 'a' \(first at line 1\)"),
    ):
        with pytest.raises(StudyError, match=why):
            load_yaml(bad, "f.yaml")
    assert load_yaml("a: 'NO'\n", "f.yaml")[0] == {"a": "NO"}


def test_curve_mse_by_hand():
    t_ref, y_ref = np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 4.0])
    t, y = np.array([0.0, 2.0]), np.array([1.0, 5.0])  # model at the targets: 1, 3, 5
    assert curve_mse(t_ref, y_ref, t, y) == pytest.approx((1 + 1 + 1) / 3 / 16)
    assert curve_mse(t_ref, y_ref, t, y, scale=1.0) == pytest.approx(1.0)


def test_derived_responses():
    t = np.linspace(0, 1, 101)
    y = np.sin(np.pi * t)
    assert derive(t, y, "max") == pytest.approx(1.0)
    assert derive(t, y, "min") == pytest.approx(0.0, abs=1e-12)
    assert derive(t, y, "at", 0.5) == pytest.approx(1.0)
    assert derive(t, y, "integral") == pytest.approx(2 / np.pi, rel=1e-4)
    assert np.isnan(derive(t, y, "at", 2.0))
    # over a window: the max of sin(pi t) on [0, 0.25] is sin(pi/4); the integral on [0.5, 1] is 1/pi
    assert derive(t, y, "max", t_max=0.25) == pytest.approx(np.sin(np.pi / 4))
    assert derive(t, y, "integral", t_min=0.5) == pytest.approx(1 / np.pi, rel=1e-3)
    assert derive(t, y, "final", t_max=0.5) == pytest.approx(1.0)
    assert np.isnan(derive(t, y, "max", t_min=2.0))


def test_missing_and_non_finite_responses_make_a_run_failed():
    responses = {"h": Response(history="x"), "s": Response(scalar="peak")}
    t = np.linspace(0, 1, 5)
    ok = RunResult("ok", scalars={"peak": 1.0}, histories={"x": (t, t)})
    assert extract(responses, ok)[2] is None
    assert "no scalar 'peak'" in extract(responses, RunResult("ok", histories={"x": (t, t)}))[2]
    assert (
        "non-finite" in extract(responses, RunResult("ok", scalars={"peak": 1.0}, histories={"x": (t, t * np.nan)}))[2]
    )
    assert "not finite" in extract(responses, RunResult("ok", scalars={"peak": np.inf}, histories={"x": (t, t)}))[2]


def test_python_evaluator_turns_exceptions_and_bad_returns_into_failed_runs(tmp_path):
    (tmp_path / "mod.py").write_text(
        "def f(p):\n    if p['x'] < 0: raise ValueError('negative')\n    return {'scalars': {'v': p['x']}}\n"
        "def g(p):\n    return [1, 2]\n"
    )
    ev = PythonEvaluator(PythonSpec(type="python", function="mod:f"), tmp_path)
    good, bad = ev.evaluate([{"x": 1.0}, {"x": -1.0}])
    assert good.ok and good.scalars == {"v": 1.0}
    assert bad.status == "failed" and "ValueError: negative" in bad.message
    assert _convert([1, 2], 0.0).status == "failed"
    assert _convert({"histories": {"h": ([0, 1], [1])}}, 0.0).status == "failed"


def test_store_keys_are_exact_and_files_are_written_whole(tmp_path):
    assert point_key(["a"], [0.1]) != point_key(["a"], [0.1 + 1e-17 + 1e-16])
    assert point_key(["a", "b"], [1.0, 2.0]) == point_key(["a", "b"], [1.0, 2.0])
    write_atomic(tmp_path / "x.json", json.dumps({"a": 1}))
    assert json.loads((tmp_path / "x.json").read_text()) == {"a": 1}
    assert not list(tmp_path.glob(".x.json.tmp*"))
    s = Store(tmp_path / "db")
    rid = s.start_run("k1", 1, "doe", {"a": 1.0})
    s.finish_run(
        rid,
        status="ok",
        message="",
        raw_scalars={"v": 2.0},
        responses={"v": 2.0},
        terms={},
        objective=2.0,
        violation=0.0,
        wall_time=0.1,
        attempts=1,
        histories={"h": (np.arange(3.0), np.ones(3))},
    )
    assert s.find("k1")["status"] == "ok"
    t, y = s.histories(rid)["h"]
    assert list(t) == [0.0, 1.0, 2.0] and list(y) == [1.0, 1.0, 1.0]
    s.close()


def test_cli_version_schema_and_light_imports():
    r = subprocess.run([sys.executable, "-m", "neckopt", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("neckopt ")
    r = subprocess.run([sys.executable, "-m", "neckopt", "schema"], capture_output=True, text=True)
    schema = json.loads(r.stdout)
    assert schema["title"] == "neckopt study" and "parameters" in schema["properties"]
    r = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, neckopt.cli; neckopt.cli._parser();"
            "print(sorted(m for m in ('numpy', 'scipy', 'pandas', 'sklearn', 'matplotlib') "
            "if m in sys.modules))",
        ],
        capture_output=True,
        text=True,
    )
    assert r.stdout.strip() == "[]", r.stdout
