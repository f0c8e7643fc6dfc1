"""What the parts of the batch kernel cost (#21 item 4): each patch of ``benchmarks/ablations/``
applied to a copy of the package, then the per-design figures of ``headneck_speed.py
--per-design-json`` (0.3 s events, a batch of 64 and 64 designs alone, one thread) for the copy
and for the package as it is, alternated in one run; the best of the rounds is kept.

    python benchmarks/headneck_ablations.py [--rounds N] [NAME ...]

The patches change the model's numbers; they are measurements, not candidates.  They are diffs
of ``src/neckopt/headneck/_kernel.py``: after an edit of the kernel ``git apply`` may refuse one,
and it is made again from the kernel as it then is.

- ``cheap-elementary-functions``: the exponentials of the muscles and the joints, and the
  bodies' cosines and sines, replaced by a few multiplications (what a free vector maths library
  would at best give);
- ``muscle-damping-twice``: the muscles' damping rows of the iteration matrix added a second time
  (with a factor 0, so the numbers stay), the cost of the largest vectorised part;
- ``helpers-inlined``: the small compiled helpers inlined by numba and without Python's division
  checks, so that the muscle loops are vectorised too (LLVM's remarks name them);
- ``no-activation-dynamics``: the per-lane activation filters skipped.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATCHES = ROOT / "benchmarks" / "ablations"
SPEED = ROOT / "benchmarks" / "headneck_speed.py"


def figures(src: Path, cache: Path | None):
    """The per-design figures (s) of the package under ``src``, numba's cache in ``cache`` (None:
    the package's own)."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    out = subprocess.run(
        [sys.executable, str(SPEED), "--per-design-json"], env=env, check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def patched_copy(patch: Path, into: Path) -> Path:
    """A copy of ``src/`` under ``into`` with ``patch`` applied; returns the copy's ``src``."""
    shutil.copytree(ROOT / "src", into / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    subprocess.run(["git", "apply", str(patch)], cwd=into, check=True)
    return into / "src"


def main():
    args = sys.argv[1:]
    rounds = 3
    if "--rounds" in args:
        i = args.index("--rounds")
        rounds = int(args[i + 1])
        del args[i : i + 2]
    names = args or sorted(p.stem for p in PATCHES.glob("*.patch"))
    with tempfile.TemporaryDirectory(prefix="neckopt-ablation-") as tmp:
        variants = {"as it is": (ROOT / "src", None)}
        for name in names:
            where = Path(tmp) / name
            variants[name] = (patched_copy(PATCHES / f"{name}.patch", where), where / "numba-cache")
        for src, cache in variants.values():  # compile each once before timing
            figures(src, cache)
        best: dict = {}
        for _ in range(rounds):
            for label, (src, cache) in variants.items():
                f = figures(src, cache)
                best[label] = f if label not in best else {k: min(v, f[k]) for k, v in best[label].items()}
    print(
        f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; best of {rounds} alternated rounds; "
        "per design, one thread, ms"
    )
    print(
        "| variant | batch of 64 | in the kernel | one alone | in the kernel | 64 × one / batch "
        "| the package's one alone / this batch |"
    )
    print("|---|---|---|---|---|---|---|")
    alone_now = best["as it is"]["alone"]
    for label, f in best.items():
        print(
            f"| {label} | {f['batch'] * 1e3:.2f} | {f['batch_kernel'] * 1e3:.2f} | {f['alone'] * 1e3:.2f} "
            f"| {f['alone_kernel'] * 1e3:.2f} | {f['alone'] / f['batch']:.2f}x | {alone_now / f['batch']:.2f}x |"
        )


if __name__ == "__main__":
    main()
