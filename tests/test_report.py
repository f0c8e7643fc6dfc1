"""The HTML report in a real browser (headless Chromium, installed by the test command): every
section, image and interactive plot renders, nothing is fetched from the network, a click on a
run draws its curves, and a study killed mid-iteration still has a report that says it is partial."""

import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import STUDIES, run_cli, variant
from neckopt.api import rebuild_report
from neckopt.report.browser import inspect, probe
from neckopt.report.plots import _plt, _save, overlapping_tick_labels

SECTIONS = [
    "Summary",
    "Optimisation history",
    "Parameters and region of interest",
    "Iterations",
    "Metamodel accuracy",
    "Scatter matrix of parameters and responses",
    "Parallel coordinates",
    "Objective against each parameter",
    "Response surface over two parameters",
    "Curves against the targets",
    "Runs",
    "Pearson correlation",
    "Spearman correlation",
    "ANOVA of the final linear surfaces",
    "Global sensitivity (Sobol indices on the final metamodels)",
    "Confidence intervals of the identified parameters",
    "Identifiability of the parameters",
    "Ratings of the best run (CORA, ISO/TS 18571)",
    "Failed runs",
    "Study as run",
]
#: the interactive (plotly) plots of the twin oscillator's report, in page order
PLOTS = [
    "history",
    "parameters",
    "accuracy",
    "fit_history",
    "scatter_matrix",
    "parallel_coordinates",
    "slices",
    "surface_map",
    "curves",
    "anova",
    "sensitivity",
    "profiles",
]


@pytest.mark.slow
@pytest.mark.timeout(600)  # three Chromium sessions of a 5 MB page: minutes on a loaded machine
def test_report_renders_every_section_and_image_offline_in_headless_chromium(tmp_path, monkeypatch):
    study = variant(
        STUDIES / "twin-oscillator.yaml",
        tmp_path,
        name="osc-report",
        strategy__iterations=3,
        analysis__plot_files=["pdf", "svg"],
    )
    out = tmp_path / "out"
    assert run_cli("run", study, "--output", out).returncode == 0
    # the report drawn again (as `neckopt report` does: test_srsm's CLI test), and no plot of it
    # saved with tick labels on top of each other
    from matplotlib.figure import Figure

    saved, overlaps, savefig = [], {}, Figure.savefig

    def checked(fig, name, *a, **k):
        saved.append(str(name))
        if not str(name).endswith((".pdf", ".svg")):  # drawn from the same figure as its PNG: checked there
            overlaps[str(name)] = overlapping_tick_labels(fig)
        return savefig(fig, name, *a, **k)

    with monkeypatch.context() as m:
        m.setattr(Figure, "savefig", checked)
        rebuild_report(out)
    assert len(saved) >= 15 and not any(overlaps.values()), {k: v for k, v in overlaps.items() if v}
    page = inspect(out / "report.html")
    assert page["titles"] == SECTIONS and page["sections"] == len(SECTIONS)
    assert page["resources"] == 0 and not page["partial"]
    assert page["plots"] == len(PLOTS) and page["plot_errors"] == []
    assert page["unhovered"] == []  # every trace of every plot has hover text
    text = (out / "report.html").read_text(encoding="utf-8")
    assert text.count("* plotly.js v") == 1 and "<script src" not in text and "<link" not in text
    assert page["plot_ids"] == [f"plot-{p}" for p in PLOTS]
    drawn_ns = (out / "report.html").stat().st_mtime_ns
    shot = run_cli("report", out, "--screenshot")  # current: shot, not rebuilt (the CI artifact)
    assert shot.returncode == 0 and "not rebuilt" in shot.stdout, shot.stdout + shot.stderr
    assert (out / "report.html").stat().st_mtime_ns == drawn_ns
    from PIL import Image

    with Image.open(out / "report.png") as png:  # the whole page, not its first 6000 px
        assert png.size == (1280, page["height"]) and page["height"] > 6000
    assert (out / "report.png").stat().st_size > 50_000
    for stem in ("history", "parameters", "accuracy", "fit_history", "curves", "anova", "correlation_pearson"):
        for ext in ("png", "pdf", "svg"):
            assert (out / "plots" / f"{stem}.{ext}").stat().st_size > 1000, (stem, ext)
    assert (out / "plots" / "history.pdf").read_bytes().startswith(b"%PDF")
    assert b"<svg" in (out / "plots" / "history.svg").read_bytes()[:2000]


