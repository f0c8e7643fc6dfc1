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
    """256 concurrent runs on threads (the other test: 64, on threads and on Dask)."""
    rows = _bench().main(["--quick", "--runs", "600", "--jobs", "256", "--backends", "threads", "--no-report"])
    text = capsys.readouterr().out
    assert "600 runs sleeping 0.02 s" in text
    assert "| backend | jobs | wall s |" in text and "| overhead ms/run |" in text
    (row,) = rows
    assert row["runs"] == 600 and row["ideal"] == pytest.approx(math.ceil(600 / 256) * 0.02)
    assert row["wall"] >= row["ideal"]  # 3 waves of sleeping runs cannot end sooner
    assert row["transactions"] <= 600 + 20  # a commit per finished run, the starts and memberships batched
    (cells,) = _table_rows(text)
    assert cells[:2] == ["threads", "256"] and float(cells[2]) == pytest.approx(row["wall"], abs=0.05)


@pytest.mark.slow
def test_the_quick_driver_benchmark_on_threads_and_dask_times_the_report_too(capsys):
    rows = _bench().main(["--quick", "--runs", "200", "--jobs", "64"])  # the --quick table's 64-job rows
    text = capsys.readouterr().out
    assert [(r["label"], r["runs"]) for r in rows] == [("threads-64", 200), ("dask-64", 200)]
    assert len(_table_rows(text)) == 2 and "neckopt report on the 200-run store of threads-64: " in text
