#!/usr/bin/env python3
"""A stand-in for LS-DYNA, so that this study runs anywhere: it reads the keyword deck named by
``i=`` (the few cards below, ``*PARAMETER`` values and ``&name`` references resolved), integrates a
head-like mass on a neck spring and damper whose base follows a sled pulse, and writes what
LS-DYNA would: ``nodout`` (ASCII, node 1: relative displacement, velocity and absolute
acceleration along x) and, on stdout, the normal or error termination banner.  It is not
LS-DYNA; replace it by the real solver in the study's ``command``.

Cards read (fixed 10-column fields or comma-separated):
  *PARAMETER             R name, value (up to four pairs a line)
  *CONTROL_TERMINATION   endtim (s)
  *CONTROL_TIMESTEP      dt (s; the fixed step of this stand-in)
  *DATABASE_NODOUT       dt (s between outputs)
  *ELEMENT_MASS          eid, nid, mass (kg)
  *MAT_SPRING_ELASTIC    mid, k (N/m)
  *MAT_DAMPER_VISCOUS    mid, dc (N s/m)
  *DEFINE_CURVE          lcid, then (t, a) points: the base acceleration (m/s², piecewise linear)

Equation: m x'' + c x' + k x = -m a(t) for the displacement x of the mass relative to the base,
by explicit central differences as LS-DYNA integrates (velocities at half steps:
v_{n+1/2} = v_{n-1/2} + dt x''_n, x_{n+1} = x_n + dt v_{n+1/2}); absolute acceleration x'' + a.
Units: SI.
"""
import math
import sys


def cards(text):
    """``{keyword: [rows of fields]}`` of a deck (comments and blank lines dropped)."""
    out, key = {}, None
    for line in text.splitlines():
        if line.startswith("$") or not line.strip():
            continue
        if line.startswith("*"):
            key = line.strip().upper()
            out.setdefault(key, [])
            continue
        if key is not None:
            fields = line.split(",") if "," in line else [line[k:k + 10] for k in range(0, len(line), 10)]
            out[key].append([f.strip() for f in fields])
    return out


def parameters(deck):
    """``*PARAMETER`` values by name (R and I types; a field ``R name`` then its value)."""
    values = {}
    for row in deck.get("*PARAMETER", []):
        for name, value in zip(row[0::2], row[1::2]):
            if name:
                values[name.split()[-1].lower()] = float(value)
    return values


def number(field, params):
    """A field's value: a number, or ``&name`` of a parameter."""
    if field.startswith("&"):
        return params[field[1:].lower()]
    return float(field)


def simulate(m, k, c, curve, end, dt, every):
    """Times, relative displacement, velocity and absolute acceleration at the output times."""
    def base(t):
        for (t0, a0), (t1, a1) in zip(curve, curve[1:]):
            if t0 <= t <= t1:
                return a0 + (a1 - a0) * (t - t0) / (t1 - t0)
        return 0.0
    steps, stride = round(end / dt), max(1, round(every / dt))
    x, v_half = 0.0, 0.0                      # displacement at step n, velocity at n - 1/2
    out = []
    for n in range(steps + 1):
        t = n * dt
        acc = -base(t) - (c * v_half + k * x) / m
        if n % stride == 0:
            out.append((t, x, v_half + 0.5 * dt * acc, acc + base(t)))
        v_half += dt * acc
        x += dt * v_half
    return out


def write_nodout(path, rows):
    with open(path, "w") as fh:
        fh.write(" ls-dyna stand-in (fake_dyna.py)\n\n")
        for step, (t, x, v, a) in enumerate(rows, 1):
            fh.write(f" n o d a l   p r i n t   o u t   f o r   t i m e  s t e p{step:8d}"
                     f"                              ( at time {t:.7E} )\n\n")
            fh.write(" nodal point  x-disp     x-vel      x-accl\n")
            fh.write(f"{1:10d}{x:12.4E}{v:12.4E}{a:12.4E}\n\n")


def main(argv):
    names = [a[2:] for a in argv if a.startswith("i=")]
    if not names:
        print("usage: fake_dyna.py i=DECK.k")
        return 1
    try:
        deck = cards(open(names[0]).read())
        params = parameters(deck)
        end = number(deck["*CONTROL_TERMINATION"][0][0], params)
        dt = number(deck["*CONTROL_TIMESTEP"][0][0], params)
        every = number(deck["*DATABASE_NODOUT"][0][0], params)
        m = number(deck["*ELEMENT_MASS"][0][2], params)
        k = number(deck["*MAT_SPRING_ELASTIC"][0][1], params)
        c = number(deck["*MAT_DAMPER_VISCOUS"][0][1], params)
        rows = deck["*DEFINE_CURVE"][1:]
        curve = [(number(r[0], params), number(r[1], params)) for r in rows]
        if m <= 0 or k <= 0 or c < 0 or dt > 2.0 / math.sqrt(k / m):
            raise ValueError(f"unstable or unphysical model (m {m:g}, k {k:g}, c {c:g}, dt {dt:g})")
        write_nodout("nodout", simulate(m, k, c, curve, end, dt, every))
    except (OSError, KeyError, IndexError, ValueError) as exc:
        print(f" *** Error {type(exc).__name__}: {exc}")
        print("\n E r r o r    t e r m i n a t i o n")
        return 0                              # as LS-DYNA: the banner, not the exit status, says it
    print("\n N o r m a l    t e r m i n a t i o n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
