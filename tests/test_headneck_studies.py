"""The head-neck studies of studies/ through `neckopt run` (issue #3, item 8)."""

import sys

import numpy as np
import pandas as pd
import pytest

import neckopt
from conftest import STUDIES, run_cli, variant

TRUTH3 = {"KP": 1.0, "KD": 0.08, "TND": 0.025}
RANGES3 = {"KP": 10.0, "KD": 1.0, "TND": 0.050}


@pytest.mark.slow
def test_apf_twin_fits_the_target_as_well_as_the_truth_and_identifies_kp_kd_tnd_within_5_percent(tmp_path):
    """The shipped study with its end-game (issue #21): the found objective at or below the
    objective at the truth (the target's 2 % noise floor), each parameter within 5 % of its range."""
    from neckopt.bench.methods import reference_optimum
    from neckopt.study import load_study

    study = variant(STUDIES / "headneck" / "twin-apf-3.yaml", tmp_path)
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.summary["failed"] == 0 and res.summary["iterations"] <= 20
    at_truth, _ = reference_optimum(load_study(study), tmp_path)
    assert res.best.objective <= at_truth
    errors = {n: abs(res.best.parameters[n] - TRUTH3[n]) / RANGES3[n] for n in TRUTH3}
    assert max(errors.values()) < 0.05, errors
    ratings = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert "cora:retraction" in ratings.columns


