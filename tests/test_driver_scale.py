"""benchmarks/driver_scale.py: the driver at scale by simulation prints its table, with every run
of every study done once and a resume that runs none again (the benchmark stops otherwise)."""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "driver_scale.py"


def _bench():
    spec = importlib.util.spec_from_file_location("driver_scale", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table_rows(text: str) -> list[list[str]]:
    return [
        [c.strip() for c in line.strip("|").split("|")]
        for line in text.splitlines()
        if re.match(r"\| (threads|dask) \|", line)
    ]


@pytest.mark.slow
def test_the_quick_driver_benchmark_runs_every_run_once_and_prints_its_table(capsys):
    rows = _bench().main(["--quick", "--runs", "150", "--jobs", "64", "--backends", "threads", "--no-report"])
    text = capsys.readouterr().out
    assert "150 runs sleeping 0.02 s" in text
    assert "| backend | jobs | wall s |" in text and "| overhead ms/run |" in text
    (row,) = rows
    assert row["runs"] == 150 and row["ideal"] == pytest.approx(math.ceil(150 / 64) * 0.02)
    assert row["wall"] >= row["ideal"]  # 3 waves of sleeping runs cannot end sooner
    assert row["transactions"] <= 150 + 20  # a commit per finished run, the starts and memberships batched
    (cells,) = _table_rows(text)
    assert cells[:2] == ["threads", "64"] and float(cells[2]) == pytest.approx(row["wall"], abs=0.05)


@pytest.mark.slow
def test_the_quick_driver_benchmark_on_threads_and_dask_times_the_report_too(capsys):
    rows = _bench().main(["--quick", "--runs", "200"])  # the --quick table's four rows, on fewer runs
    text = capsys.readouterr().out
    assert [(r["label"], r["runs"]) for r in rows] == [
        ("threads-64", 200),
        ("threads-256", 200),
        ("dask-64", 200),
        ("dask-256", 200),
    ]
    assert len(_table_rows(text)) == 4 and "neckopt report on the 200-run store of threads-64: " in text
