"""Refit the passive joint laws of the head-neck model (``neckopt.headneck.joints.FITTED``) from the
shipped cadaver data and print them in the form of that table, then what the shipped male laws do
beyond the data and what holding the posture against gravity takes.

    python tools/refit_joint_laws.py

A script beside the package (not ``joints``' own ``__main__``) so ``joints`` need not import
``model``, which imports ``joints``.
"""

from __future__ import annotations

import numpy as np

from neckopt.headneck import _kernel
from neckopt.headneck._kernel import deflection_for
from neckopt.headneck.joints import LEVELS, fit, parameters
from neckopt.headneck.model import simulate


def main():
    for lv in LEVELS:
        f = fit(lv, "flexion")
        e = fit(lv, "extension")
        print(
            f'    "{lv}": (0.05, ({f[0]:.6f}, {f[1]:.6f}, {f[2]:.6f}), ({e[0]:.6f}, {e[1]:.6f}, {e[2]:.6f})),'
            f"   # max error {f[3]:.2f}° / {e[3]:.2f}°"
        )
    print("\nthe shipped male laws beyond the data (flexion / extension):")
    male = parameters("male50")
    for i, lv in enumerate(LEVELS):
        cols = []
        for sign, jf in ((-1, _kernel.JLF), (1, _kernel.JLE)):
            d = np.linspace(0.0, 1.5, 15001)
            m = np.array([-sign * _kernel.joint_moment(sign * x, male[i])[0] for x in d])
            cols.append(
                f"{np.interp(np.deg2rad(10.0), d, m):5.1f} N m at 10°, 90 % of {male[i, jf]:4.1f} N m "
                f"at {np.rad2deg(d[np.argmax(m >= 0.9 * male[i, jf])]):4.1f}°"
            )
        print(f"  {lv}: " + " / ".join(cols) + f"; damping {male[i, _kernel.JC]:.3f} N m s/rad")
    for model_name in ("female50", "male50"):  # what holding the posture against gravity takes
        r = simulate({"model": model_name, "duration": 0.002, "controller": {"type": "none"}})[0]
        jp = parameters(model_name)
        pre = [np.rad2deg(deflection_for(r.histories[f"{lv}_moment"][1][0], jp[i])) for i, lv in enumerate(LEVELS)]
        print(
            f"passive {model_name} under gravity, deflection from neutral (deg, + extension): "
            + ", ".join(f"{lv} {d:+.1f}" for lv, d in zip(LEVELS, pre))
        )


if __name__ == "__main__":
    main()
