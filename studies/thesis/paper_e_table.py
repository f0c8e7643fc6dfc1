"""Paper E: the eight configurations of the thesis' Table 4.3 on the built-in female model —
seven calibrated by their YAML studies (paper-e-*.yaml), the passive model as it is — then
rated like Table 4.4 (CORA of each curve against the target, the head and cervical averages
and the total), and each configuration's calibrated design evaluated at the 8.1 and 10 km/h
pulses (Sato 2014's first series: delta-v 2.25 and 2.78 m/s, peaks 27 and 37 m/s²).

    python paper_e_table.py [--iterations N] [--jobs 2] [--plot-files pdf] [--no-report] [--output results/thesis-paper-e]

Writes table-4-4.csv (rows: the Table 4.4 kinematics; columns: the eight configurations) and
speeds.csv (NIC max, peak head extension relative to T1, peak retraction per configuration and
pulse) into the output folder.
"""
from __future__ import annotations

import argparse
import copy
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

import neckopt
from neckopt.headneck import simulate
from neckopt.metrics import cora, resample

HERE = Path(__file__).resolve().parent
CONFIGS = ["psv", "psv-cco", "psv-pde", "psv-apf", "psv-cco-pde", "psv-cco-apf", "psv-pde-apf", "psv-pde-cco-apf"]
ROWS = {"HCG-x": "head_cg_x_rel_t1", "HCG-z": "head_cg_z_rel_t1", "HCG-ry": "head_rot_y",
        **{f"C{i}-ry": f"c{i}_rot_y" for i in range(1, 8)}}
PULSES = {"5.8 km/h": (1.61, 42.0), "8.1 km/h": (2.25, 27.0), "10 km/h": (2.78, 37.0)}


def calibrate(name, out, iterations, plot_files=("pdf",), report=True):
    """Run (or resume) the calibration study of one configuration into ``out/name``;
    ``plot_files``: the vector files beside each report's PNGs (analysis.plot_files);
    ``report``: write each calibration's report (analysis.report)."""
    data = yaml.safe_load((HERE / f"paper-e-{name}.yaml").read_text())
    data["strategy"]["iterations"] = iterations
    data.setdefault("analysis", {}).update(plot_files=list(plot_files), report=report)
    data["targets"]["ref"]["file"] = str(HERE / data["targets"]["ref"]["file"])
    tmp = out / f"{name}.yaml"
    tmp.write_text(yaml.safe_dump(data, sort_keys=False))
    neckopt.run_study(tmp, output=out / name, resume=(out / name / "neckopt.db").exists())   # a rerun continues


def settings_and_design(name, out):
    """The calibrated configuration: its evaluator settings and best design (passive: none)."""
    if name == "psv":
        spec = yaml.safe_load((HERE / "paper-e-psv-apf.yaml").read_text())["evaluator"]
        spec.update(controller={"type": "none"}, muscles={"damping": 0.0, "cocontraction": 0.0})
        return spec, {}
    data = yaml.safe_load((HERE / f"paper-e-{name}.yaml").read_text())
    return data["evaluator"], dict(neckopt.open_results(out / name).best.parameters)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=10, help="SRSM iterations of each calibration (thesis: 10)")
    ap.add_argument("--output", default="results/thesis-paper-e")
    ap.add_argument("--jobs", type=int, default=2, help="calibrations run at once (processes)")
    ap.add_argument("--plot-files", default="pdf", help="vector files beside the reports' PNGs: "
                    "comma-separated pdf, svg; '' for PNG only")
    ap.add_argument("--no-report", action="store_true", help="no report per calibration (the tables only)")
    args = ap.parse_args()
    plot_files = [f for f in args.plot_files.split(",") if f]
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    todo = [n for n in CONFIGS[1:] if not (out / n / "summary.json").exists()]
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for f in [pool.submit(calibrate, n, out, args.iterations, plot_files, not args.no_report) for n in todo]:
            f.result()
    target = pd.read_csv(HERE / "data" / "paper_e_target.csv")
    t = target["time"].to_numpy()
    table, speeds = {}, []
    for name in CONFIGS:
        settings, design = settings_and_design(name, out)
        label = name.upper().replace("-", "+").replace("CCO", "CCo")
        runs = {}
        for pulse, (dv, peak) in PULSES.items():
            s = copy.deepcopy(settings)
            s["pulse"] = {"type": "sled", "delta_v": dv, "peak": peak}
            s["channels"] = list(ROWS.values()) + ["head_rot_rel_t1"]
            runs[pulse] = r = simulate(s, [design])[0]
            speeds.append({"configuration": label, "pulse": pulse, "status": r.status,
                           "nic_max (m²/s²)": r.scalars.get("nic_max"), "head_rot_max (deg)":
                           np.degrees(r.scalars["head_rot_max"]) if r.ok else np.nan,
                           "retraction_max (mm)": 1e3 * r.scalars["retraction_max"] if r.ok else np.nan,
                           **{k: v for k, v in design.items()}})
        base = runs["5.8 km/h"]
        col = {}
        for row, ch in ROWS.items():
            tt, y = base.histories[ch]
            col[row] = cora(t, target[ch].to_numpy(), resample(tt, y, t))["total"] if base.ok else np.nan
        col["Average HCG"] = np.mean([col[k] for k in ("HCG-x", "HCG-z", "HCG-ry")])
        col["Average Cervical Spine"] = np.mean([col[f"C{i}-ry"] for i in range(1, 8)])
        col["Total Average"] = np.mean([col["Average HCG"], col["Average Cervical Spine"]])
        table[label] = col
    order = ["HCG-x", "HCG-z", "HCG-ry", "Average HCG"] + [f"C{i}-ry" for i in range(1, 8)] + \
            ["Average Cervical Spine", "Total Average"]
    t44 = pd.DataFrame(table).loc[order]
    t44.to_csv(out / "table-4-4.csv", index_label="kinematics", float_format="%.3f")
    pd.DataFrame(speeds).to_csv(out / "speeds.csv", index=False, float_format="%.5g")
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print("CORA against the target (Table 4.4 layout):")
        print(t44.to_string(float_format=lambda v: f"{v:.2f}"))
        print("\nthe calibrated designs at three pulses:")
        print(pd.DataFrame(speeds).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"written: {out / 'table-4-4.csv'}, {out / 'speeds.csv'}")


if __name__ == "__main__":
    main()
