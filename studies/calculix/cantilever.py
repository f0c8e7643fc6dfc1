"""Writes the CalculiX input decks of the shipped cantilever studies (C3D8I bricks, steel, root
clamped, tip load).  ``python cantilever.py dynamic`` writes the template ``beam_dynamic.inp``
(E and the mass-proportional damping alpha as <<placeholders>>); ``python cantilever.py static
H B [E LOAD]`` writes ``beam_static.inp`` for a cross-section H x B (mm), Young's modulus E (MPa,
default 210000) and tip load LOAD (N, default 100), and prints the beam's mass (kg) —
the pre-processor of the design study.  Units: mm, N, t, s, MPa."""
import sys

LENGTH = 100.0
RHO = 7.85e-9                     # t/mm³


def mesh(length, width, height, nx=10, ny=2, nz=2):
    idx, nodes = {}, []
    k = 1
    for i in range(nx + 1):
        for j in range(ny + 1):
            for m in range(nz + 1):
                idx[i, j, m] = k
                nodes.append((k, length * i / nx, width * j / ny, height * m / nz))
                k += 1
    els = []
    for i in range(nx):
        for j in range(ny):
            for m in range(nz):
                els.append([idx[i, j, m], idx[i + 1, j, m], idx[i + 1, j + 1, m], idx[i, j + 1, m],
                            idx[i, j, m + 1], idx[i + 1, j, m + 1], idx[i + 1, j + 1, m + 1], idx[i, j + 1, m + 1]])
    lines = ["*NODE, NSET=NALL"] + [f"{k}, {x:.6g}, {y:.6g}, {z:.6g}" for k, x, y, z in nodes]
    lines += ["*ELEMENT, TYPE=C3D8I, ELSET=EALL"] + [f"{e + 1}, " + ", ".join(map(str, n)) for e, n in enumerate(els)]
    lines += ["*NSET, NSET=FIX"] + [str(idx[0, j, m]) for j in range(ny + 1) for m in range(nz + 1)]
    lines += ["*NSET, NSET=TIP"] + [str(idx[nx, j, m]) for j in range(ny + 1) for m in range(nz + 1)]
    lines += ["*NSET, NSET=TIPNODE", str(idx[nx, ny // 2, nz // 2])]
    return "\n".join(lines) + "\n", (ny + 1) * (nz + 1)


def dynamic():
    text, n_tip = mesh(LENGTH, 10.0, 10.0)
    text += ("*MATERIAL, NAME=STEEL\n*ELASTIC\n<<E:.8g>>, 0.3\n*DENSITY\n7.85e-9\n*DAMPING, ALPHA=<<alpha:.8g>>\n"
             "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n*BOUNDARY\nFIX, 1, 3\n"
             "*AMPLITUDE, NAME=RAMP\n0., 0., 0.0005, 1., 1., 1.\n"
             "*TIME POINTS, NAME=TP, GENERATE\n0., 0.005, 0.0001\n"
             "*STEP, INC=1000\n*DYNAMIC\n1.e-5, 0.005, , 1.e-4\n"
             f"*CLOAD, AMPLITUDE=RAMP\nTIP, 2, {-100.0 / n_tip:.8g}\n"
             "*NODE PRINT, NSET=TIPNODE, TIME POINTS=TP\nU\n*END STEP\n")
    with open("beam_dynamic.inp", "w") as f:
        f.write(text)


def static(height, width, modulus=210000.0, load=100.0):
    text, n_tip = mesh(LENGTH, width, height)
    text += (f"*MATERIAL, NAME=STEEL\n*ELASTIC\n{modulus:.10g}, 0.3\n*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n"
             "*BOUNDARY\nFIX, 1, 3\n*STEP\n*STATIC\n"
             f"*CLOAD\nTIP, 2, {-load / n_tip:.8g}\n*NODE PRINT, NSET=TIPNODE\nU\n*END STEP\n")
    with open("beam_static.inp", "w") as f:
        f.write(text)
    print(f"mass {RHO * LENGTH * width * height * 1000.0:.10g}")    # kg


if __name__ == "__main__":
    if sys.argv[1] == "dynamic":
        dynamic()
    else:
        static(*map(float, sys.argv[2:6]))
