"""How common is Sato 2014's female S-shape (spec §7 check 8) inside the cited parameter ranges?
The shipped ``apf_pde`` preset is the optimum of studies/validation/sato2014-s-shape.yaml; this
samples the ranges at random instead.  Female50, APF + PDE + co-contraction, 5.8 km/h sled
pulse; a Latin hypercube over the controller, activation, damping and co-contraction ranges
below, each design scored by the S-shape margin at the peak retraction of the C0–C1 joint:
min(head flexion relative to the neck link, link extension relative to T1), in degrees
(> 0: the S-shape is there).  Prints the distribution, the best designs with the other check-8
figures, the same search with a co-contraction per muscle group (each 0–5 %), and with the
SCM's APF weight at 0; first, the preset's margin with the step halved and under 200 random
5 % changes of its parameters.  "Plausible" designs meet check 8's other ranges and the spec's T1 response
(§5: T1 x-acceleration peak 1.0–1.6× the sled's, 5–25 ms after it; T1 extension 3–12° at 150 ms).

    python benchmarks/headneck_s_shape.py [--designs 2048] [--seed 1]
"""

import argparse

import numpy as np
from scipy.stats import qmc

from neckopt.headneck import simulate
from neckopt.headneck.anatomy import GROUP_NAMES
from neckopt.headneck.settings import PRESETS

# name: (lower, upper, source)
RANGES = {
    "KP": (0.0, 20.0, "1/rad; spec §4 study bounds"),
    "KD": (0.0, 2.0, "s/rad; spec §4 study bounds"),
    "TND": (0.004, 0.030, "s; thesis Table 4.1 4.23 ms to Wochner 2022 25 ms"),
    "TNE": (0.010, 0.040, "s; Winters 1995, DSEM (data §5)"),
    "TNA_a": (0.005, 0.020, "s; Winters 1995, OpenSim (data §5)"),
    "TNA_d": (0.020, 0.060, "s; Winters 1995, OpenSim (data §5)"),
    "CCO": (0.0, 0.05, "fraction; the Paper D/E study bounds"),
    "PDE": (2.0e4, 4.0e4, "Pa s; thesis, discussion of Paper E: 5-10 x 0.004 kN ms/mm2"),
}
SLED = {"type": "sled", "delta_v": 1.61, "peak": 42.0}
START = {
    "controller": {"type": "apf", "kp": 2.0, "kd": 0.2, "delay": 0.025},  # §8.2's suggested start
    "muscles": {"damping": 3.0e4, "cocontraction": 0.02},
}


def ranges(per_group=False):
    """RANGES, with CCO split into one range per muscle group when ``per_group``."""
    if not per_group:
        return RANGES
    out = {k: v for k, v in RANGES.items() if k != "CCO"}
    return {**out, **{f"CCO_{g}": RANGES["CCO"] for g in GROUP_NAMES}}


def settings(scm_weight=1.0, per_group=False):
    cco = {g: f"{{CCO_{g}}}" for g in GROUP_NAMES} if per_group else "{CCO}"
    return {
        "pulse": SLED,
        "duration": 0.3,
        "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}", "weights": {"scm": scm_weight}},
        "activation": {"tne": "{TNE}", "tna_a": "{TNA_a}", "tna_d": "{TNA_d}"},
        "muscles": {"damping": "{PDE}", "cocontraction": cco},
    }


def score(run):
    """S-shape margin (deg) and the other check-8 figures of one run."""
    h = run.histories
    t, oc = h["oc_x_rel_t1"]
    i = int(np.argmin(oc))
    head_link = np.degrees(h["head_rot_rel_link"][1][i])
    link = np.degrees(h["link_rot_rel_t1"][1][i])
    x = h["head_cg_x_rel_t1"][1]
    j = int(np.argmin(x))
    head_max = np.degrees(h["head_rot_rel_t1"][1].max())
    plausible = 10 <= head_max <= 45 and 0.020 <= -x[j] <= 0.080 and 0.080 <= t[j] <= 0.160
    ta, a, sled = h["t1_ax"][0], h["t1_ax"][1], h["sled_ax"][1]
    lag = ta[np.argmax(a)] - ta[np.argmax(sled)]
    t1_ok = (
        1.0 <= a.max() / sled.max() <= 1.6
        and 0.005 <= lag <= 0.025
        and 3 <= np.degrees(np.interp(0.150, ta, h["t1_rot_y"][1])) <= 12
    )
    return dict(
        margin=min(-head_link, link),
        head_link=head_link,
        link=link,
        t_oc=t[i] * 1e3,
        head_max=head_max,
        retraction=-x[j] * 1e3,
        t_retraction=t[j] * 1e3,
        plausible=plausible and t1_ok,
    )


