"""The thesis studies of studies/thesis/ end to end, with reduced iteration counts (the full
settings are the files' own; docs/thesis.md)."""

import subprocess
import sys

import pandas as pd
import pytest

from conftest import STUDIES, run_cli, variant

THESIS = STUDIES / "thesis"


@pytest.mark.slow
def test_paper_b_apf_and_mlf_each_optimised_then_rated_side_by_side(tmp_path):
    outs = []
    for ctrl in ("apf", "mlf"):
        study = variant(THESIS / f"paper-b-{ctrl}.yaml", tmp_path, strategy__iterations=1)
        out = tmp_path / ctrl
        r = run_cli("run", study, "--output", out, "--quiet")
        assert r.returncode == 0, r.stderr
        outs.append(out)
    r = run_cli("rate", *outs, "--output", tmp_path / "ratings.csv")
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "ratings.csv")
    assert list(table["configuration"]) == ["thesis-paper-b-apf", "thesis-paper-b-mlf"]
    assert table[["cora:retraction", "cora:head_rot"]].notna().all().all()


@pytest.mark.slow
@pytest.mark.parametrize("scheme,terms", [(1, 2), (2, 3), (3, 5), (4, 5)])
def test_paper_c_schemes_write_the_parameter_objective_correlation_matrix(tmp_path, scheme, terms):
    study = variant(THESIS / f"paper-c-opt{scheme}.yaml", tmp_path, strategy__iterations=1)
    r = run_cli("run", study, "--output", tmp_path / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    corr = pd.read_csv(tmp_path / "out" / "correlation.csv", index_col=0)
    assert list(corr.index) == ["KP", "KD", "TND", "TNA_a", "TNA_d", "TNE"]
    assert sum(c.startswith("curve_mse_") for c in corr.columns) == terms and "objective" in corr.columns


@pytest.mark.slow
def test_paper_e_table_has_the_eight_configurations_and_the_table_4_4_rows(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            str(THESIS / "paper_e_table.py"),
            "--iterations",
            "1",
            "--no-report",
            "--output",
            str(tmp_path / "e"),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    t = pd.read_csv(tmp_path / "e" / "table-4-4.csv", index_col=0)
    assert list(t.columns) == [
        "PSV",
        "PSV+CCo",
        "PSV+PDE",
        "PSV+APF",
        "PSV+CCo+PDE",
        "PSV+CCo+APF",
        "PSV+PDE+APF",
        "PSV+PDE+CCo+APF",
    ]
    assert list(t.index) == ["HCG-x", "HCG-z", "HCG-ry", "Average HCG"] + [f"C{i}-ry" for i in range(1, 8)] + [
        "Average Cervical Spine",
        "Total Average",
    ]
    assert ((t >= 0) & (t <= 1)).all().all()
    # the passive model (67 degrees of head extension at 5.8 km/h) is the worst match to an active target
    assert t.loc["Total Average"].idxmin() == "PSV"
    speeds = pd.read_csv(tmp_path / "e" / "speeds.csv")
    assert len(speeds) == 24 and set(speeds["pulse"]) == {"5.8 km/h", "8.1 km/h", "10 km/h"}


@pytest.mark.slow
def test_paper_d_upright_cocontraction_and_the_combined_and_distributed_controllers(tmp_path):
    study = variant(THESIS / "paper-d-upright.yaml", tmp_path, strategy__iterations=1)
    r = run_cli("run", study, "--output", tmp_path / "upright", "--quiet")
    assert r.returncode == 0, r.stderr
    runs = pd.read_csv(tmp_path / "upright" / "runs.csv")
    assert {f"CCO_{g}" for g in ("scm", "splenius", "suboccipitals")} <= set(runs.columns)
    # some co-contraction pattern holds the head better than none (which flexes it ~16 degrees)
    assert runs["head_rot_end"].abs().min() < 0.1
    for ctrl in ("combined", "distributed"):
        study = variant(THESIS / f"paper-d-{ctrl}.yaml", tmp_path, strategy__iterations=1)
        r = run_cli("run", study, "--output", tmp_path / ctrl, "--quiet")
        assert r.returncode == 0, r.stderr
        assert "KP_MLF" in pd.read_csv(tmp_path / ctrl / "runs.csv").columns


@pytest.mark.slow
def test_paper_f_nine_pulses_passive_vs_active_with_t_tests(tmp_path):
    r = subprocess.run(
        [sys.executable, str(THESIS / "paper_f.py"), "--output", str(tmp_path / "f")],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    t = pd.read_csv(tmp_path / "f" / "paper-f.csv")
    assert len(t) == 18 and (t["status"] == "ok").all()
    assert sorted(t["outcome"].value_counts()) == [6, 12]  # 3 injured, 6 uninjured, twice
    assert (t["nic_100"] > 0).all() and (t["hr_contact_start"] < t["hr_contact_end"]).all()
    tests = pd.read_csv(tmp_path / "f" / "paper-f-ttests.csv")
    assert len(tests) == 18 and tests["p"].between(0, 1).all()
    assert (t["hr_contact_start"] < t["hr_first_contact_end"]).all()
    assert (t["hr_first_contact_end"] <= t["hr_contact_end"]).all()
    side = pd.read_csv(tmp_path / "f" / "paper-f-thesis.csv")
    assert side["model p"].dropna().between(0, 1).all() and side["direction kept"].dropna().between(0, 1).all()


@pytest.mark.slow
def test_paper_e_in_one_multi_case_study_recovers_the_twin_and_reports_every_case(tmp_path):
    """KP, KD and TND against the 5.8, 8.1 and 10 km/h targets at once: within 5 % of their
    ranges of the truth the targets were made with, and the report draws all nine curves."""
    import re

    import neckopt
    from neckopt.analysis import curve_bundles
    from neckopt.store import Store
    from neckopt.strategy import Context

    study = variant(THESIS / "paper-e-multicase.yaml", tmp_path, analysis={"report": True, "plot_files": []})
    res = neckopt.run_study(study, output=tmp_path / "out")
    s = neckopt.load_study(study)
    for name, value in s.spec.benchmark.truth.items():
        p = s.spec.parameters[name]
        assert abs(res.best.parameters[name] - value) / (p.upper - p.lower) < 0.05, (name, res.best.parameters)
    store = Store(tmp_path / "out", readonly=True)
    try:
        bundles = curve_bundles(Context(s, store, None, None), res.runs)
    finally:
        store.db.close()
    assert {b["response"] for b in bundles.values()} == {
        f"{c}.{r}" for c in ("v58", "v81", "v100") for r in ("retraction", "head_rot", "c4_rot")
    }
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Curves against the targets" in html
    assert re.search(r"rot_growth", (tmp_path / "out" / "runs.csv").read_text())


@pytest.mark.slow
def test_paper_f_phase_split_is_what_the_head_neck_page_quotes():
    """docs/headneck.md's table of head extension relative to T1 before and after the rebound
    comes from studies/thesis/paper_f_phases.py; a model change that moves it fails here."""
    import importlib.util
    import re

    spec = importlib.util.spec_from_file_location("paper_f_phases", THESIS / "paper_f_phases.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    m = mod.peaks()
    page = (THESIS.parents[1] / "docs" / "headneck.md").read_text()
    for config in mod.CONFIGS:
        row = re.search(rf"^\| {re.escape(config)} \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", page, re.M)
        assert row, config
        quoted = [float(v.strip().replace("−", "-")) for v in row.groups()]
        quoted_by_table = list(m.loc[config, ["head before", "head after", "head whole"]])
        assert quoted == pytest.approx(quoted_by_table, abs=0.006), config
