"""The integrator of the reduced head-neck model: one compiled loop over the designs of a batch.

State: absolute sagittal angles ``phi[0..8]`` (body 0 carries T1: the torso in the sled set-up,
T1 itself when T1's motion is imposed; bodies 1..8 are C7 … C1 and the head) and their rates, in
the sled frame (which accelerates with the sled: its acceleration enters as an inertial force).
With translational joints (``nt = 2 NJ``) the state goes on with each joint's shear and axial
translation ``q[NB + 2j]``, ``q[NB + 2j + 1]`` (m): the upper body's pivot moves by ``s n_j + a t_j``
in the lower body's axes (``t_j`` along its segment, ``n_j`` anterior), so body j's segment
vector becomes ``L_j + s n_j + a t_j`` and the columns of the translations join the Jacobians.
Equations of motion by Kane's method / d'Alembert (the derivation is in ``docs/headneck.md``):

    M(phi) phi'' = Q(phi, phi', t) + c(phi, phi')

with ``M_kl = sum_i m_i J_ik . J_il + I_k delta_kl`` over the CG Jacobians ``J_ik = d p_i / d phi_k``
of the planar chain, ``c`` the centripetal terms and ``Q`` the generalised forces of gravity and
the base acceleration, the joints, the muscles, the seat-back and the head restraint.

Time stepping: semi-implicit (symplectic) Euler, ``w += h a; phi += h w``, with the damping and
(optionally) the joint stiffness taken linearly implicit, ``(M + h D + h² K) a = f - h K w``.  With
no damping and ``implicit_joints`` off it is the plain symplectic Euler, whose energy error is
bounded (check 1 of the spec).  Every design is integrated on its own, so a batch of one gives
the same numbers as a batch of many, bit for bit.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

NB = 9          # bodies: 0 (T1 carrier) + C7 … C1 + head
NJ = 8          # joints C7–T1 … C0–C1
NQ = NB + 2 * NJ   # coordinates with translational joints: the angles, then per joint shear, axial

# joint-law parameter layout (per level): k, then per branch (flexion, extension):
# s, theta_s, d_t (end of the data range), M_f (failure moment, N m), then damping c, then per
# branch the quadratic coefficient b of the large-angle branch (1/rad²)
JK, JSF, JTF, JDF, JLF, JSE, JTE, JDE, JLE, JC, JBF, JBE = range(12)
N_JOINT_PARAMS = 12

# translational-joint parameters (per level): shear stiffness when the upper body is anterior /
# posterior of its rest offset (N/m), shear damping (N s/m), axial stiffness (N/m), axial damping,
# the rest offsets of shear and axial translation that hold the initial posture (m)
TKA, TKP, TCS, TKX, TCX, TS0, TX0 = range(7)
N_TRANSLATION_PARAMS = 7

# raw output layout (per sample)
#   0..8 phi, 9..17 omega, 18..26 alpha, 27 hr_force, 28 apf_angle, 29 apf_u, 30 seat-back moment,
#   31.. act (n_el), then force (n_el), then with translational joints their translations (nt),
#   rates (nt) and accelerations (nt)
RAW_FIXED = 31

#: a joint translating farther than this (m) has run away (a disc is a few mm thick)
RUNAWAY_TRANSLATION = 0.02


# 8-point Gauss–Legendre rule on [0, 1] for the energy of the large-angle branch
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


@njit(cache=True)
def branch_moment_stiffness(d, k, s, ts, dt, mf, b):
    """Magnitude of the passive moment (N m) of one branch at a deflection ``d >= 0`` (rad), and
    its tangent stiffness (N m/rad), each exponential computed once.  Linear + exponential up to
    ``dt`` (the end of the data); beyond, with ``x = d - dt``, a branch that keeps the slope it has
    there and rises to the failure moment ``mf`` without passing it:
    ``M(d_t) + (mf - M(d_t)) tanh(a x + b x²)``, ``a = M'(d_t) / (mf - M(d_t))``."""
    if d <= dt:
        e = math.exp(d / ts)
        return k * d + s * (e - 1.0), k + s / ts * e
    et = math.exp(dt / ts)
    mt = k * dt + s * (et - 1.0)
    kt = k + s / ts * et
    dm = mf - mt
    if dm <= 0.0:
        return mt, 0.0
    x = d - dt
    a = kt / dm
    th = math.tanh(x * (a + b * x))
    return mt + dm * th, dm * (1.0 - th * th) * (a + 2.0 * b * x)