def search(n, seed, scm_weight, per_group=False):
    r = ranges(per_group)
    names = list(r)
    lo, hi = np.array([r[k][0] for k in names]), np.array([r[k][1] for k in names])
    X = qmc.scale(qmc.LatinHypercube(d=len(names), seed=seed).random(n), lo, hi)
    runs = simulate(settings(scm_weight, per_group), [dict(zip(names, map(float, x))) for x in X])
    return [(score(r), dict(zip(names, x))) for r, x in zip(runs, X) if r.ok]


def report(title, rows, top=5):
    m = np.array([s["margin"] for s, _ in rows])
    ok = [(s, x) for s, x in rows if s["plausible"]]
    print(
        f"\n{title}: {len(rows)} designs ran; S-shape margin (deg) median {np.median(m):.2f}, "
        f"90th percentile {np.percentile(m, 90):.2f}, max {m.max():.2f}; "
        f"{int((m > 0).sum())} with margin > 0, {int((m > 1).sum())} > 1 deg; "
        f"{len(ok)} meet the other check-8 ranges and T1's response, "
        f"of which {sum(s['margin'] > 0 for s, _ in ok)} > 0"
    )
    for s, x in sorted(ok, key=lambda r: -r[0]["margin"])[:top]:
        print(
            f"  margin {s['margin']:+.2f}  head/link {s['head_link']:+.2f}  link {s['link']:.1f}  "
            f"at {s['t_oc']:.0f} ms | head max {s['head_max']:.1f}  retraction {s['retraction']:.1f} mm "
            f"at {s['t_retraction']:.0f} ms | " + " ".join(f"{k}={v:.3g}" for k, v in x.items())
        )


def robustness(seed, n=200, change=0.05):
    """The apf_pde preset's S-shape margin at half the step, and with every number of its
    controller and muscle settings multiplied by 1 + change * N(0, 1), independently per design."""
    base = {"pulse": SLED, "duration": 0.3, "preset": "apf_pde"}
    m = [score(simulate({**base, "dt": dt})[0])["margin"] for dt in (1e-4, 5e-5)]
    print(f"\napf_pde preset: margin {m[0]:+.3f} deg at dt 0.1 ms, {m[1]:+.3f} deg at 0.05 ms")
    p = PRESETS["apf_pde"]
    names = ["kp", "kd", "delay", "damping", *p["muscles"]["cocontraction"]]
    values = np.array(
        [
            p["controller"]["kp"],
            p["controller"]["kd"],
            p["controller"]["delay"],
            p["muscles"]["damping"],
            *p["muscles"]["cocontraction"].values(),
        ]
    )
    scaled = values * (1 + change * np.random.default_rng(seed).standard_normal((n, len(values))))
    settings = {
        **base,
        "controller": {"kp": "{kp}", "kd": "{kd}", "delay": "{delay}"},
        "muscles": {"damping": "{damping}", "cocontraction": {g: f"{{{g}}}" for g in p["muscles"]["cocontraction"]}},
    }
    rows = [score(r) for r in simulate(settings, [dict(zip(names, map(float, np.clip(x, 0, None)))) for x in scaled])]
    mm = np.array([r["margin"] for r in rows])
    print(
        f"{n} designs with {change:.0%} random changes: margin min {mm.min():+.2f}, median "
        f"{np.median(mm):+.2f}, max {mm.max():+.2f} deg; {sum(r['plausible'] for r in rows)} plausible"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=2048)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    for k, (lo, hi, src) in RANGES.items():
        print(f"{k:6s} {lo:g} – {hi:g}  ({src})")
    for title, extra in (
        ("§8.2's suggested start (KP 2 /rad, KD 0.2 s/rad, TND 25 ms, PDE 3e4 Pa s, CCo 2 %)", START),
        ("the apf_pde preset", {"preset": "apf_pde"}),
    ):
        run = simulate({"pulse": SLED, "duration": 0.3, **extra})[0]
        s = score(run)
        hl = run.histories["head_rot_rel_link"]
        k = int(np.argmin(hl[1]))
        print(
            f"\n{title}: at the C0–C1 peak retraction ({s['t_oc']:.0f} ms) head/link "
            f"{s['head_link']:+.2f} deg, link {s['link']:.1f} deg (margin {s['margin']:+.2f}); head max "
            f"{s['head_max']:.1f} deg, retraction {s['retraction']:.1f} mm at {s['t_retraction']:.0f} ms; "
            f"the head is most flexed relative to the link at {hl[0][k] * 1e3:.0f} ms "
            f"({np.degrees(hl[1][k]):+.2f} deg)"
        )
    robustness(a.seed)
    report("APF weights 1 (the spec's default)", search(a.designs, a.seed, 1.0))
    report("APF weights 1, co-contraction per group (each 0–5 %)", search(a.designs, a.seed, 1.0, per_group=True))
    report("SCM's APF weight 0 (the other groups 1)", search(a.designs, a.seed, 0.0))


if __name__ == "__main__":
    main()
