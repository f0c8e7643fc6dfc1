"""What the joints carry beyond the cases the model was fitted to (docs/validation.md).

1. The sled pulses at 5.8 and 10 km/h (Sato 2014's two severities, female50 and male50, passive
   and the `apf_pde` preset): peak head extension relative to T1, the largest joint spring moment
   as a fraction of its failure moment, the peak C7–T1 moment, the largest pin shear force.
2. The PMHS case (Stemper 2004, 1.8 m/s): how much shear translation the rotation-only chain
   leaves out.  Each joint's pin carries a shear force; a spring of stiffness k would yield
   force / k.  With Moroney et al. 1988's lower-cervical shear stiffnesses (anterior 62 N/mm,
   posterior 50 N/mm; RECALLED, L) the sum over the eight levels estimates the retraction a
   shear-compliant chain would add (to first order: the forces are those of the rigid chain).
   Then the model itself with translational joints (``joints.translation``: shear and axial
   springs at every level, 16 more coordinates), at three damping times, against the pins: the
   retraction and the validation scores of ``neckopt validate``.

    python studies/validation/joint_loads.py
"""
import math

import numpy as np

from neckopt.headneck import joints, validation
from neckopt.headneck.model import simulate

SHEAR_STIFFNESS = {"anterior": 62e3, "posterior": 50e3}     # N/m, Moroney 1988 (L)


def severities():
    print("pulse     model     controller  head ext. rel. T1  moment/failure  C7-T1 peak moment  pin shear max  axial max")
    for kmh, peak in ((5.8, 42.0), (10.0, 37.0)):
        for model_name in ("female50", "male50"):
            for name, extra in (("passive", {}), ("apf_pde", {"preset": "apf_pde"})):
                r = simulate({"model": model_name, "pulse": {"type": "sled", "delta_v": kmh / 3.6, "peak": peak},
                              "duration": 0.3, **extra})[0]
                if not r.ok:
                    print(f"{kmh:4.1f} km/h  {model_name:8s}  {name:10s}  failed: {r.message}")
                    continue
                sc, c7 = r.scalars, np.abs(r.histories["c7t1_moment"][1]).max()
                axial = max(r.histories[f"{lv}_axial_force"][1].max() for lv in joints.LEVELS)
                print(f"{kmh:4.1f} km/h  {model_name:8s}  {name:10s}  {math.degrees(sc['head_rot_max']):8.1f} deg"
                      f"       {sc['joint_moment_failure_ratio']:8.2f}        {c7:8.1f} N m"
                      f"       {sc['joint_shear_force_max']:6.0f} N      {axial:6.0f} N")


def shear_in_the_pmhs_case():
    r = simulate(validation.settings())[0]
    h = r.histories
    t = h["c6c7_shear_force"][0]
    add = np.zeros_like(t)
    for lv in joints.LEVELS:
        f = h[f"{lv}_shear_force"][1]
        # the lower body pushes the upper one forward (f > 0): the upper one lags, posteriorly
        add -= np.where(f > 0, f / SHEAR_STIFFNESS["posterior"], f / SHEAR_STIFFNESS["anterior"])
    add -= add[0]
    x, y = validation.corridors()["HT1_retraction"]
    lo, hi = validation.band(x, y, t * 1000.0)
    print("\nStemper 2004, male50 passive: pin shear force max per level (N):",
          ", ".join(f"{lv.upper()} {np.abs(h[f'{lv}_shear_force'][1]).max():.0f}" for lv in joints.LEVELS))
    print("pin axial force max (N, compression):",
          ", ".join(f"{lv.upper()} {h[f'{lv}_axial_force'][1].max():.0f}" for lv in joints.LEVELS))
    print("time   retraction (rotation-only)   shear springs would add   corridor")
    for ms in (20, 40, 60, 80, 100, 120):
        i = int(np.argmin(np.abs(t * 1000.0 - ms)))
        print(f"{ms:3d} ms   {1000 * h['head_cg_x_rel_t1'][1][i]:8.1f} mm              {1000 * add[i]:8.1f} mm"
              f"           {lo[i]:6.1f} to {hi[i]:6.1f} mm")


DISC_VARIANTS = {"pins": {}, **{f"discs, damping {tau:g} s": {"translation": {"enabled": True, "damping_time": tau}}
                                for tau in (0.1, 0.01, 0.001)}}


def discs_in_the_pmhs_case():
    runs = {name: simulate(validation.settings(joints=j))[0] for name, j in DISC_VARIANTS.items()}
    t = runs["pins"].histories["head_cg_x_rel_t1"][0]
    print("\nthe model with translational joints (Moroney 1988's stiffnesses, L) against its pins:")
    print("time   " + "   ".join(f"{name:>22s}" for name in runs) + "   (retraction, mm)")
    for ms in (20, 40, 60, 80, 100, 120):
        i = int(np.argmin(np.abs(t * 1000.0 - ms)))
        print(f"{ms:3d} ms " + "   ".join(f"{1000 * r.histories['head_cg_x_rel_t1'][1][i]:22.1f}"
                                          for r in runs.values()))
    print("largest shear / axial translation of any level (mm): " + ", ".join(
        f"{name} {1000 * max(np.abs(r.histories[f'{lv}_shear'][1]).max() for lv in joints.LEVELS):.2f} / "
        f"{1000 * max(np.abs(r.histories[f'{lv}_axial'][1]).max() for lv in joints.LEVELS):.3f}"
        for name, r in runs.items() if name != "pins"))
    soft, i = runs["discs, damping 0.001 s"].histories, int(np.argmin(np.abs(t * 1000.0 - 80)))
    pins = runs["pins"].histories
    print("at 80 ms, damping 0.001 s, per level: shear (mm) / extension minus the pins' (deg): " + ", ".join(
        f"{lv.upper()} {1000 * soft[f'{lv}_shear'][1][i]:.2f} / {math.degrees(soft[lv][1][i] - pins[lv][1][i]):.2f}"
        for lv in joints.LEVELS) + "; head extension rel. T1 minus the pins' "
          f"{math.degrees(soft['head_rot_rel_t1'][1][i] - pins['head_rot_rel_t1'][1][i]):.2f} deg")
    print("inside the corridor 0-140 ms / CORA (neckopt validate's measures):")
    for name, r in runs.items():
        ev = validation.evaluate(r.histories)
        print(f"  {name:22s} " + "  ".join(f"{k} {v['inside']:.2f}/{v['cora']:.2f}" for k, v in ev.items()))


def discs_in_the_active_model():
    print("\nthe apf_pde preset (calibrated with pins), female50, 5.8 km/h:")
    for name in ("pins", "discs, damping 0.1 s"):
        sc = simulate({"preset": "apf_pde", "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0}, "duration": 0.3,
                       "joints": DISC_VARIANTS[name]})[0].scalars
        print(f"  {name:22s} S-shape margin {math.degrees(sc['s_shape_margin']):.2f} deg, head extension rel. T1 "
              f"{math.degrees(sc['head_rot_max']):.1f} deg, retraction {1000 * sc['retraction_max']:.1f} mm, "
              f"NIC {sc['nic_max']:.2f} m2/s2")


if __name__ == "__main__":
    severities()
    shear_in_the_pmhs_case()
    discs_in_the_pmhs_case()
    discs_in_the_active_model()