def test_objective_profiles_without_a_best_run_draw_no_empty_legend(tmp_path):
    """A study whose runs all failed has no best run and no interval: its profile plot is drawn
    without matplotlib's "No artists with labels found" warning."""
    import warnings

    from neckopt.report.plots import objective_profiles

    profiles = pd.DataFrame(
        {
            "parameter": ["k", "k", "c"],
            "bin_lower": [0.0, 0.5, 0.0],
            "bin_upper": [0.5, 1.0, 1.0],
            "best_objective": [2.0, 1.0, 1.5],
        }
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Path(objective_profiles(profiles, None, None, tmp_path / "profiles")).stat().st_size > 1000


def test_crowded_tick_labels_are_rotated_then_thinned_until_none_overlaps(tmp_path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(2.5, 2))
    ax.bar(range(12), range(12))
    ax.set_xticks(range(12), [f"parameter_{i}" for i in range(12)])
    ax.set_yticks(range(12), [f"{v:.6f}" for v in range(12)])
    fig.tight_layout()
    assert len(overlapping_tick_labels(fig)) > 20
    png = _save(fig, tmp_path / "crowded")
    assert overlapping_tick_labels(fig) == [] and (tmp_path / "crowded.png").stat().st_size > 1000 and png
    shown = [t.get_text() for t in ax.get_xticklabels() if t.get_visible()]
    assert shown[0] == "parameter_0" and 1 <= len(shown) < 12  # every k-th label, from the first
    assert all(t.get_rotation() == 45 for t in ax.get_xticklabels())
    fig, ax = plt.subplots(figsize=(6, 3))  # room for every label: untouched
    ax.set_xticks(range(4), list("abcd"))
    _save(fig, tmp_path / "roomy")
    assert all(t.get_visible() and t.get_rotation() == 0 for t in ax.get_xticklabels())


@pytest.mark.slow
def test_report_of_a_study_killed_mid_iteration_renders_and_says_it_is_partial(tmp_path):
    log = tmp_path / "eval.log"
    study = variant(
        STUDIES / "twin-oscillator.yaml",
        tmp_path,
        name="osc-killed",
        analysis__report=True,
        evaluator__options={"delay": 0.1, "log": str(log)},
    )
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "report.html").exists():  # written after iteration 1
        time.sleep(0.1)
    time.sleep(0.3)  # into the second iteration's runs
    p.kill()
    p.wait()
    assert len(pd.read_csv(out / "iterations.csv")) == 1
    page = inspect(out / "report.html")
    assert page["partial"]
    assert {"Summary", "Optimisation history", "Iterations", "Failed runs"} <= set(page["titles"])
    ok, total = page["images"]
    assert ok == total >= 1 and page["resources"] == 0


@pytest.mark.slow
def test_the_live_view_shows_a_running_study_read_only_in_headless_chromium(tmp_path):
    import threading
    import urllib.error
    import urllib.request

    from neckopt.report.live import server

    study = variant(
        STUDIES / "twin-oscillator.yaml",
        tmp_path,
        name="osc-live",
        analysis__report=True,
        evaluator__options={"delay": 0.3},
    )
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    httpd = None
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (out / "report.html").exists():  # after iteration 1
            time.sleep(0.1)
        httpd = server(out, 0)
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{httpd.server_address[1]}/"
        page = inspect(url)
        assert p.poll() is None  # still running while it was viewed
        expected = {"Summary", "Latest runs", "Optimisation history", "Iterations", "Failed runs"}
        assert expected <= set(page["titles"]), page["titles"]
        ok, total = page["images"]
        assert ok == total >= 1 and page["resources"] == 0
        text = urllib.request.urlopen(url).read().decode()
        assert "Live view of" in text and "http-equiv='refresh'" in text
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(urllib.request.Request(url, data=b"x", method="POST"))
        assert refused.value.code == 405
        shot = run_cli("serve", out, "--screenshot", tmp_path / "cli.png")  # the command's own check
        assert shot.returncode == 0 and "0 external requests" in shot.stdout, shot.stdout + shot.stderr
        assert (tmp_path / "cli.png").stat().st_size > 20_000
    finally:
        p.kill()
        p.wait()
        if httpd is not None:
            httpd.shutdown()
            httpd.server_close()


