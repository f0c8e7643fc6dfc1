"""Run every shipped study (``studies/**/*.yaml``) and compare what it finds with the record in
``tools/shipped_summaries.json``: the best run (objective, parameters, run id) and the number of
evaluations.  A change that should leave behaviour alone (a refactoring) must leave this record
as it is, bit for bit.

    python tools/shipped_summaries.py            # compare with the record (exit 1 on a difference)
    python tools/shipped_summaries.py --record   # write the record from this checkout
    python tools/shipped_summaries.py --only hartmann3 twin-oscillator

Each study runs into a fresh temporary folder without its report (the report does not change
what is found), a Slurm study through submitit's local cluster (the same job arrays on this
machine, submitting nothing); how long the whole set takes: BENCHMARKS.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "tools" / "shipped_summaries.json"


def study_files() -> list[Path]:
    return sorted(p for p in (ROOT / "studies").rglob("*.yaml") if not p.name.startswith("."))


def summarise(path: Path, scratch: Path) -> dict:
    """What the study finds: best run and evaluations, from its summary.json."""
    import neckopt
    from neckopt.study.yamlload import load_yaml
    data, _ = load_yaml(path.read_text(), str(path))      # YAML 1.2 numbers, as neckopt reads them
    data.setdefault("analysis", {})["report"] = False
    if data.get("execution", {}).get("backend") == "slurm":   # on this machine: the backend changes no number
        data["execution"].setdefault("slurm", {})["cluster"] = "local"
    for t in data.get("targets", {}).values():
        t["file"] = str((path.parent / t["file"]).resolve())
    copy = path.parent / f".shipped-{path.stem}.yaml"      # beside the original: relative files resolve
    copy.write_text(yaml.safe_dump(data, sort_keys=False))
    try:
        res = neckopt.run_study(copy, output=scratch / path.stem)
    finally:
        copy.unlink()
    s = res.summary
    best = s.get("best") or {}
    return {"evaluations": s["evaluations"], "iterations": s["iterations"],
            "best_objective": best.get("objective"), "best_run": best.get("run"),
            "best_parameters": best.get("parameters")}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--record", action="store_true", help="write the record instead of comparing")
    p.add_argument("--only", nargs="*", help="study file stems to run (default: all)")
    args = p.parse_args(argv)
    files = [f for f in study_files() if not args.only or f.stem in args.only]
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    found, differ = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            key = str(f.relative_to(ROOT))
            found[key] = summarise(f, Path(tmp))
            same = record.get(key) == found[key]
            print(f"{'same' if same else 'DIFFERENT'}  {key}: {found[key]['evaluations']} evaluations, "
                  f"best {found[key]['best_objective']!r}", flush=True)
            if not same:
                differ.append(key)
                if key in record and not args.record:
                    print(f"    recorded: {record[key]}\n    now:      {found[key]}", flush=True)
    if args.record:
        record.update(found)
        RECORD.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        print(f"recorded {len(found)} studies in {RECORD.relative_to(ROOT)}")
        return 0
    print(f"{len(files) - len(differ)} of {len(files)} studies as recorded")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