@pytest.mark.slow
def test_six_parameter_twin_writes_the_correlation_matrix(tmp_path):
    study = variant(
        STUDIES / "headneck" / "twin-apf-6.yaml",
        tmp_path,
        strategy__iterations=2,
        strategy__global_iterations=0,
        strategy__end_game__iterations=1,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.summary["iterations"] == 3  # two, and one of the end-game
    notes = " ".join(pd.read_csv(tmp_path / "out" / "iterations.csv")["note"].astype(str))
    assert "not determined" in notes  # the activation constants (Fig. 4.4's weak ones)
    corr = pd.read_csv(tmp_path / "out" / "correlation.csv", index_col=0)
    assert list(corr.index) == ["KP", "KD", "TND", "TNA_a", "TNA_d", "TNE"]
    assert {"objective", "curve_mse_head_rot"} <= set(corr.columns)


@pytest.mark.slow
def test_a_fit_to_the_pmhs_case_moves_the_joints_but_not_into_the_corridors(tmp_path):
    """docs/validation.md: fitting the joint scales to the Stemper mid-lines gives stiffness
    1.79 ×, damping 0.52 ×, the failure reach at its lower bound — and no more of the curves inside
    the corridors than the shipped, unfitted joints (scales 1).  The failure reach barely moves
    the curves (the joints stay short of failure): the fit ends at 0.25 on one CPU and at 0.35
    with the foreign-CPU pass's kernels, so it is held to an objective no worse than at 0.25."""
    from neckopt.bench.methods import _context
    from neckopt.headneck import validation
    from neckopt.headneck.model import simulate
    from neckopt.study import load_study

    study = STUDIES / "validation" / "stemper2004-1.8ms.yaml"
    res = neckopt.run_study(study, output=tmp_path / "out")
    best = res.best.parameters
    assert best["stiffness_scale"] == pytest.approx(1.79, abs=0.05)
    assert best["damping_scale"] == pytest.approx(0.52, abs=0.05)
    with _context(load_study(study), tmp_path / "documented") as ctx:
        at = {"stiffness_scale": best["stiffness_scale"], "damping_scale": best["damping_scale"], "failure_reach": 0.25}
        documented = ctx.evaluate(np.array([[at[n] for n in ctx.space.names]]), 0, "documented")[0]
    assert res.best.objective <= documented.objective * 1.01 + 1e-12, (res.best.objective, documented.objective)

    def worst_inside(joints):
        r = simulate(validation.settings(joints=joints))[0]
        return min(v["inside"] for v in validation.evaluate(r.histories).values())

    fitted = worst_inside({k: float(v) for k, v in best.items()})
    assert 0.70 <= fitted <= worst_inside({}) + 0.01


@pytest.mark.slow
def test_s_shape_calibration_study_does_at_least_as_well_as_the_shipped_preset(tmp_path):
    """studies/validation/sato2014-s-shape.yaml (CMA-ES, seeded) ends feasible with an S-shape
    margin at least the ``apf_pde`` preset's — the study's own result on the machine that made it,
    rounded to 2–3 digits: 0.02930 rad — less 5 %, and above 1.5°.  Not the preset's numbers:
    CMA-ES's path through 14 parameters depends on the last bits of the simulator's results and
    so on the CPU: on an AVX-512 machine it found 0.02928 rad at KP 18.5, on an AMD EPYC (AVX2)
    0.02841 rad at KP 16.2, 3.0 % less (docs/reproducibility.md); the margin is what the study is
    for, and its plateau is flat in KP."""
    from neckopt.bench.methods import _context
    from neckopt.headneck.settings import PRESETS
    from neckopt.study import load_study

    study = variant(STUDIES / "validation" / "sato2014-s-shape.yaml", tmp_path)
    res = neckopt.run_study(study, output=tmp_path / "out")  # no report
    preset = PRESETS["apf_pde"]
    shipped = {
        "KP": preset["controller"]["kp"],
        "KD": preset["controller"]["kd"],
        "TND": preset["controller"]["delay"],
        "PDE": preset["muscles"]["damping"],
        **{f"CCO_{g}": v for g, v in preset["muscles"]["cocontraction"].items()},
    }
    loaded = load_study(study)
    assert set(shipped) == set(res.best.parameters)
    with _context(loaded, tmp_path / "preset") as ctx:
        at_preset = ctx.evaluate(np.array([[shipped[n] for n in ctx.space.names]]), 0, "preset")[0]
    assert at_preset.ok and at_preset.feasible
    assert res.summary["best"]["feasible"]
    margin, preset_margin = -res.best.objective, -at_preset.objective
    assert margin >= 0.95 * preset_margin, (margin, preset_margin)
    assert margin > 0.026  # S-shape margin, rad (1.5°)


@pytest.mark.slow
def test_passive_vs_active_script_writes_plot_ready_curves(tmp_path):
    import subprocess

    out = subprocess.run(
        [sys.executable, str(STUDIES / "headneck" / "passive_vs_active.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    df = pd.read_csv(tmp_path / "curves.csv")
    assert df["apf_pde:head_rot_rel_t1"].max() < 0.8 * df["psv:head_rot_rel_t1"].max()
    assert (tmp_path / "passive_vs_active.png").stat().st_size > 1000


@pytest.mark.slow
def test_bad_headneck_settings_point_at_their_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    src = (STUDIES / "headneck" / "twin-apf-3.yaml").read_text()
    bad.write_text(
        src.replace("  controller: {type: apf,", "  controller: {type: pid,").replace(
            "data/twin3_target.csv", str(STUDIES / "headneck" / "data" / "twin3_target.csv")
        )
    )
    out = run_cli("check", bad)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if "type: pid" in t)
    assert f"bad.yaml:{line}:" in out.stderr and "controller" in out.stderr, out.stderr
    bad.write_text(bad.read_text().replace("type: pid", "type: apf").replace('kp: "{KP}"', 'kp: "{KPX}"'))
    out = run_cli("check", bad)
    assert out.returncode == 2 and "KPX" in out.stderr, out.stderr


def test_channels_command_lists_units():
    out = run_cli("channels", "headneck")
    assert out.returncode == 0
    assert "head_cg_x_rel_t1" in out.stdout and "[m]" in out.stdout and "nic_max" in out.stdout


def test_the_model_code_and_the_pulse_file_are_part_of_what_a_resume_checks(tmp_path):
    from neckopt.headneck.evaluator import HeadneckEvaluator, model_digest

    pulse = tmp_path / "t1.csv"
    pulse.write_text("time,sled_ax\n0,0\n0.1,10\n")
    settings = {"type": "headneck", "pulse": {"type": "t1", "file": "t1.csv"}}
    before = HeadneckEvaluator.inputs(settings, tmp_path)
    assert before["the head-neck model (neckopt/headneck)"] == model_digest()
    pulse.write_text("time,sled_ax\n0,0\n0.1,11\n")
    after = HeadneckEvaluator.inputs(settings, tmp_path)
    assert after["the pulse file t1.csv"] != before["the pulse file t1.csv"]
    assert HeadneckEvaluator.inputs({"type": "headneck"}, tmp_path) == {
        "the head-neck model (neckopt/headneck)": model_digest()
    }