@pytest.mark.slow
def test_a_30_column_correlation_heatmap_draws_every_label_and_none_overlaps_in_chromium(tmp_path):
    """Laid out by the browser from the report's inline SVG (its labels are <text>): every row
    and column name is drawn, and no two texts of the figure — labels, cell values, title,
    colour bar — overlap."""
    import numpy as np

    from neckopt.report import embed_png
    from neckopt.report.browser import overlapping_boxes, text_boxes
    from neckopt.report.plots import correlation_heatmap

    rng = np.random.default_rng(3)
    columns = [f"head_rotation_{i}" if i % 3 == 0 else f"c{i}_rot" for i in range(30)]
    rows = ["k", "c", "k3", "damping_ratio"]
    R = pd.DataFrame(rng.uniform(-1, 1, (4, 30)), index=rows, columns=columns)
    png = correlation_heatmap(R, R.abs() * 0.1, tmp_path / "heatmap", "Pearson correlation")
    page = tmp_path / "page.html"
    page.write_text(f"<!DOCTYPE html><html><body style='max-width:1100px'>{embed_png(png)}</body></html>")
    boxes = text_boxes(page)
    drawn = [b[0] for b in boxes]
    assert all(drawn.count(c) == 1 for c in columns), sorted(set(columns) - set(drawn))
    assert all(drawn.count(r) == 3 for r in rows)  # on each of the 3 panels
    assert sum(t.startswith(("-", "0.")) for t in drawn) >= 120  # a value in every cell
    assert overlapping_boxes(boxes) == []
    assert all(b[3] - b[1] > 3 and b[4] - b[2] > 3 for b in boxes)  # drawn at a readable size


@pytest.mark.parametrize(
    "lower, upper", [(1499.6, 1500.4), (0.999991, 0.999999), (-2.5e-7, -2.4e-7), (709522.0, 748533.6), (0.1, 0.9)]
)
def test_an_interval_is_printed_with_the_digits_that_show_its_width(lower, upper):
    from neckopt.report.card import interval

    lo, hi = (float(v) for v in interval(lower, upper).split(" … "))
    assert lo < hi and abs((hi - lo) - (upper - lower)) <= 0.2 * (upper - lower)
    assert interval(lower, upper).count("e") in (0, 2)


def test_plot_axes_show_their_values_without_offset_notation(tmp_path):
    """R² of 0.99999…1 per iteration: matplotlib would label the axis "1e-6 + 9.9999e-1"."""
    from matplotlib.figure import Figure

    from neckopt.report import plots

    seen = {}
    savefig = Figure.savefig

    def keep(fig, name, *a, **k):
        fig.canvas.draw()
        seen["offsets"] = [ax.yaxis.get_offset_text().get_text() for ax in fig.axes]
        seen["ticks"] = [t.get_text() for t in fig.axes[0].get_yticklabels() if t.get_text()]
        return savefig(fig, name, *a, **k)

    fits = {k: {"f1": {"r2": 1 - 1e-7 * k, "press_rmse": 1e-3}} for k in range(1, 4)}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", keep)
        plots.fit_history(fits, tmp_path / "fits")
    assert seen["offsets"] == ["", ""]
    values = [float(t.replace("\u2212", "-")) for t in seen["ticks"]]
    assert all(0.9999996 <= v <= 1.0000001 for v in values) and len(values) >= 2


