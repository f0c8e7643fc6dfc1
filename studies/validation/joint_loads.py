"""What the joints carry beyond the cases the model was fitted to (docs/validation.md).

1. The sled pulses at 5.8 and 10 km/h (Sato 2014's two severities, female50 and male50, passive
   and the `apf_pde` preset): peak head extension relative to T1, the largest joint spring moment
   as a fraction of its failure moment, the peak C7–T1 moment, the largest pin shear force.
2. The PMHS case (Stemper 2004, 1.8 m/s): how much shear translation the rotation-only chain
   leaves out.  Each joint's pin carries a shear force; a spring of stiffness k would yield
   force / k.  With Moroney et al. 1988's lower-cervical shear stiffnesses (anterior 62 N/mm,
   posterior 50 N/mm; RECALLED, L) the sum over the eight levels estimates the retraction a
   shear-compliant chain would add (to first order: the forces are those of the rigid chain).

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


if __name__ == "__main__":
    severities()
    shear_in_the_pmhs_case()