@njit(cache=True)
def branch_energy(d, k, s, ts, dt, mf, b):
    """Work of the branch's moment from 0 to ``d`` (J): closed form up to ``dt``, composite
    Gauss–Legendre beyond (8 points on each 0.02 rad or less; the integrand is smooth)."""
    if d <= dt:
        return 0.5 * k * d * d + s * (ts * (math.exp(d / ts) - 1.0) - d)
    e = 0.5 * k * dt * dt + s * (ts * (math.exp(dt / ts) - 1.0) - dt)
    n = 1 + int((d - dt) / 0.02)
    h = (d - dt) / n
    for j in range(n):
        for i in range(8):
            e += _GL_W[i] * h * branch_moment_stiffness(dt + (j + _GL_X[i]) * h, k, s, ts, dt, mf, b)[0]
    return e


@njit(cache=True)
def joint_moment(d, p):
    """Passive moment on the upper body of a joint (N m, + = extension) at a deflection ``d`` from
    the neutral angle (rad, + = extension), and the tangent stiffness ``-dM/dd`` (N m/rad)."""
    if d >= 0.0:
        mom, kt = branch_moment_stiffness(d, p[JK], p[JSE], p[JTE], p[JDE], p[JLE], p[JBE])
        return -mom, kt
    return branch_moment_stiffness(-d, p[JK], p[JSF], p[JTF], p[JDF], p[JLF], p[JBF])


@njit(cache=True)
def joint_moments(d, p):
    """:func:`joint_moment`'s moment at every deflection of the array ``d`` (N m)."""
    out = np.empty(d.shape[0])
    for i in range(d.shape[0]):
        out[i] = joint_moment(d[i], p)[0]
    return out


@njit(cache=True)
def pin_forces(phi, w, al, base_acc, L, cg, m, body_a, body_b, da, db, force, hr_force, g):
    """Force (N) each joint's pin carries, from the body below on the chain above it, per
    recorded sample, in the lower body's axes: ``shear`` (+ = pushing the upper body anteriorly)
    and ``axial`` (+ = compression).  Newton's second law on the bodies above joint j:
    ``R_j = sum_k m_k (a_k + g z) - F_muscles crossing j - F_head restraint`` (the restraint
    pushes the head along +x).  ``phi, w, al``: (n, NB) angles, rates, accelerations;
    ``base_acc`` (n, 2): the sled frame's acceleration; ``force`` (n, ne) muscle tensions."""
    n = phi.shape[0]
    shear = np.zeros((n, NJ))
    axial = np.zeros((n, NJ))
    px = np.zeros(NB)
    pz = np.zeros(NB)
    R = np.zeros((NJ, 2))
    for t in range(n):
        ax, az = base_acc[t, 0], base_acc[t, 1]
        x, z = 0.0, 0.0
        for j in range(NJ):
            R[j, 0] = 0.0
            R[j, 1] = 0.0
        for k in range(NB):
            c, s = math.cos(phi[t, k]), math.sin(phi[t, k])
            px[k], pz[k] = x, z
            rcx, rcz = _rot(c, s, cg[k, 0], cg[k, 1])
            if k > 0:                                  # CG acceleration (+ g z) times the mass
                fx = m[k] * (ax - al[t, k] * rcz - w[t, k] ** 2 * rcx)
                fz = m[k] * (az + al[t, k] * rcx - w[t, k] ** 2 * rcz + g)
                for j in range(k):                     # on every joint below body k
                    R[j, 0] += fx
                    R[j, 1] += fz
            if k < NB - 1:
                rlx, rlz = _rot(c, s, L[k, 0], L[k, 1])
                ax += -al[t, k] * rlz - w[t, k] ** 2 * rlx
                az += al[t, k] * rlx - w[t, k] ** 2 * rlz
                x += rlx
                z += rlz
        for j in range(NJ):                            # the restraint pushes the head, above every joint
            R[j, 0] -= hr_force[t]
        for e in range(body_a.shape[0]):
            a_, b_ = body_a[e], body_b[e]
            rax, raz = _rot(math.cos(phi[t, a_]), math.sin(phi[t, a_]), da[e, 0], da[e, 1])
            rbx, rbz = _rot(math.cos(phi[t, b_]), math.sin(phi[t, b_]), db[e, 0], db[e, 1])
            ux = px[a_] + rax - px[b_] - rbx
            uz = pz[a_] + raz - pz[b_] - rbz
            f = force[t, e] / math.sqrt(ux * ux + uz * uz)
            for j in range(a_, b_):                    # the joints the element crosses
                R[j, 0] -= f * ux
                R[j, 1] -= f * uz
        for j in range(NJ):
            c, s = math.cos(phi[t, j]), math.sin(phi[t, j])
            lx, lz = _rot(c, s, L[j, 0], L[j, 1])
            ln = math.sqrt(lx * lx + lz * lz)
            lx /= ln
            lz /= ln
            shear[t, j] = R[j, 0] * lz - R[j, 1] * lx
            axial[t, j] = R[j, 0] * lx + R[j, 1] * lz
    return shear, axial