def test_response_units_come_from_unit_then_the_evaluator_then_the_history_taken_from(tmp_path):
    import yaml

    from neckopt.report import response_units
    from neckopt.study import load_study

    spec = yaml.safe_load((STUDIES / "headneck" / "nic-scatter.yaml").read_text())
    spec["responses"].update(
        {
            "nic_peak": {"from": "nic", "op": "max"},
            "rot": {"history": "head_rot_rel_t1", "unit": "deg"},
            "rot_max": {"from": "rot", "op": "max"},
            "retraction": {"scalar": "retraction_max"},
        }
    )
    for t in spec.get("targets", {}).values():
        t["file"] = str((STUDIES / "headneck" / t["file"]).resolve())
    path = tmp_path / "units.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    units = response_units(load_study(path, check_evaluator=False))
    assert units["passive.nic"] == units["active.nic_peak"] == "m²/s²"  # the channel's (channels.py)
    assert units["passive.rot"] == units["passive.rot_max"] == "deg"  # unit: wins
    assert units["active.retraction"] == "m"


@pytest.mark.slow
def test_run_serve_follows_the_study_by_its_own_reloads_to_the_full_report(tmp_path):
    """``run --serve`` on a folder that does not exist yet; a client that does only what the page
    tells a browser (reload after the refresh interval) ends on the full report, untouched."""
    import re
    import threading
    import urllib.request

    study = variant(
        STUDIES / "twin-oscillator.yaml",
        tmp_path,
        name="osc-follow",
        strategy__iterations=2,
        analysis__report=True,
        evaluator__options={"delay": 0.2},
    )
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), "--serve", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = None
        for line in p.stderr:
            found = re.search(r"live view of .*: (http://127\.0\.0\.1:\d+/)", line)
            if found:
                url = found.group(1)
                break
        assert url is not None
        threading.Thread(target=p.stderr.read, daemon=True).start()  # drained, never blocking
        pages, deadline = [], time.time() + 400
        while time.time() < deadline:
            pages.append(urllib.request.urlopen(url, timeout=60).read().decode())
            refresh = re.search(r"http-equiv='refresh' content='(\d+)'", pages[-1])
            if refresh is None:
                break
            time.sleep(int(refresh.group(1)))
        final = pages[-1]
        assert "http-equiv='refresh'" not in final and "Live view of" not in final
        assert final == (out / "report.html").read_text(encoding="utf-8")  # the full report itself
        assert "<h2>Pearson correlation</h2>" in final and "neckopt-fingerprint" in final
        assert any("iteration 1 of 2" in page or "iteration 2 of 2" in page for page in pages[:-1])
        assert p.wait(timeout=120) == 0
    finally:
        p.kill()
        p.wait()


def _running_study(path, out, X):
    """An output folder of the study file ``path`` part-way through its first iteration: the
    points ``X`` run through the study's own evaluator into the store (histories and all), no
    iteration finished, the views written, as a running study leaves it.  Returns the records."""
    import numpy as np

    from neckopt.api import study_as_run
    from neckopt.fileio import write_atomic
    from neckopt.results import write_views
    from neckopt.store import Store
    from neckopt.strategy import Context
    from neckopt.strategy.context import close_workers, workers
    from neckopt.study import load_study

    study = load_study(path)
    out.mkdir()
    write_atomic(out / "study.yaml", study_as_run(study))
    store = Store(out)
    store.set_meta(name=study.spec.name, state="running", stop_reason="running")
    evs, exs = workers(study, out)
    try:
        recs = Context(study, store, evs, exs).evaluate(np.asarray(X, float), 1, "design")
    finally:
        close_workers(evs, exs)
    write_views(out, store, study)
    store.close()
    return recs


