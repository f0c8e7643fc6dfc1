"""Run every shipped study (``studies/**/*.yaml``) and compare what it finds with the record in
``tools/shipped_summaries.json``: the best run (objective, parameters, run id) and the number of
evaluations.

    python tools/shipped_summaries.py            # compare with the record (exit 1 on a difference)
    python tools/shipped_summaries.py --record   # write the record from this checkout
    python tools/shipped_summaries.py --only hartmann3 twin-oscillator
    python tools/shipped_summaries.py --exact    # a refactoring: every study bit for bit

Each study's verdict is one of
- ``identical``: bit for bit as recorded — what a change that leaves behaviour alone gives on the
  machine that wrote the record (docs/reproducibility.md says what else is bit-identical);
- ``equivalent``: not bit for bit — another CPU (numba's and OpenBLAS's kernels differ in the last
  bits, and an optimiser's path from there) — but as good: the best objective no worse than the
  record's by more than ``objective`` (relative, of the record's magnitude; or ``objective_abs``,
  where larger), and each parameter within its tolerance of the record's: the half-width of its
  recorded 95 % confidence interval (``confidence.csv``, for curve-matching studies) or, wider
  of the two, ``parameters`` of its range (of its value, for a parameter without bounds: a
  distribution's sample).  The tolerances are per study in the record (``tolerance``), defaults
  below, widened where the two CPUs of docs/reproducibility.md were measured to differ by more;
- ``better``: the best objective better than the record's by more than ``objective``: the
  study found a better point than the machine that wrote the record (another basin, so its
  parameters are not compared); not a failure, but worth a new record;
- ``DIFFERENT``: none of these; exit status 1 (also for anything but ``identical`` with
  ``--exact``);
- ``NEW``: the study has no record; exit status 1 (``--record`` writes one).

A study's ``tolerance`` in the record widens the defaults where another CPU was measured to end
elsewhere in a flat valley or at a noise floor (its ``note`` says what was measured).  They fit
the two CPUs measured so far (docs/reproducibility.md): on a third, a ``DIFFERENT`` is a reason
to look, not yet proof of a regression.

Each study runs into a fresh temporary folder without its report (the report does not change
what is found), a Slurm study through submitit's local cluster (the same job arrays on this
machine, submitting nothing); how long the whole set takes: BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "tools" / "shipped_summaries.json"
FOUND = ("evaluations", "iterations", "best_objective", "best_run", "best_parameters")
# objective_abs: a floor under the relative objective tolerance, for a study whose best objective
# is at its noise floor (a twin found to its solver's printed digits: 7.27e-11 and 7.50e-11 are
# the same answer, 3 % apart)
DEFAULT_TOLERANCE = {"objective": 0.02, "parameters": 0.02, "objective_abs": 0.0}


def study_files() -> list[Path]:
    return sorted(p for p in (ROOT / "studies").rglob("*.yaml") if not p.name.startswith("."))


def summarise(path: Path, scratch: Path) -> dict:
    """What the study finds: best run and evaluations from its summary.json, the parameters'
    ranges, and the half-widths of their confidence intervals where the analysis gives them."""
    import neckopt
    from neckopt.study.yamlload import load_yaml

    data, _ = load_yaml(path.read_text(), str(path))  # YAML 1.2 numbers, as neckopt reads them
    data.setdefault("analysis", {})["report"] = False
    if data.get("execution", {}).get("backend") == "slurm":  # on this machine: the backend changes no number
        data["execution"].setdefault("slurm", {})["cluster"] = "local"
    for t in data.get("targets", {}).values():
        t["file"] = str((path.parent / t["file"]).resolve())
    copy = path.parent / f".shipped-{path.stem}.yaml"  # beside the original: relative files resolve
    copy.write_text(yaml.safe_dump(data, sort_keys=False))
    out = scratch / path.stem
    try:
        res = neckopt.run_study(copy, output=out)
    finally:
        copy.unlink()
    s = res.summary
    best = s.get("best") or {}
    found = {
        "evaluations": s["evaluations"],
        "iterations": s["iterations"],
        "best_objective": best.get("objective"),
        "best_run": best.get("run"),
        "best_parameters": best.get("parameters"),
    }
    found["intervals"] = _half_widths(out / "confidence.csv")
    found["ranges"] = {
        n: [p.get("lower"), p.get("upper")]
        for n, p in data.get("parameters", {}).items()
        if isinstance(p, dict) and "lower" in p
    }
    return found


def _half_widths(path: Path) -> dict:
    if not path.exists():
        return {}
    import pandas as pd

    ci = pd.read_csv(path)
    return {r.parameter: (r.upper - r.lower) / 2 for r in ci.itertuples() if math.isfinite(r.upper - r.lower)}


def verdict(recorded: dict, found: dict) -> tuple[str, list[str]]:
    """``identical``, ``equivalent``, ``better`` or ``DIFFERENT``, and what exceeds its tolerance."""
    if all(recorded.get(k) == found.get(k) for k in FOUND):
        return "identical", []
    tol = {**DEFAULT_TOLERANCE, **recorded.get("tolerance", {})}
    why = []
    a, b = recorded.get("best_objective"), found.get("best_objective")
    margin = max(tol["objective"] * abs(a), tol["objective_abs"]) if a is not None else 0.0
    if a is not None and b is not None and b < a - margin:
        return "better", [f"best objective {b:.6g} better than the record's {a:.6g} by more than {margin:.3g}"]
    if (a is None) != (b is None):
        why.append(f"best objective {b!r} against {a!r}")
    elif a is not None and b > a + margin:
        why.append(
            f"best objective {b:.6g} worse than the record's {a:.6g} by more than {tol['objective']:.0%}"
            + (f" and {tol['objective_abs']:.3g}" if tol["objective_abs"] else "")
        )
    pa, pb = recorded.get("best_parameters") or {}, found.get("best_parameters") or {}
    ranges, intervals = found.get("ranges", {}), recorded.get("intervals", {})
    for name, va in pa.items():
        vb = pb.get(name)
        if not isinstance(va, (int, float)) or not isinstance(vb, (int, float)):
            if va != vb:
                why.append(f"{name} = {vb!r} against {va!r}")
            continue
        lo, hi = ranges.get(name, [None, None])
        # a parameter without bounds (a Monte Carlo study's sampled variable): a share of its value
        width = tol["parameters"] * ((hi - lo) if lo is not None and hi is not None else abs(va))
        allowed = max(width, intervals.get(name, 0.0))
        if abs(vb - va) > allowed:
            why.append(f"{name} = {vb:.6g} against {va:.6g} (allowed ±{allowed:.3g})")
    return ("equivalent" if not why else "DIFFERENT"), why


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--record", action="store_true", help="write the record instead of comparing")
    p.add_argument("--exact", action="store_true", help="only bit-identical counts as the same")
    p.add_argument("--only", nargs="*", help="study file stems to run (default: all)")
    p.add_argument("--json", type=Path, help="also write what was found and the verdicts to this file")
    args = p.parse_args(argv)
    files = [f for f in study_files() if not args.only or f.stem in args.only]
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    found, verdicts = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            key = str(f.relative_to(ROOT))
            found[key] = summarise(f, Path(tmp))
            if key not in record:
                verdicts[key], why = "NEW", []
            else:
                verdicts[key], why = verdict(record[key], found[key])
            print(
                f"{verdicts[key]:<10}  {key}: {found[key]['evaluations']} evaluations, "
                f"best {found[key]['best_objective']!r}",
                flush=True,
            )
            for line in why:
                print(f"    {line}", flush=True)
            if verdicts[key] != "identical" and key in record and not args.record:
                print(
                    f"    recorded: { {k: record[key].get(k) for k in FOUND} }\n"
                    f"    now:      { {k: found[key].get(k) for k in FOUND} }",
                    flush=True,
                )
    if args.json:
        args.json.write_text(json.dumps({"found": found, "verdicts": verdicts}, indent=1) + "\n")
    if args.record:
        for key, f in found.items():
            tolerance = record.get(key, {}).get("tolerance")
            record[key] = {
                **{k: f[k] for k in FOUND},
                "intervals": f["intervals"],
                **({"tolerance": tolerance} if tolerance else {}),
            }
        RECORD.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        print(f"recorded {len(found)} studies in {RECORD.relative_to(ROOT)}")
        return 0
    kinds = ("identical", "equivalent", "better", "DIFFERENT", "NEW")
    counts = {v: sum(x == v for x in verdicts.values()) for v in kinds}
    print(
        f"{len(files)} studies: {counts['identical']} identical, {counts['equivalent']} equivalent, "
        f"{counts['better']} better, {counts['DIFFERENT']} different"
        + (f", {counts['NEW']} not recorded" if counts["NEW"] else "")
    )
    bad = counts["DIFFERENT"] + counts["NEW"] + (counts["equivalent"] + counts["better"] if args.exact else 0)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
