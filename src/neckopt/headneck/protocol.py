"""The head-neck model's validation protocol: what was fitted to what, and the scores on the cases
nothing was fitted to (``neckopt validate``; docs/validation.md prints its output).

Calibration cases (the model's numbers come from them):
- the quasi-static segment tests, Panjabi 2001 and Nightingale 2007: the joint laws;
- Sato 2014's S-shape, a definition on the 5.8 km/h sled case: the ``apf_pde`` preset.
Validation cases (nothing was fitted to them, the numbers are frozen):
- Stemper 2004, 1.8 m/s PMHS, male50 passive: fraction of 0–140 ms inside each corridor, CORA.
No female PMHS or volunteer curves are shipped, so the female model has no validation case.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernel, joints, model, validation

PASS_INSIDE = 0.70  # the spec's check 7: at least 70 % of 0–140 ms inside each corridor


def _rotation_deg(level, moment, direction, jp):
    p = jp[joints.LEVELS.index(level)]
    applied = moment if direction == "flexion" else -moment  # joint_moment: + = extension on the upper body
    return abs(math.degrees(_kernel.deflection_for(applied, p)))


def segment_rows():
    """Calibration: the shipped (male) joints against the quasi-static data they were fitted to."""
    jp = model.joint_parameters(model.validate({"type": "headneck", "model": "male50"}))
    rows = []
    for direction in ("flexion", "extension"):
        for lv in ("c2c3", "c3c4", "c4c5", "c5c6", "c6c7"):
            m, r = joints._panjabi(lv, direction)
            err = max(abs(_rotation_deg(lv, mm, direction, jp) - rr) for mm, rr in zip(m, r))
            rows.append(
                dict(
                    case="Panjabi 2001, quasi-static",
                    role="calibration",
                    fitted="joint law of the level",
                    channel=lv.upper(),
                    measure=f"{direction}: max rotation error, deg",
                    value=err,
                )
            )
        moments = np.arange(0.5, 3.51, 0.5)
        for segment, levels in (("OC2", joints.UPPER), ("C45", ("c4c5",)), ("C67", ("c6c7",))):
            rot = np.array([sum(_rotation_deg(lv, mm, direction, jp) for lv in levels) for mm in moments])
            lo = np.interp(moments, *joints.nightingale(segment, direction, "L"))
            hi = np.interp(moments, *joints.nightingale(segment, direction, "U"))
            lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
            rows.append(
                dict(
                    case="Nightingale 2007, quasi-static",
                    role="calibration",
                    fitted="shape to 3.5 N m (O–C2: the curve)",
                    channel=segment,
                    measure=f"{direction}: inside the corridor, 0.5–3.5 N m",
                    value=float(((rot >= lo) & (rot <= hi)).mean()),
                )
            )
    return rows


def s_shape_rows():
    """Calibration: the ``apf_pde`` preset on the definition it was calibrated to."""
    r = model.simulate(
        {"preset": "apf_pde", "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0}, "duration": 0.3}
    )[0]
    sc = r.scalars
    base = dict(case="Sato 2014 S-shape, female50, 5.8 km/h", role="calibration", fitted="the apf_pde preset")
    return [
        dict(base, channel="S-shape margin", measure="deg (> 0: S-shape)", value=math.degrees(sc["s_shape_margin"])),
        dict(
            base,
            channel="head extension rel. T1",
            measure="max, deg (check 8: 10–45)",
            value=math.degrees(sc["head_rot_max"]),
        ),
        dict(base, channel="retraction", measure="max, mm (check 8: 20–80)", value=1000 * sc["retraction_max"]),
    ]


def pmhs_rows():
    """Validation: Stemper 2004, nothing fitted to it."""
    r = model.simulate(validation.settings())[0]
    if not r.ok:
        raise RuntimeError(f"the Stemper 2004 case failed: {r.message}")
    rows = []
    for name, v in validation.evaluate(r.histories).items():
        base = dict(
            case="Stemper 2004 PMHS, male50 passive, 1.8 m/s", role="validation", fitted="nothing", channel=name
        )
        rows.append(
            dict(base, measure="inside the corridor, 0–140 ms", value=v["inside"], passes=v["inside"] >= PASS_INSIDE)
        )
        rows.append(dict(base, measure="CORA against the mid-line", value=v["cora"]))
    return rows


def run():
    """Every row of the protocol (dicts: case, role, fitted, channel, measure, value[, passes])."""
    return segment_rows() + s_shape_rows() + pmhs_rows()


def markdown(rows) -> str:
    """The rows as a Markdown table, one line per case and channel, calibration first."""
    lines, order = {}, []
    for r in sorted(rows, key=lambda r: r["role"] != "calibration"):
        key = (r["role"], r["case"], r["fitted"], r["channel"])
        mark = "" if "passes" not in r else (" ✓" if r["passes"] else " ✗")
        if key not in lines:
            lines[key] = []
            order.append(key)
        lines[key].append(f"{r['measure']} {r['value']:.2f}{mark}")
    out = ["| role | case | fitted to it | channel | scores |", "|---|---|---|---|---|"]
    out += [f"| {' | '.join(k)} | {'; '.join(lines[k])} |" for k in order]
    return "\n".join(out)


def failures(rows):
    return [r for r in rows if r.get("passes") is False]
