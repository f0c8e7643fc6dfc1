"""The function a ``python`` evaluator calls: one design's parameters in, its results out.

Replace the body with your model (or call your own code from here).  It returns scalars, and
may return histories as ``{"histories": {name: (t, y)}}`` (two arrays of equal length).  It
runs in the study's process (or in worker processes with ``execution: {workers: processes}``);
a failure is an exception, recorded with its message as a failed run.
"""
LENGTH, LOAD, MODULUS, DENSITY = 1.0, 1000.0, 210e9, 7850.0     # m, N, Pa, kg/m³ (a steel cantilever)


def simulate(params):
    """A rectangular cantilever of width ``b`` and height ``h`` (m) under a tip load: its mass
    (kg) and tip deflection F L³ / (3 E I), I = b h³ / 12 (m; Euler-Bernoulli)."""
    b, h = params["b"], params["h"]
    inertia = b * h ** 3 / 12.0
    return {"scalars": {"mass": DENSITY * LENGTH * b * h,
                        "deflection": LOAD * LENGTH ** 3 / (3.0 * MODULUS * inertia)}}


if __name__ == "__main__":          # python model.py: one call, as the evaluator makes it
    print(simulate({"b": 0.03, "h": 0.05}))
