"""``neckopt run --dry-run`` shows the points the study will evaluate first, made as the study makes
them, for every strategy and surface."""

import numpy as np
import pytest

import neckopt
from conftest import STUDIES, run_cli, variant
from neckopt.api import dry_run


def _printed_batches(text):
    """``[(header, points)]`` of a dry run's output."""
    batches = []
    for line in text.splitlines()[1:]:
        if not line.strip() or line.startswith("#"):
            break
        if line.startswith("  "):
            batches[-1][1].append([float(v) for v in line.split(",")])
        else:
            batches.append((line, []))
    return [(h, np.array(p)) for h, p in batches]


@pytest.mark.parametrize(
    "strategy",
    [
        {"type": "srsm", "surface": "quadratic", "iterations": 1},
        {"type": "sequential", "surface": "rbf", "points": 6, "iterations": 1},
        {"type": "doe", "surface": "kriging", "design": "space_filling", "points": 9},
        {"type": "direct", "sampler": "tpe", "budget": 8, "batch": 4},
    ],
    ids=["srsm", "sequential-rbf", "doe", "direct"],
)
@pytest.mark.slow
def test_the_dry_run_shows_the_points_the_study_then_evaluates_first(tmp_path, strategy):
    study = variant(STUDIES / "hartmann3.yaml", tmp_path, name="dry", strategy=strategy)
    batches = _printed_batches(dry_run(study))
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = res.runs.sort_values("run")
    shown = np.vstack([p for _, p in batches])
    first = runs[["x1", "x2", "x3"]].to_numpy()[: len(shown)]
    assert first == pytest.approx(shown, rel=1e-5, abs=1e-9)
    assert len(shown) == {"srsm": 1 + 15, "sequential": 1 + 6, "doe": 9, "direct": 4}[strategy["type"]]


@pytest.mark.slow
def test_the_dry_run_of_a_kriging_study_prints_its_first_design(tmp_path):
    """It raised ``ValueError: unknown term set 'kriging'`` with a traceback."""
    r = run_cli("run", STUDIES / "headneck" / "twin-apf-6-kriging.yaml", "--dry-run")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    batches = _printed_batches(r.stdout)
    assert [len(p) for _, p in batches] == [1 + 11] and batches[0][1].shape[1] == 6  # one round: start and design