#: on the live page: the curves plot's traces, the best run's per panel, and the hover label of
#: one of its points
_BEST_CURVES = """var gd=document.getElementById('plot-curves');
var best=[];gd.data.forEach(function(t,k){
 if(t.legendgroup==='best')best.push({k:k,x:t.x,y:t.y,name:t.name});});
Plotly.Fx.hover(gd,[{curveNumber:best[0].k,pointNumber:40}],'xy');
var hover=Array.prototype.map.call(gd.querySelectorAll('.hoverlayer .hovertext'),function(h){
 return h.textContent;});
return {names:gd.data.map(function(t){return t.name||'';}),best:best,hover:hover,
 titles:(gd.layout.annotations||[]).map(function(a){return a.text;})};"""


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_the_live_view_of_a_running_study_draws_the_best_runs_curves_on_the_targets_offline_in_chromium(
    tmp_path, monkeypatch
):
    """Four runs of the twin oscillator's first iteration in the store, none verified: the live page
    draws the best run's histories — the oscillator's own at its parameters, integrated again here
    and sampled at the target's times — over the targets and CORA's corridors, with hover text,
    fetching nothing; the other runs' curves are not read."""
    import re

    import numpy as np

    from neckopt.examples.oscillator import integrate
    from neckopt.store import Store
    from test_serve import ask, serving

    out = tmp_path / "out"
    points = [[500.0, 5.0, 0.0], [1300.0, 25.0, 6e5], [3000.0, 50.0, 2e6], [2200.0, 10.0, 1.5e6]]
    recs = _running_study(STUDIES / "twin-oscillator.yaml", out, points)
    best = min(recs, key=lambda r: r.objective)
    assert best.id == recs[1].id  # the point nearest the truth (1500, 20, 8e5)
    read, histories = [], Store.histories
    monkeypatch.setattr(Store, "histories", lambda self, run: read.append(run) or histories(self, run))
    stored = (out / Store.FILE).read_bytes()
    with serving(out) as port:
        page = inspect(f"http://127.0.0.1:{port}/")
        status, _, body = ask(port, "/")
    assert set(read) == {best.id} and (out / Store.FILE).read_bytes() == stored  # one run's, read-only
    assert status == 200 and b"http-equiv='refresh'" in body  # the live page, not a report
    assert "Curves against the targets" in page["titles"] and page["resources"] == 0
    assert page["plot_ids"] == ["plot-curves"] and page["plot_errors"] == [] and page["unhovered"] == []
    (tmp_path / "live.html").write_bytes(body)
    got = probe(tmp_path / "live.html", _BEST_CURVES, budget_ms=4000)  # before the page's 5 s reload
    assert got["names"].count("target") == 2 and got["names"].count("CORA inner") == 2
    assert "embedded runs" not in got["names"] and "selected run" not in got["names"]
    assert [b["name"] for b in got["best"]] == [f"best run ({best.id})"] * 2
    assert got["titles"] == ["<b>curve_mse_disp</b>", "<b>curve_mse_acc</b>"]
    target = pd.read_csv(STUDIES / "data" / "oscillator_target.csv")
    t, disp, acc = integrate(*(best.x))
    for b, y in zip(got["best"], (disp, acc)):
        y = np.interp(target["time"], t, y)
        np.testing.assert_allclose(b["x"], target["time"], rtol=1e-3)
        np.testing.assert_allclose(b["y"], y, rtol=2e-3, atol=2e-3 * np.abs(y).max())
    assert len(got["hover"]) == 1, got["hover"]  # the label of point 40 of its first panel
    hover = re.fullmatch(rf"best run {best.id}t = (\S+) s(\S+)", got["hover"][0].replace("\u2212", "-"))
    assert hover, got["hover"]
    assert float(hover.group(1)) == pytest.approx(target["time"][40], rel=1e-3)
    assert float(hover.group(2)) == pytest.approx(got["best"][0]["y"][40], rel=1e-3)


