"""``neckopt init``: each starter study passes ``check``, runs, and finds what its files say; the
shipped LS-DYNA-like study is the command starter as ``init`` writes it."""

import filecmp
import stat

import pytest
import yaml

import neckopt
from conftest import STUDIES, run_cli, variant
from neckopt.cli import main

KINDS = ["command", "python", "headneck"]


def _init(tmp_path, kind, name="starter.yaml"):
    path = tmp_path / kind / name
    assert main(["init", "--evaluator", kind, str(path)]) == 0
    return path


def _at(path, start: dict, name: str):
    """The study of ``path`` with its parameters starting at ``start``, beside it."""
    data = yaml.safe_load(path.read_text())
    for p, v in start.items():
        data["parameters"][p]["start"] = v
    data["name"] = name
    out = path.with_name(f"{name}.yaml")
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


@pytest.mark.parametrize("kind", KINDS)
def test_each_starter_passes_check_and_its_truth_fits_its_target_better_than_its_start(tmp_path, kind, capsys):
    """``check --trial`` runs one design through the study's evaluator: at the truth the starter's
    curves were made with (command, headneck), the objective is the target's noise floor, below
    the start point's; the python starter's start point is feasible by the closed form."""
    path = _init(tmp_path, kind)
    assert main(["check", str(path)]) == 0
    assert main(["check", "--trial", str(path)]) == 0
    start = float(capsys.readouterr().out.split("objective = ", 1)[1].split()[0].rstrip(","))  # the start point
    truth = neckopt.load_study(path).spec.benchmark
    if truth is None:  # python: the start, b = 0.03 m, h = 0.06 m, deflects 2.9 mm
        assert start == pytest.approx(7850 * 0.03 * 0.06, rel=1e-9)
        return
    assert main(["check", "--trial", str(_at(path, truth.truth, "at-truth"))]) == 0
    # its start: the truth
    at_truth = float(capsys.readouterr().out.split("objective = ", 1)[1].split()[0].rstrip(","))
    assert at_truth < 0.1 * start
    if kind == "command":  # noise-free: only the 5 digits nodout writes
        assert at_truth < 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_each_starter_runs_two_iterations(tmp_path, kind):
    path = _init(tmp_path, kind)
    tiny = variant(path, path.parent, name="tiny", strategy__iterations=2)
    data = yaml.safe_load(tiny.read_text())
    data["strategy"].pop("end_game", None)  # the headneck starter's would go on
    tiny.write_text(yaml.safe_dump(data, sort_keys=False))
    res = neckopt.run_study(tiny, output=tmp_path / "out")
    assert res.summary["state"] == "finished" and res.summary["failed"] == 0
    assert res.summary["iterations"] == 2 and res.best is not None


@pytest.mark.slow
def test_the_python_starter_finds_the_closed_form_optimum(tmp_path):
    """The lightest cantilever with a tip deflection of at most 5 mm: b at its lower bound
    (0.01 m) and h = (4 F L³ / (E b δ))^(1/3) = 0.072490 m, mass 5.6905 kg."""
    path = _init(tmp_path, "python")
    res = neckopt.run_study(path, output=tmp_path / "out")
    h = (4 * 1000.0 / (210e9 * 0.01 * 0.005)) ** (1 / 3)
    assert res.best.parameters["b"] == pytest.approx(0.01, rel=1e-3)
    assert res.best.parameters["h"] == pytest.approx(h, rel=2e-3)
    assert res.best.objective == pytest.approx(7850 * 0.01 * h, rel=2e-3)


def test_the_shipped_lsdyna_like_study_is_what_init_writes(tmp_path):
    path = _init(tmp_path, "command", name="lsdyna-like.yaml")
    shipped = STUDIES / "command"
    for f in sorted(path.parent.iterdir()):
        assert filecmp.cmp(f, shipped / f.name, shallow=False), f.name
    assert (path.parent / "fake_dyna.py").stat().st_mode & stat.S_IXUSR  # the stand-in solver runs


def test_init_writes_nothing_over_existing_files(tmp_path):
    path = _init(tmp_path, "python")
    before = {p.name: p.read_bytes() for p in path.parent.iterdir()}
    (path.parent / "model.py").write_text("# mine\n")
    r = run_cli("init", "--evaluator", "python", path.with_name("other.yaml"))
    assert r.returncode == 2 and "model.py already exists; nothing was written" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not path.with_name("other.yaml").exists()
    assert (path.parent / "model.py").read_text() == "# mine\n" and set(before) == {"starter.yaml", "model.py"}


def test_the_starter_study_is_named_after_its_file(tmp_path):
    path = _init(tmp_path, "headneck", name="my neck study.yaml")
    assert neckopt.load_study(path).spec.name == "my-neck-study"
