"""Writes target.csv: the tip displacement history of beam_dynamic.inp at the known values
E = 200 000 MPa, alpha = 800 1/s, computed with ccx (no noise).  Run from this folder:
``python make_target.py``."""
import re
import subprocess
import tempfile
from pathlib import Path

TRUTH = {"E": 200000.0, "alpha": 800.0}

here = Path(__file__).resolve().parent
text = (here / "beam_dynamic.inp").read_text()
for k, v in TRUTH.items():
    text = re.sub(rf"<<{k}:[^>]*>>", f"{v:.8g}", text)
with tempfile.TemporaryDirectory() as d:
    (Path(d) / "beam.inp").write_text(text)
    subprocess.run(["ccx", "-i", "beam"], cwd=d, check=True, capture_output=True, env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    lines = (Path(d) / "beam.dat").read_text().splitlines()
rows = []
for i, line in enumerate(lines):
    m = re.search(r"displacements .* time\s+(\S+)", line)
    if m:
        rows.append((float(m.group(1)), float(lines[i + 2].split()[2])))
with open(here / "target.csv", "w") as f:
    f.write("time,tip_uy\n" + "".join(f"{t:.6g},{u:.8g}\n" for t, u in rows))
print(f"{len(rows)} rows written to target.csv")