def test_the_iterations_table_shows_every_iteration_in_words_and_hides_optimiser_counters_in_a_toggle():
    from neckopt.report import _iterations_table

    its = pd.DataFrame(
        {
            "iteration": range(1, 13),
            "k": 1500.0,
            "lower_k": 500.0,
            "upper_k": 3000.0,
            "predicted_objective": 0.02,
            "computed_objective": 0.03,
            "verify_run": range(8, 20),
            "n_points": 7,
            "n_failed": [0] * 11 + [2],
            "note": ["asa: 1000 accepted of 3794 generated; lfopc: steps per phase 53/0/0, 0 active"] * 11
            + ["reached the iteration limit; asa: 900 accepted of 3000 generated"],
        }
    )
    text = _iterations_table(its, ["k"])
    table, toggle = text.split("<details>")
    assert table.count("<tr") == 13 and "class='scroll'" not in table  # all 12 rows, no clipping box
    assert "<th>what happened</th>" in table and "asa:" not in table and "lfopc" not in table
    assert (
        "7 runs, 2 failed; run 19 at the metamodel's optimum: objective 0.03 (predicted 0.02); "
        "reached the iteration limit" in table
    )
    assert toggle.startswith("<summary>") and toggle.count("asa: ") == 12 and toggle.count("<tr") == 13


#: after a click on the runs-table row of ``RUN``: the selected-run traces of the curves plot,
#: the row's class and the note; then the rows after sorting by objective and after filtering
_CLICK = """var row=document.querySelector("#runs-table tr[data-run='RUN']");
row.dispatchEvent(new MouseEvent('click',{bubbles:true}));
var gd=document.getElementById('plot-curves');
var sel=gd.data.filter(function(t){return t.meta&&t.meta.selected;}).map(function(t){
 return {term:t.meta.selected,name:t.name,x:t.x,y:t.y};});
var out={selected:sel,row:row.className,note:document.getElementById('selected-run').textContent};
var th=Array.prototype.filter.call(document.querySelectorAll('#runs-table th'),function(h){
 return h.textContent==='objective';})[0];
th.dispatchEvent(new MouseEvent('click',{bubbles:true}));
out.sorted=Array.prototype.map.call(document.querySelectorAll('#runs-table tbody tr'),function(r){
 return +r.getAttribute('data-run');});
var box=document.querySelector('input.filter');box.value='verify';box.dispatchEvent(new Event('input'));
out.shown=Array.prototype.filter.call(document.querySelectorAll('#runs-table tbody tr'),function(r){
 return r.style.display!=='none';}).map(function(r){return +r.getAttribute('data-run');});
return out;"""


@pytest.mark.slow
def test_a_click_on_a_run_in_the_runs_table_draws_its_curves_over_the_targets_in_chromium(tmp_path):
    """The curves drawn are the oscillator's own histories at the run's parameters (integrated
    again here, sampled at the target's times); sorting by objective puts the runs in the order
    of runs.csv's objective; the filter keeps the verification runs."""
    import numpy as np

    from neckopt.examples.oscillator import integrate

    study = variant(
        STUDIES / "twin-oscillator.yaml", tmp_path, name="osc-click", strategy__iterations=2, analysis__report=True
    )
    out = tmp_path / "out"
    assert run_cli("run", study, "--output", out).returncode == 0
    runs = pd.read_csv(out / "runs.csv")
    worst = runs.loc[runs["objective"].idxmax()]  # far from the target: unlike the best run's
    got = probe(out / "report.html", _CLICK.replace("RUN", str(int(worst["run"]))))
    assert got["row"] == "selected" and f"run {int(worst['run'])} selected" in got["note"]
    target = pd.read_csv(STUDIES / "data" / "oscillator_target.csv")
    t, disp, acc = integrate(worst["k"], worst["c"], worst["k3"])
    assert {s["term"] for s in got["selected"]} == {"curve_mse_disp", "curve_mse_acc"}
    for s in got["selected"]:
        y = np.interp(target["time"], t, disp if s["term"].endswith("disp") else acc)
        assert s["name"] == f"selected run ({int(worst['run'])})"
        np.testing.assert_allclose(s["x"], target["time"], rtol=1e-3)
        np.testing.assert_allclose(s["y"], y, rtol=2e-3, atol=2e-3 * np.abs(y).max())
    assert got["sorted"] == [int(r) for r in runs.sort_values("objective", kind="stable")["run"]]
    assert sorted(got["shown"]) == sorted(int(r) for r in runs[runs["role"] == "verify"]["run"]) and got["shown"]