@njit(cache=True)
def joint_energy(d, p):
    if d >= 0.0:
        return branch_energy(d, p[JK], p[JSE], p[JTE], p[JDE], p[JLE], p[JBE])
    return branch_energy(-d, p[JK], p[JSF], p[JTF], p[JDF], p[JLF], p[JBF])


@njit(cache=True)
def force_length(lam):
    """Active force–length, VIVA+ curve 2008001: ``exp(-((lam - 1)/0.25)²)`` (§5.2, V)."""
    x = (lam - 1.0) / 0.25
    return math.exp(-x * x)


@njit(cache=True)
def force_velocity(x):
    """Force–velocity, VIVA+ curve 2008002 (§5.2, V); ``x`` = lengthening rate / vmax (negative =
    shortening).  Returns the factor and its slope."""
    if x < -1.0:
        return 0.0, 0.0
    if x <= 0.0:
        den = 1.0 - x / 0.25
        return (1.0 + x) / den, (1.0 + 1.0 / 0.25) / (den * den)
    return 1.0 + 0.5 * x / (x + 0.1), 0.5 * 0.1 / ((x + 0.1) * (x + 0.1))


@njit(cache=True)
def passive_elastic(lam, cer, ssm):
    """Passive parallel element of ``*MAT_MUSCLE`` (§5.1, V): 0 below lam = 1, else
    ``(exp(CER (lam-1)/SSM) - 1)/(exp(CER) - 1)`` (``(lam-1)/SSM`` when CER = 0)."""
    if lam <= 1.0:
        return 0.0
    if cer == 0.0:
        return (lam - 1.0) / ssm
    return (math.exp(cer * (lam - 1.0) / ssm) - 1.0) / (math.exp(cer) - 1.0)


@njit(cache=True)
def activation_decay(h, tne, tna_a, tna_d):
    """The per-step decay factors ``exp(-h/T)`` of the activation filters (0 for T = 0); they are
    constant over a run, so the integrator computes them once."""
    en = math.exp(-h / tne) if tne > 0.0 else 0.0
    ea_a = math.exp(-h / tna_a) if tna_a > 0.0 else 0.0
    ea_d = math.exp(-h / tna_d) if tna_d > 0.0 else 0.0
    return en, ea_a, ea_d


@njit(cache=True)
def activation_update(u, n, a, h, tne, tna_a, tna_d, en, ea_a, ea_d):
    """:func:`activation_step` with the decay factors of :func:`activation_decay` given."""
    n1 = u + (n - u) * en
    rising = n1 > a                           # rising while N (at the step's end) exceeds A
    tna = tna_a if rising else tna_d
    ea = ea_a if rising else ea_d
    if tne <= 0.0:
        a1 = u + (a - u) * ea
    elif tna <= 0.0:
        a1 = n1
    elif abs(tne - tna) < 1e-12 * tne:
        a1 = u + (a - u) * ea + (n - u) * (h / tne) * ea
    else:
        kk = (n - u) * tne / (tne - tna)
        a1 = u + kk * en + (a - u - kk) * ea
    return n1, a1


@njit(cache=True)
def activation_step(u, n, a, h, tne, tna_a, tna_d):
    """Exact update over ``h`` of the two first-order filters u -> N (TNE) -> A (TNA_a when N > A,
    TNA_d otherwise) for ``u`` constant over the step (§5.4, Winters 1995-type)."""
    en, ea_a, ea_d = activation_decay(h, tne, tna_a, tna_d)
    return activation_update(u, n, a, h, tne, tna_a, tna_d, en, ea_a, ea_d)


@njit(cache=True)
def delayed(buf, n, shift):
    """Value of a signal sampled every step (``buf[0..n]``) ``shift`` steps ago (not necessarily an
    integer), by linear interpolation; the initial value before t = 0 (a true transport delay)."""
    x = n - shift
    if x <= 0.0:
        return buf[0]
    i = int(math.floor(x))
    f = x - i
    if i >= n:
        return buf[n]
    return buf[i] * (1.0 - f) + buf[i + 1] * f


