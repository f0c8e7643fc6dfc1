"""Rating tables (like Table 4.4 of the thesis): CORA and ISO/TS 18571 per rated history and
their averages, for the best run of each output folder (a configuration) or for every run."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def rating_table(folders, all_runs: bool = False) -> pd.DataFrame:
    """One row per configuration (its best run) or per run; columns ``cora:<response>``,
    ``iso18571:<response>``, ``cora:mean``, ``iso18571:mean``."""
    from ..results import open_results

    rows = []
    for folder in folders:
        res = open_results(folder)
        try:
            runs = res.runs
            cols = [c for c in runs.columns if c.startswith(("cora:", "iso18571:"))]
            if not cols:
                continue
            name = res.summary.get("name") or Path(folder).name
            if all_runs:
                sel = runs[runs["status"] == "ok"]
            elif res.best is not None:
                sel = runs[runs["run"] == res.best.run]
            else:
                continue
            for _, r in sel.iterrows():
                rows.append(
                    {
                        "configuration": name,
                        "run": int(r["run"]),
                        "objective": r["objective"],
                        **{c: r[c] for c in cols},
                    }
                )
        finally:
            res.close()
    return pd.DataFrame(rows)