@njit(cache=True)
def _cholesky_solve(A, b, n0, n):
    """Solve A[n0:n, n0:n] x = b[n0:n] in place (A symmetric positive definite); x in b."""
    for j in range(n0, n):
        s = A[j, j]
        for k in range(n0, j):
            s -= A[j, k] * A[j, k]
        if s <= 0.0:
            return False
        A[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(n0, j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / A[j, j]
    for i in range(n0, n):
        s = b[i]
        for k in range(n0, i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(n - 1, n0 - 1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]
    return True


def work_array():
    """The scratch of :func:`assemble`: per body, columns 0–1 cos and sin of its angle, 2–3 its
    rotated segment vector ``R L``, 4–5 its rotated CG offset ``R c``, 6 the mass above it, 7–8
    the centripetal sums, 9–10 its proximal pivot; per translation (rows NB..), columns 0–1 its
    rotated unit vector ``R n`` or ``R t``, on the shear row 2–3 the joint's ``R (s' n + a' t)``;
    column 11 a muscle's length gradient over all coordinates."""
    return np.zeros((NQ, 12))


@njit(cache=True)
def _rot(c, s, v0, v1):
    return c * v0 - s * v1, s * v0 + c * v1


@njit(cache=True)
def assemble(phi, w, act, ab_x, ab_z, g, L, cg, m, I, jp, neutral, sb, body_a, body_b, da, db, l0,
             fmax, dmp_area, vmax, cer, ssm, hr_on, hr, free0, implicit_joints, h,
             A, f, out_force, out_stretch, wk, tp, b):
    """Mass matrix + implicit terms into ``A`` and the right-hand side into ``f`` at one state;
    muscle tensions into ``out_force``, their strain ``lam - 1`` and strain rate (1/s) into
    ``out_stretch``; returns (head-restraint force, seat-back moment).  ``wk`` is the scratch of
    :func:`work_array`; on return it holds the cosines and sines of the angles and the rotated
    segment vectors (see there), which the integrator reuses.  ``tp``: None (pins), or the
    translational joints' parameters of the batch (B, NJ, N_TRANSLATION_PARAMS), of which design
    ``b``'s; their 2 NJ coordinates follow the angles in ``phi`` and ``w``.  numba compiles the
    two cases apart (its dead-branch pruning of ``tp is None``), so the pins pay neither compile
    time nor run time for the translations."""
    nt = 0 if tp is None else 2 * NJ
    cs = wk[:, 0]
    sn = wk[:, 1]
    RL = wk[:, 2:4]                   # R(phi_k) L_k (body k's proximal pivot -> distal joint)
    Rc = wk[:, 4:6]                   # R(phi_i) c_i (proximal pivot -> CG)
    above = wk[:, 6]                  # mass of the bodies above body k
    Ci = wk[:, 7:9]
    S = wk[:, 9:11]                   # prefix sums of RL: position of body k's proximal pivot
    G = wk[:, 11]
    for k in range(NB):
        cs[k] = math.cos(phi[k])
        sn[k] = math.sin(phi[k])
    RL[NB - 1, 0] = 0.0
    RL[NB - 1, 1] = 0.0
    for k in range(NB - 1):
        lx, lz = L[k, 0], L[k, 1]
        if tp is not None:
            ln = math.sqrt(lx * lx + lz * lz)
            tx, tz = lx / ln, lz / ln               # t along the segment, n = (t_z, -t_x) anterior
            p = NB + 2 * k
            wk[p, 0], wk[p, 1] = _rot(cs[k], sn[k], tz, -tx)
            wk[p + 1, 0], wk[p + 1, 1] = _rot(cs[k], sn[k], tx, tz)
            lx += phi[p] * tz + phi[p + 1] * tx
            lz += -phi[p] * tx + phi[p + 1] * tz
        RL[k, 0], RL[k, 1] = _rot(cs[k], sn[k], lx, lz)
    for i in range(NB):
        Rc[i, 0], Rc[i, 1] = _rot(cs[i], sn[i], cg[i, 0], cg[i, 1])
    above[NB - 1] = 0.0
    for k in range(NB - 2, -1, -1):
        above[k] = above[k + 1] + m[k + 1]
    # mass matrix: J_ik = perp(RL_k) for i > k, perp(Rc_k) for i = k (perp keeps dot products)
    for k in range(NB):
        A[k, k] = above[k] * (RL[k, 0] ** 2 + RL[k, 1] ** 2) + m[k] * (Rc[k, 0] ** 2 + Rc[k, 1] ** 2) + I[k]
        for l in range(k + 1, NB):
            vx = above[l] * RL[l, 0] + m[l] * Rc[l, 0]
            vz = above[l] * RL[l, 1] + m[l] * Rc[l, 1]
            A[k, l] = RL[k, 0] * vx + RL[k, 1] * vz
            A[l, k] = A[k, l]
    # translation of joint j (column V, moving the bodies above j) against angle k (columns
    # perp(RL_k), perp(Rc_k)) and against the translation of joint j2 >= j: the masses moved by both
    if tp is not None:
        for p in range(NB, NB + nt):
            j = (p - NB) // 2
            vx, vz = wk[p, 0], wk[p, 1]
            for k in range(NB):
                if k > j:
                    val = above[k] * (vz * RL[k, 0] - vx * RL[k, 1]) + m[k] * (vz * Rc[k, 0] - vx * Rc[k, 1])
                else:
                    val = above[j] * (vz * RL[k, 0] - vx * RL[k, 1])
                A[p, k] = val
                A[k, p] = val
            for p2 in range(p, NB + nt):
                val = above[(p2 - NB) // 2] * (vx * wk[p2, 0] + vz * wk[p2, 1])
                A[p, p2] = val
                A[p2, p] = val
    # centripetal terms: C_i = sum_{j<i} RL_j w_j² + Rc_i w_i²; f_k += m_k perp(Rc_k).C_k + perp(RL_k).sum_{i>k} m_i C_i
    Cx = 0.0
    Cz = 0.0
    for i in range(NB):
        Ci[i, 0] = Cx + Rc[i, 0] * w[i] ** 2
        Ci[i, 1] = Cz + Rc[i, 1] * w[i] ** 2
        if i < NB - 1:
            Cx += RL[i, 0] * w[i] ** 2
            Cz += RL[i, 1] * w[i] ** 2
            if tp is not None:                      # Coriolis: -2 w perp(R (s' n + a' t))
                p = NB + 2 * i
                dvx = w[p] * wk[p, 0] + w[p + 1] * wk[p + 1, 0]
                dvz = w[p] * wk[p, 1] + w[p + 1] * wk[p + 1, 1]
                wk[p, 2] = dvx
                wk[p, 3] = dvz
                Cx += 2.0 * w[i] * dvz
                Cz -= 2.0 * w[i] * dvx
    Sx = 0.0
    Sz = 0.0
    gx = -ab_x
    gz = -g - ab_z
    for k in range(NB - 1, -1, -1):
        # perp(v) = (-v_z, v_x)
        f[k] = m[k] * (-Rc[k, 1] * Ci[k, 0] + Rc[k, 0] * Ci[k, 1]) + (-RL[k, 1] * Sx + RL[k, 0] * Sz)
        # gravity and the sled's inertial force: sum_{i>=k} m_i J_ik . (g - a_base)
        f[k] += (m[k] * -Rc[k, 1] + above[k] * -RL[k, 1]) * gx + (m[k] * Rc[k, 0] + above[k] * RL[k, 0]) * gz
        if tp is not None and k < NB - 1:           # joint k's translations: V . sum_{i>k} m_i (C_i + g - a)
            for p in range(NB + 2 * k, NB + 2 * k + 2):
                f[p] = wk[p, 0] * Sx + wk[p, 1] * Sz + above[k] * (wk[p, 0] * gx + wk[p, 1] * gz)
        Sx += m[k] * Ci[k, 0]
        Sz += m[k] * Ci[k, 1]
    # joints: moment M on body i, -M on body i - 1; damping and stiffness implicit
    for j in range(NJ):
        i = j + 1
        d = phi[i] - phi[i - 1] - neutral[j]
        mom, kt = joint_moment(d, jp[j])
        wr = w[i] - w[i - 1]
        c = jp[j, JC]
        mom -= c * wr
        f[i] += mom
        f[i - 1] -= mom
        kk = h * c + (h * h * kt if implicit_joints else 0.0)
        A[i, i] += kk
        A[i - 1, i - 1] += kk
        A[i, i - 1] -= kk
        A[i - 1, i] -= kk
        if implicit_joints:
            f[i] -= h * kt * wr
            f[i - 1] += h * kt * wr
    # translational joints: linear springs (shear stiffer anteriorly) and dampers about the rest
    # offsets, implicit like the rotations
    if tp is not None:
        for p in range(NB, NB + nt):
            j = (p - NB) // 2
            if (p - NB) % 2 == 0:                   # shear, then axial
                d = phi[p] - tp[b, j, TS0]
                kk = tp[b, j, TKA] if d > 0.0 else tp[b, j, TKP]
                c = tp[b, j, TCS]
            else:
                d = phi[p] - tp[b, j, TX0]
                kk = tp[b, j, TKX]
                c = tp[b, j, TCX]
            f[p] -= kk * d + c * w[p]
            A[p, p] += h * c + (h * h * kk if implicit_joints else 0.0)
            if implicit_joints:
                f[p] -= h * kk * w[p]
    # seat-back: unilateral rotational spring-damper on the torso, preloaded by sb[2]; damping
    # sb[1] while the torso presses in, sb[3] while it comes back (the foam's hysteresis)
    msb = 0.0
    if free0:
        csb = sb[1] if w[0] > 0.0 else sb[3]
        push = sb[0] * (phi[0] + sb[2]) + csb * w[0]
        if phi[0] + sb[2] > 0.0 and push > 0.0:
            msb = -push
            f[0] += msb
            A[0, 0] += h * csb + (h * h * sb[0] if implicit_joints else 0.0)
            if implicit_joints:
                f[0] -= h * sb[0] * w[0]
    # muscles: G_k = dl/dphi_k, tension F pulls: f_k -= F G_k; damping and f_V slope implicit
    S[0, 0] = 0.0
    S[0, 1] = 0.0
    for k in range(1, NB):
        S[k, 0] = S[k - 1, 0] + RL[k - 1, 0]
        S[k, 1] = S[k - 1, 1] + RL[k - 1, 1]
    for e in range(body_a.shape[0]):
        a_ = body_a[e]
        b_ = body_b[e]
        rax, raz = _rot(cs[a_], sn[a_], da[e, 0], da[e, 1])
        rbx, rbz = _rot(cs[b_], sn[b_], db[e, 0], db[e, 1])
        dx = S[b_, 0] + rbx - S[a_, 0] - rax
        dz = S[b_, 1] + rbz - S[a_, 1] - raz
        ln = math.sqrt(dx * dx + dz * dz)
        ex = dx / ln
        ez = dz / ln
        for k in range(NB):
            G[k] = 0.0
        # k = a: RL_a - R d_a ; a < k < b: RL_k ; k = b: R d_b   (dot with e of the perp vector)
        vx = RL[a_, 0] - rax
        vz = RL[a_, 1] - raz
        G[a_] = ex * -vz + ez * vx
        for k in range(a_ + 1, b_):
            G[k] = ex * -RL[k, 1] + ez * RL[k, 0]
        G[b_] = ex * -rbz + ez * rbx
        ldot = 0.0
        for k in range(a_, b_ + 1):
            ldot += G[k] * w[k]
        p0, p1 = NB + 2 * a_, NB + 2 * b_          # the translations of the joints it crosses
        if tp is not None:
            for p in range(p0, p1):
                G[p] = ex * wk[p, 0] + ez * wk[p, 1]
                ldot += G[p] * w[p]
        lam = ln / l0[e]
        rate = ldot / l0[e]                         # strain rate, 1/s
        fv, dfv = force_velocity(rate / vmax)        # *MAT_MUSCLE: f_V of the strain rate over vmax
        fl = force_length(lam)
        fa = fmax[e] * act[e] * fl * fv
        fp = fmax[e] * passive_elastic(lam, cer, ssm)
        fd = dmp_area[e] * lam * rate                # LS-DYNA's DMP * lam * strain rate
        tension = fa + fp + fd
        out_force[e] = tension
        out_stretch[e, 0] = lam - 1.0
        out_stretch[e, 1] = rate
        # d tension / d ldot
        cdamp = dmp_area[e] * lam / l0[e] + fmax[e] * act[e] * fl * dfv / (vmax * l0[e])
        for k in range(a_, b_ + 1):
            f[k] -= tension * G[k]
            for l in range(a_, b_ + 1):
                A[k, l] += h * cdamp * G[k] * G[l]
        if tp is not None:
            for p in range(p0, p1):
                f[p] -= tension * G[p]
                for k in range(a_, b_ + 1):
                    v = h * cdamp * G[p] * G[k]
                    A[p, k] += v
                    A[k, p] += v
                for p2 in range(p0, p1):
                    A[p, p2] += h * cdamp * G[p] * G[p2]
    # head restraint: a plane x = hr[0] in the sled frame, point hr[3:5] on the head (from its
    # proximal pivot, C0–C1), unilateral penalty hr[1] N/m, damping hr[2] N s/m
    fhr = 0.0
    if hr_on:
        k8 = NB - 1
        rx, rz = _rot(cs[k8], sn[k8], hr[3], hr[4])
        px = S[k8, 0] + rx
        pen = hr[0] - px
        if pen > 0.0:
            # J_k,x of the point: -RL_k,z for k < 8, -r_z for k = 8
            vxp = 0.0
            for k in range(k8):
                vxp += -RL[k, 1] * w[k]
            vxp += -rz * w[k8]
            if tp is not None:
                for p in range(NB, NB + nt, 2):
                    vxp += wk[p, 2]
            fhr = hr[1] * pen - hr[2] * vxp
            if fhr < 0.0:
                fhr = 0.0
            for k in range(k8):
                f[k] += fhr * -RL[k, 1]
            f[k8] += fhr * -rz
            if tp is not None:
                for p in range(NB, NB + nt):
                    f[p] += fhr * wk[p, 0]
    return fhr, msb


@njit(cache=True, nogil=True)
def integrate(L, cg, m, I, jp, neutral, sb, body_a, body_b, da, db, l0, fmax, dmp_area, vmax,
              cer, ssm, cc, apf_w, apf_on, mlf_on, ctrl, actp, g, hr_on, hr,
              ab_x, ab_z, phi0_t, w0_t, al0_t, apf_pts, free0, implicit_joints, h, nsteps, every,
              phi_init, raw, status, tp, b0, b1):
    """Integrate the designs ``b0 <= b < b1`` of the batch; ``raw[b, sample, :]`` gets the
    recorded state and ``status[b] = (code, time)`` with code 0 ok, 1 not finite, 2 runaway
    angle, 3 singular, 4 runaway translation.  ``tp``: None (pins), or per design the
    translational joints' parameters (B, NJ, N_TRANSLATION_PARAMS), whose 2 NJ coordinates start
    at 0 with the springs at their rest offsets.  Serial and without the GIL: the caller runs
    slices of a batch on threads (a serial kernel compiles in about half the time of a ``prange``
    one)."""
    ne = body_a.shape[0]
    nt = 0 if tp is None else 2 * NJ
    nq = NB + nt
    for b in range(b0, b1):
        phi = np.zeros(nq)
        for k in range(NB):                 # (a loop: a slice assignment compiles numba's string helpers)
            phi[k] = phi_init[b, k]
        w = np.zeros(nq)
        phi[0] = phi0_t[b, 0]
        w[0] = w0_t[b, 0]
        act = cc[b].copy()
        neu = cc[b].copy()
        force = np.zeros(ne)
        stretch = np.zeros((ne, 2))
        A = np.zeros((nq, nq))
        f = np.zeros(nq)
        wk = np.zeros((NQ, 12))           # work_array(), allocated here once per design
        en, ea_a, ea_d = activation_decay(h, actp[b, 0], actp[b, 1], actp[b, 2])
        kp, kd, delay, kpm, kdm = ctrl[b, 0], ctrl[b, 1], ctrl[b, 2], ctrl[b, 3], ctrl[b, 4]
        shift = delay / h
        use_apf = False
        use_mlf = False
        for e in range(ne):
            if apf_on[b, e]:
                use_apf = True
            if mlf_on[b, e]:
                use_mlf = True
        nbuf = nsteps + 1
        ang_buf = np.zeros(nbuf if use_apf else 1)
        angr_buf = np.zeros(nbuf if use_apf else 1)
        len_buf = np.zeros((ne, nbuf) if use_mlf else (ne, 1))
        lenr_buf = np.zeros((ne, nbuf) if use_mlf else (ne, 1))
        ang_ref = 0.0
        code = 0
        tfail = 0.0
        for n in range(nsteps + 1):
            for i in range(nq):
                for j in range(nq):
                    A[i, j] = 0.0
            fhr, msb = assemble(phi, w, act, ab_x[b, n], ab_z[b, n], g[b], L[b], cg[b], m[b], I[b],
                                jp[b], neutral[b], sb[b], body_a, body_b, da[b], db[b], l0[b],
                                fmax[b], dmp_area[b], vmax[b], cer[b], ssm[b], hr_on, hr[b], free0,
                                implicit_joints, h, A, f, force, stretch, wk, tp, b)
            if free0:
                ok = _cholesky_solve(A, f, 0, nq)
            else:
                a0 = al0_t[b, n]
                for k in range(1, nq):
                    f[k] -= A[k, 0] * a0
                ok = _cholesky_solve(A, f, 1, nq)
                f[0] = a0
            if not ok:
                code = 3
                tfail = n * h
                break
            # controller signals at this step (angle of T1 centre -> head CG in the sled frame,
            # + = extension; per-element relative lengthening)
            if use_apf or use_mlf:
                # the cosines, sines and rotated vectors of this state, from assemble's scratch
                c0 = wk[0, 0]
                s0 = wk[0, 1]
                # position of the head CG and T1 centre relative to body 0's pivot, and rates
                hx = 0.0
                hz = 0.0
                hvx = 0.0
                hvz = 0.0
                for k in range(NB - 1):
                    rx = wk[k, 2]
                    rz = wk[k, 3]
                    hx += rx
                    hz += rz
                    hvx += -rz * w[k]
                    hvz += rx * w[k]
                rx = wk[NB - 1, 4]
                rz = wk[NB - 1, 5]
                hx += rx
                hz += rz
                hvx += -rz * w[NB - 1]
                hvz += rx * w[NB - 1]
                for p in range(NB, nq, 2):          # the joints' translation rates
                    hvx += wk[p, 2]
                    hvz += wk[p, 3]
                tx, tz = _rot(c0, s0, apf_pts[b, 0], apf_pts[b, 1])
                dx = hx - tx
                dz = hz - tz
                dvx = hvx + tz * w[0]
                dvz = hvz - tx * w[0]
                ang = math.atan2(-dx, dz)
                angr = (-dvx * dz + dx * dvz) / (dx * dx + dz * dz)
                if n == 0:
                    ang_ref = ang
                if use_apf:
                    ang_buf[n] = ang - ang_ref
                    angr_buf[n] = angr
            u_apf = 0.0
            if use_apf:
                u_apf = kp * delayed(ang_buf, n, shift) + kd * delayed(angr_buf, n, shift)
            if use_mlf:
                for e in range(ne):
                    len_buf[e, n] = stretch[e, 0]
                    lenr_buf[e, n] = stretch[e, 1]
            if n % every == 0:
                s = n // every
                for k in range(NB):
                    raw[b, s, k] = phi[k]
                    raw[b, s, 9 + k] = w[k]
                    raw[b, s, 18 + k] = f[k]
                raw[b, s, 27] = fhr
                raw[b, s, 28] = ang_buf[n] if use_apf else 0.0
                raw[b, s, 29] = u_apf
                raw[b, s, 30] = msb
                for e in range(ne):
                    raw[b, s, RAW_FIXED + e] = act[e]
                    raw[b, s, RAW_FIXED + ne + e] = force[e]
                for c in range(nt):
                    raw[b, s, RAW_FIXED + 2 * ne + c] = phi[NB + c]
                    raw[b, s, RAW_FIXED + 2 * ne + nt + c] = w[NB + c]
                    raw[b, s, RAW_FIXED + 2 * ne + 2 * nt + c] = f[NB + c]
            if n == nsteps:
                break
            # excitations -> activation (exact filter update over the step)
            for e in range(ne):
                uc = 0.0
                if apf_on[b, e]:
                    ua = apf_w[b, e] * u_apf
                    if ua > uc:
                        uc = ua
                if mlf_on[b, e]:
                    um = kpm * delayed(len_buf[e], n, shift) + kdm * delayed(lenr_buf[e], n, shift)
                    if um > uc:
                        uc = um
                u = cc[b, e] + uc
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                neu[e], act[e] = activation_update(u, neu[e], act[e], h, actp[b, 0], actp[b, 1], actp[b, 2],
                                                   en, ea_a, ea_d)
            # symplectic Euler
            for k in range(nq):
                w[k] += h * f[k]
                phi[k] += h * w[k]
            if not free0:
                phi[0] = phi0_t[b, n + 1]
                w[0] = w0_t[b, n + 1]
            bad = False
            for k in range(NB):
                if not (math.isfinite(phi[k]) and math.isfinite(w[k])):
                    code = 1
                    bad = True
                elif k > 0 and abs(phi[k] - phi[k - 1]) > 1.5:
                    code = 2
                    bad = True
            for k in range(NB, nq):
                if not math.isfinite(phi[k]) or not math.isfinite(w[k]):
                    code = 1
                    bad = True
                elif abs(phi[k]) > RUNAWAY_TRANSLATION:
                    code = 4
                    bad = True
            if bad:
                tfail = (n + 1) * h
                break
        status[b, 0] = code
        status[b, 1] = tfail
