"""The integrator of the reduced head-neck model: the designs of a batch advance together.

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
bounded (check 1 of the spec).

Batches: up to :data:`CHUNK` designs are the lanes of one state, every array with the design axis
last, so the loops over lanes compile to SIMD (:func:`assemble_lanes`, :func:`integrate_chunk`).
Each lane sees one design's operations in the order a design alone sees them, and a design alone
runs the same code compiled for one lane (``wide`` None), so a batch gives each design its
numbers alone, bit for bit.  numba leaves calls to libm (``exp``, ``sin``, ``cos``) scalar inside
the vector loops: PyPI's llvmlite has no vector maths library.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

NB = 9  # bodies: 0 (T1 carrier) + C7 … C1 + head
NJ = 8  # joints C7–T1 … C0–C1
NQ = NB + 2 * NJ  # coordinates with translational joints: the angles, then per joint shear, axial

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

# raw output layout (per sample): the angles of bodies 0..8 from RAW_PHI, their rates from
# RAW_OMEGA and accelerations from RAW_ALPHA, then four scalars; from RAW_FIXED the activation of
# each muscle element (n_el), then its force (n_el), then with translational joints their
# translations (nt), rates (nt) and accelerations (nt)
RAW_PHI, RAW_OMEGA, RAW_ALPHA = 0, NB, 2 * NB
RAW_HR_FORCE = 3 * NB  # the head restraint's force on the head (N)
RAW_APF_ANGLE = RAW_HR_FORCE + 1  # the APF controller's angle error, undelayed (rad)
RAW_APF_U = RAW_HR_FORCE + 2  # its excitation, from the delayed error
RAW_SEATBACK_MOMENT = RAW_HR_FORCE + 3  # the seat back's moment on the torso (N m)
RAW_FIXED = RAW_HR_FORCE + 4

# a design's end (status[b, 0]): ran to the end, or why it stopped
STATUS_OK, STATUS_NOT_FINITE, STATUS_RUNAWAY_ANGLE, STATUS_SINGULAR, STATUS_RUNAWAY_TRANSLATION = range(5)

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
def deflection_for(moment, p):
    """Deflection d (rad) with ``joint_moment(d, p) = moment`` (N m), by bisection on [-1.5, 1.5]
    (the law is strictly decreasing in d) to an interval under 1e-15 rad."""
    lo, hi = -1.5, 1.5
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if joint_moment(mid, p)[0] > moment:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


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
    cs = np.zeros(NB)
    sn = np.zeros(NB)
    R = np.zeros((NJ, 2))
    for t in range(n):
        ax, az = base_acc[t, 0], base_acc[t, 1]
        x, z = 0.0, 0.0
        for j in range(NJ):
            R[j, 0] = 0.0
            R[j, 1] = 0.0
        for k in range(NB):  # each body's cosine and sine once a sample
            cs[k], sn[k] = math.cos(phi[t, k]), math.sin(phi[t, k])
        for k in range(NB):
            c, s = cs[k], sn[k]
            px[k], pz[k] = x, z
            rcx, rcz = _rot(c, s, cg[k, 0], cg[k, 1])
            if k > 0:  # CG acceleration (+ g z) times the mass
                fx = m[k] * (ax - al[t, k] * rcz - w[t, k] ** 2 * rcx)
                fz = m[k] * (az + al[t, k] * rcx - w[t, k] ** 2 * rcz + g)
                for j in range(k):  # on every joint below body k
                    R[j, 0] += fx
                    R[j, 1] += fz
            if k < NB - 1:
                rlx, rlz = _rot(c, s, L[k, 0], L[k, 1])
                ax += -al[t, k] * rlz - w[t, k] ** 2 * rlx
                az += al[t, k] * rlx - w[t, k] ** 2 * rlz
                x += rlx
                z += rlz
        for j in range(NJ):  # the restraint pushes the head, above every joint
            R[j, 0] -= hr_force[t]
        for e in range(body_a.shape[0]):
            a_, b_ = body_a[e], body_b[e]
            rax, raz = _rot(cs[a_], sn[a_], da[e, 0], da[e, 1])
            rbx, rbz = _rot(cs[b_], sn[b_], db[e, 0], db[e, 1])
            ux = px[a_] + rax - px[b_] - rbx
            uz = pz[a_] + raz - pz[b_] - rbz
            f = force[t, e] / math.sqrt(ux * ux + uz * uz)
            for j in range(a_, b_):  # the joints the element crosses
                R[j, 0] -= f * ux
                R[j, 1] -= f * uz
        for j in range(NJ):
            lx, lz = _rot(cs[j], sn[j], L[j, 0], L[j, 1])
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
def force_length_exponent(lam):
    """The exponent ``-((lam - 1)/0.25)²`` of :func:`force_length`."""
    x = (lam - 1.0) / 0.25
    return -x * x


@njit(cache=True)
def force_length(lam):
    """Active force–length, VIVA+ curve 2008001: ``exp(-((lam - 1)/0.25)²)`` (§5.2, V)."""
    return math.exp(force_length_exponent(lam))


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
def passive_exponent(lam, cer, ssm):
    """The exponent ``CER (lam-1)/SSM`` of :func:`passive_elastic`."""
    return cer * (lam - 1.0) / ssm


@njit(cache=True)
def passive_uses_exp(lam, cer):
    """Whether :func:`passive_elastic` at ``lam`` takes the exponential."""
    return lam > 1.0 and cer != 0.0


@njit(cache=True)
def passive_elastic_of(lam, cer, ssm, e, ecer1):
    """:func:`passive_elastic` given ``e = exp(passive_exponent)`` (read only where
    :func:`passive_uses_exp`) and ``ecer1 = exp(CER) - 1``."""
    if lam <= 1.0:
        return 0.0
    if cer == 0.0:
        return (lam - 1.0) / ssm
    return (e - 1.0) / ecer1


@njit(cache=True)
def passive_elastic(lam, cer, ssm):
    """Passive parallel element of ``*MAT_MUSCLE`` (§5.1, V): 0 below lam = 1, else
    ``(exp(CER (lam-1)/SSM) - 1)/(exp(CER) - 1)`` (``(lam-1)/SSM`` when CER = 0)."""
    e = math.exp(passive_exponent(lam, cer, ssm)) if passive_uses_exp(lam, cer) else 0.0
    return passive_elastic_of(lam, cer, ssm, e, math.exp(cer) - 1.0)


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
    rising = n1 > a  # rising while N (at the step's end) exceeds A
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


@njit(cache=True, error_model="numpy")
def _cholesky_solve(A, b, n0, n, ok, wide, acc):
    """Solve A[n0:n, n0:n, l] x = b[n0:n, l] in place for every lane ``l`` (A symmetric positive
    definite); x in b.  ``ok[l]`` turns False where the factorisation meets a pivot <= 0 (that
    lane's solution is then meaningless; the others are unaffected).  Each lane sees the
    operations of the scalar algorithm in the same order, so the lanes' results do not depend
    on how many there are; ``acc`` (W,) is the running sum (an array of its own, so the lane
    loops compile to SIMD).  ``wide``: None for one lane (numba then compiles the lane loops
    away, as scalar code), True for ``b.shape[1]``."""
    W = b.shape[1] if wide is not None else 1
    for j in range(n0, n):
        for l in range(W):
            acc[l] = A[j, j, l]
        for k in range(n0, j):
            for l in range(W):
                acc[l] -= A[j, k, l] * A[j, k, l]
        for l in range(W):
            if acc[l] <= 0.0:
                ok[l] = False
                acc[l] = 1.0
            A[j, j, l] = math.sqrt(acc[l])
        for i in range(j + 1, n):
            for l in range(W):
                acc[l] = A[i, j, l]
            for k in range(n0, j):
                for l in range(W):
                    acc[l] -= A[i, k, l] * A[j, k, l]
            for l in range(W):
                A[i, j, l] = acc[l] / A[j, j, l]
    for i in range(n0, n):
        for l in range(W):
            acc[l] = b[i, l]
        for k in range(n0, i):
            for l in range(W):
                acc[l] -= A[i, k, l] * b[k, l]
        for l in range(W):
            b[i, l] = acc[l] / A[i, i, l]
    for i in range(n - 1, n0 - 1, -1):
        for l in range(W):
            acc[l] = b[i, l]
        for k in range(i + 1, n):
            for l in range(W):
                acc[l] -= A[k, i, l] * b[k, l]
        for l in range(W):
            b[i, l] = acc[l] / A[i, i, l]


# columns of the scratch of assemble (work_array): per body (rows 0..NB-1) the cosine and sine of
# its angle, its rotated segment vector R L, its rotated CG offset R c, the mass above it, the
# centripetal sums, its proximal pivot; per translation (rows NB..) its rotated unit vector R n or
# R t, and on the shear row the joint's R (s' n + a' t); on every row a muscle's length gradient
WK_COS, WK_SIN, WK_RLX, WK_RLZ, WK_RCX, WK_RCZ, WK_MASS_ABOVE, WK_CX, WK_CZ, WK_PX, WK_PZ, WK_GRAD = range(12)
WK_UX, WK_UZ, WK_VX, WK_VZ = WK_COS, WK_SIN, WK_RLX, WK_RLZ  # the same columns on a translation's rows
N_WORK = 12


def work_array():
    """The scratch of :func:`assemble` (NQ, N_WORK; :func:`assemble_lanes` takes it with a lane
    axis last), its columns ``WK_*``."""
    return np.zeros((NQ, N_WORK))


# rows of assemble_lanes' per-lane temporaries (the last, exp(CER) - 1, is constant over a run)
(_CX, _CZ, _SX, _SZ, _EX, _EZ, _RBX, _RBZ, _LN, _LDOT, _TENSION, _HCDAMP, _LAM, _RATE, _FL, _PE, _ECER1) = range(17)
N_TEMP = 17


@njit(cache=True)
def temporaries(cer):
    """The ``tmp`` of :func:`assemble_lanes` for lanes of passive-curve exponents ``cer``, with
    the row of the run's constants filled."""
    tmp = np.zeros((N_TEMP, cer.shape[0]))
    for l in range(cer.shape[0]):
        tmp[_ECER1, l] = math.exp(cer[l]) - 1.0
    return tmp


@njit(cache=True)
def _rot(c, s, v0, v1):
    return c * v0 - s * v1, s * v0 + c * v1


@njit(cache=True, error_model="numpy", inline="always")
def _chain_kinematics(phi, L, cg, m, I, A, wk, tp, wide):
    """Part of :func:`assemble_lanes`: the cosines and sines of the angles, the rotated segment
    vectors and CG offsets and the mass above each body into ``wk``; the mass matrix (with the
    translations' rows and columns) into ``A``."""
    W = phi.shape[1] if wide is not None else 1
    nt = 0 if tp is None else 2 * NJ
    for k in range(NB):
        for l in range(W):
            wk[k, WK_COS, l] = math.cos(phi[k, l])
            wk[k, WK_SIN, l] = math.sin(phi[k, l])
    for l in range(W):
        wk[NB - 1, WK_RLX, l] = 0.0
        wk[NB - 1, WK_RLZ, l] = 0.0
    for k in range(NB - 1):  # RL_k = R(phi_k) L_k: body k's proximal pivot -> distal joint
        p = NB + 2 * k
        for l in range(W):
            lx, lz = L[k, 0, l], L[k, 1, l]
            if tp is not None:
                ln = math.sqrt(lx * lx + lz * lz)
                tx, tz = lx / ln, lz / ln  # t along the segment, n = (t_z, -t_x) anterior
                wk[p, WK_UX, l], wk[p, WK_UZ, l] = _rot(wk[k, WK_COS, l], wk[k, WK_SIN, l], tz, -tx)
                wk[p + 1, WK_UX, l], wk[p + 1, WK_UZ, l] = _rot(wk[k, WK_COS, l], wk[k, WK_SIN, l], tx, tz)
                lx += phi[p, l] * tz + phi[p + 1, l] * tx
                lz += -phi[p, l] * tx + phi[p + 1, l] * tz
            wk[k, WK_RLX, l], wk[k, WK_RLZ, l] = _rot(wk[k, WK_COS, l], wk[k, WK_SIN, l], lx, lz)
    for i in range(NB):  # Rc_i = R(phi_i) c_i: proximal pivot -> CG
        for l in range(W):
            wk[i, WK_RCX, l], wk[i, WK_RCZ, l] = _rot(wk[i, WK_COS, l], wk[i, WK_SIN, l], cg[i, 0, l], cg[i, 1, l])
    for l in range(W):  # the mass above body k
        wk[NB - 1, WK_MASS_ABOVE, l] = 0.0
    for k in range(NB - 2, -1, -1):
        for l in range(W):
            wk[k, WK_MASS_ABOVE, l] = wk[k + 1, WK_MASS_ABOVE, l] + m[k + 1, l]
    # mass matrix: J_ik = perp(RL_k) for i > k, perp(Rc_k) for i = k (perp keeps dot products)
    for k in range(NB):
        for l in range(W):
            A[k, k, l] = (
                wk[k, WK_MASS_ABOVE, l] * (wk[k, WK_RLX, l] ** 2 + wk[k, WK_RLZ, l] ** 2)
                + m[k, l] * (wk[k, WK_RCX, l] ** 2 + wk[k, WK_RCZ, l] ** 2)
                + I[k, l]
            )
        for q in range(k + 1, NB):
            for l in range(W):
                vx = wk[q, WK_MASS_ABOVE, l] * wk[q, WK_RLX, l] + m[q, l] * wk[q, WK_RCX, l]
                vz = wk[q, WK_MASS_ABOVE, l] * wk[q, WK_RLZ, l] + m[q, l] * wk[q, WK_RCZ, l]
                a = wk[k, WK_RLX, l] * vx + wk[k, WK_RLZ, l] * vz
                A[k, q, l] = a
                A[q, k, l] = a
    # translation of joint j (column V, moving the bodies above j) against angle k (columns
    # perp(RL_k), perp(Rc_k)) and against the translation of joint j2 >= j: the masses moved by both
    if tp is not None:
        for p in range(NB, NB + nt):
            j = (p - NB) // 2
            for k in range(NB):
                for l in range(W):
                    vx, vz = wk[p, WK_UX, l], wk[p, WK_UZ, l]
                    if k > j:
                        val = wk[k, WK_MASS_ABOVE, l] * (vz * wk[k, WK_RLX, l] - vx * wk[k, WK_RLZ, l]) + m[k, l] * (
                            vz * wk[k, WK_RCX, l] - vx * wk[k, WK_RCZ, l]
                        )
                    else:
                        val = wk[j, WK_MASS_ABOVE, l] * (vz * wk[k, WK_RLX, l] - vx * wk[k, WK_RLZ, l])
                    A[p, k, l] = val
                    A[k, p, l] = val
            for p2 in range(p, NB + nt):
                j2 = (p2 - NB) // 2
                for l in range(W):
                    dot = wk[p, WK_UX, l] * wk[p2, WK_UX, l] + wk[p, WK_UZ, l] * wk[p2, WK_UZ, l]
                    val = wk[j2, WK_MASS_ABOVE, l] * dot
                    A[p, p2, l] = val
                    A[p2, p, l] = val


@njit(cache=True, error_model="numpy", inline="always")
def _inertial_forces(w, ab_x, ab_z, g, m, f, wk, tp, tmp, wide):
    """Part of :func:`assemble_lanes`: the centripetal and Coriolis terms, gravity and the sled
    frame's inertial force into ``f``."""
    W = w.shape[1] if wide is not None else 1
    # centripetal terms: C_i = sum_{j<i} RL_j w_j² + Rc_i w_i²; f_k += m_k perp(Rc_k).C_k + perp(RL_k).sum_{i>k} m_i C_i
    for l in range(W):
        tmp[_CX, l] = 0.0
        tmp[_CZ, l] = 0.0
    for i in range(NB):
        for l in range(W):
            wk[i, WK_CX, l] = tmp[_CX, l] + wk[i, WK_RCX, l] * w[i, l] ** 2
            wk[i, WK_CZ, l] = tmp[_CZ, l] + wk[i, WK_RCZ, l] * w[i, l] ** 2
        if i < NB - 1:
            p = NB + 2 * i
            for l in range(W):
                tmp[_CX, l] += wk[i, WK_RLX, l] * w[i, l] ** 2
                tmp[_CZ, l] += wk[i, WK_RLZ, l] * w[i, l] ** 2
                if tp is not None:  # Coriolis: -2 w perp(R (s' n + a' t))
                    dvx = w[p, l] * wk[p, WK_UX, l] + w[p + 1, l] * wk[p + 1, WK_UX, l]
                    dvz = w[p, l] * wk[p, WK_UZ, l] + w[p + 1, l] * wk[p + 1, WK_UZ, l]
                    wk[p, WK_VX, l] = dvx
                    wk[p, WK_VZ, l] = dvz
                    tmp[_CX, l] += 2.0 * w[i, l] * dvz
                    tmp[_CZ, l] -= 2.0 * w[i, l] * dvx
    for l in range(W):
        tmp[_SX, l] = 0.0
        tmp[_SZ, l] = 0.0
    for k in range(NB - 1, -1, -1):
        for l in range(W):
            gx = -ab_x[l]
            gz = -g[l] - ab_z[l]
            # perp(v) = (-v_z, v_x)
            fk = m[k, l] * (-wk[k, WK_RCZ, l] * wk[k, WK_CX, l] + wk[k, WK_RCX, l] * wk[k, WK_CZ, l]) + (
                -wk[k, WK_RLZ, l] * tmp[_SX, l] + wk[k, WK_RLX, l] * tmp[_SZ, l]
            )
            # gravity and the sled's inertial force: sum_{i>=k} m_i J_ik . (g - a_base)
            f[k, l] = fk + (
                (m[k, l] * -wk[k, WK_RCZ, l] + wk[k, WK_MASS_ABOVE, l] * -wk[k, WK_RLZ, l]) * gx
                + (m[k, l] * wk[k, WK_RCX, l] + wk[k, WK_MASS_ABOVE, l] * wk[k, WK_RLX, l]) * gz
            )
        if tp is not None and k < NB - 1:  # joint k's translations: V . sum_{i>k} m_i (C_i + g - a)
            for p in range(NB + 2 * k, NB + 2 * k + 2):
                for l in range(W):
                    gx = -ab_x[l]
                    gz = -g[l] - ab_z[l]
                    f[p, l] = (
                        wk[p, WK_UX, l] * tmp[_SX, l]
                        + wk[p, WK_UZ, l] * tmp[_SZ, l]
                        + wk[k, WK_MASS_ABOVE, l] * (wk[p, WK_UX, l] * gx + wk[p, WK_UZ, l] * gz)
                    )
        for l in range(W):
            tmp[_SX, l] += m[k, l] * wk[k, WK_CX, l]
            tmp[_SZ, l] += m[k, l] * wk[k, WK_CZ, l]


@njit(cache=True, error_model="numpy", inline="always")
def _joint_forces(phi, w, jp, neutral, sb, free0, implicit_joints, h, A, f, tp, b0, msb, wide):
    """Part of :func:`assemble_lanes`: the joints' moments (damping and stiffness implicit in
    ``A``), the translational joints' springs and dampers, and the seat back's moment (into
    ``msb``)."""
    W = phi.shape[1] if wide is not None else 1
    nt = 0 if tp is None else 2 * NJ
    # joints: moment M on body i, -M on body i - 1; damping and stiffness implicit
    for j in range(NJ):
        i = j + 1
        for l in range(W):
            d = phi[i, l] - phi[i - 1, l] - neutral[j, l]
            mom, kt = joint_moment(d, jp[b0 + l, j])
            wr = w[i, l] - w[i - 1, l]
            c = jp[b0 + l, j, JC]
            mom -= c * wr
            f[i, l] += mom
            f[i - 1, l] -= mom
            kk = h * c + (h * h * kt if implicit_joints else 0.0)
            A[i, i, l] += kk
            A[i - 1, i - 1, l] += kk
            A[i, i - 1, l] -= kk
            A[i - 1, i, l] -= kk
            if implicit_joints:
                f[i, l] -= h * kt * wr
                f[i - 1, l] += h * kt * wr
    # translational joints: linear springs (shear stiffer anteriorly) and dampers about the rest
    # offsets, implicit like the rotations
    if tp is not None:
        for p in range(NB, NB + nt):
            j = (p - NB) // 2
            shear = (p - NB) % 2 == 0  # shear, then axial
            for l in range(W):
                b = b0 + l
                if shear:
                    d = phi[p, l] - tp[b, j, TS0]
                    kk = tp[b, j, TKA] if d > 0.0 else tp[b, j, TKP]
                    c = tp[b, j, TCS]
                else:
                    d = phi[p, l] - tp[b, j, TX0]
                    kk = tp[b, j, TKX]
                    c = tp[b, j, TCX]
                f[p, l] -= kk * d + c * w[p, l]
                A[p, p, l] += h * c + (h * h * kk if implicit_joints else 0.0)
                if implicit_joints:
                    f[p, l] -= h * kk * w[p, l]
    # seat-back: unilateral rotational spring-damper on the torso, preloaded by sb[2]; damping
    # sb[1] while the torso presses in, sb[3] while it comes back (the foam's hysteresis)
    for l in range(W):
        msb[l] = 0.0
        if free0:
            b = b0 + l
            csb = sb[b, 1] if w[0, l] > 0.0 else sb[b, 3]
            push = sb[b, 0] * (phi[0, l] + sb[b, 2]) + csb * w[0, l]
            if phi[0, l] + sb[b, 2] > 0.0 and push > 0.0:
                msb[l] = -push
                f[0, l] += msb[l]
                A[0, 0, l] += h * csb + (h * h * sb[b, 0] if implicit_joints else 0.0)
                if implicit_joints:
                    f[0, l] -= h * sb[b, 0] * w[0, l]


@njit(cache=True, error_model="numpy", inline="always")
def _muscle_forces(
    w,
    act,
    body_a,
    body_b,
    da,
    db,
    l0,
    fmax,
    dmp_area,
    vmax,
    cer,
    ssm,
    h,
    A,
    f,
    out_force,
    out_stretch,
    wk,
    tp,
    tmp,
    wide,
):
    """Part of :func:`assemble_lanes`: the muscles' tensions on ``f`` (into ``out_force``, their
    strain and strain rate into ``out_stretch``), their damping and f_V slope implicit in ``A``."""
    W = w.shape[1] if wide is not None else 1
    # muscles: G_k = dl/dphi_k, tension F pulls: f_k -= F G_k; damping and f_V slope implicit
    for l in range(W):
        wk[0, WK_PX, l] = 0.0
        wk[0, WK_PZ, l] = 0.0
    for k in range(1, NB):  # S_k: position of body k's proximal pivot
        for l in range(W):
            wk[k, WK_PX, l] = wk[k - 1, WK_PX, l] + wk[k - 1, WK_RLX, l]
            wk[k, WK_PZ, l] = wk[k - 1, WK_PZ, l] + wk[k - 1, WK_RLZ, l]
    for e in range(body_a.shape[0]):
        a_ = body_a[e]
        b_ = body_b[e]
        p0, p1 = NB + 2 * a_, NB + 2 * b_  # the translations of the joints it crosses
        for l in range(W):
            rax, raz = _rot(wk[a_, WK_COS, l], wk[a_, WK_SIN, l], da[e, 0, l], da[e, 1, l])
            rbx, rbz = _rot(wk[b_, WK_COS, l], wk[b_, WK_SIN, l], db[e, 0, l], db[e, 1, l])
            dx = wk[b_, WK_PX, l] + rbx - wk[a_, WK_PX, l] - rax
            dz = wk[b_, WK_PZ, l] + rbz - wk[a_, WK_PZ, l] - raz
            ln = math.sqrt(dx * dx + dz * dz)
            ex = dx / ln
            ez = dz / ln
            # k = a: RL_a - R d_a ; a < k < b: RL_k ; k = b: R d_b   (dot with e of the perp vector)
            vx = wk[a_, WK_RLX, l] - rax
            vz = wk[a_, WK_RLZ, l] - raz
            wk[a_, WK_GRAD, l] = ex * -vz + ez * vx
            tmp[_EX, l] = ex
            tmp[_EZ, l] = ez
            tmp[_RBX, l] = rbx
            tmp[_RBZ, l] = rbz
            tmp[_LN, l] = ln
        for k in range(a_ + 1, b_):
            for l in range(W):
                wk[k, WK_GRAD, l] = tmp[_EX, l] * -wk[k, WK_RLZ, l] + tmp[_EZ, l] * wk[k, WK_RLX, l]
        for l in range(W):
            wk[b_, WK_GRAD, l] = tmp[_EX, l] * -tmp[_RBZ, l] + tmp[_EZ, l] * tmp[_RBX, l]
            tmp[_LDOT, l] = 0.0
        for k in range(a_, b_ + 1):
            for l in range(W):
                tmp[_LDOT, l] += wk[k, WK_GRAD, l] * w[k, l]
        if tp is not None:
            for p in range(p0, p1):
                for l in range(W):
                    wk[p, WK_GRAD, l] = tmp[_EX, l] * wk[p, WK_UX, l] + tmp[_EZ, l] * wk[p, WK_UZ, l]
                    tmp[_LDOT, l] += wk[p, WK_GRAD, l] * w[p, l]
        for l in range(W):  # (the curves' exponentials in a loop of their own:
            lam = tmp[_LN, l] / l0[e, l]  # libm's exp is scalar, the rest is SIMD)
            tmp[_LAM, l] = lam
            tmp[_RATE, l] = tmp[_LDOT, l] / l0[e, l]  # strain rate, 1/s
            tmp[_FL, l] = force_length_exponent(lam)
            tmp[_PE, l] = passive_exponent(lam, cer[l], ssm[l])
        for l in range(W):
            tmp[_FL, l] = math.exp(tmp[_FL, l])
            if passive_uses_exp(tmp[_LAM, l], cer[l]):
                tmp[_PE, l] = math.exp(tmp[_PE, l])
        for l in range(W):
            lam = tmp[_LAM, l]
            rate = tmp[_RATE, l]
            fv, dfv = force_velocity(rate / vmax[l])  # *MAT_MUSCLE: f_V of the strain rate over vmax
            fl = tmp[_FL, l]  # force_length(lam)
            fa = fmax[e, l] * act[e, l] * fl * fv
            fp = fmax[e, l] * passive_elastic_of(lam, cer[l], ssm[l], tmp[_PE, l], tmp[_ECER1, l])
            fd = dmp_area[e, l] * lam * rate  # LS-DYNA's DMP * lam * strain rate
            tension = fa + fp + fd
            out_force[e, l] = tension
            out_stretch[e, 0, l] = lam - 1.0
            out_stretch[e, 1, l] = rate
            # d tension / d ldot
            cdamp = dmp_area[e, l] * lam / l0[e, l] + fmax[e, l] * act[e, l] * fl * dfv / (vmax[l] * l0[e, l])
            tmp[_TENSION, l] = tension
            tmp[_HCDAMP, l] = h * cdamp
        for k in range(a_, b_ + 1):
            for l in range(W):
                f[k, l] -= tmp[_TENSION, l] * wk[k, WK_GRAD, l]
            for q in range(a_, b_ + 1):
                for l in range(W):
                    A[k, q, l] += tmp[_HCDAMP, l] * wk[k, WK_GRAD, l] * wk[q, WK_GRAD, l]
        if tp is not None:
            for p in range(p0, p1):
                for l in range(W):
                    f[p, l] -= tmp[_TENSION, l] * wk[p, WK_GRAD, l]
                for k in range(a_, b_ + 1):
                    for l in range(W):
                        v = tmp[_HCDAMP, l] * wk[p, WK_GRAD, l] * wk[k, WK_GRAD, l]
                        A[p, k, l] += v
                        A[k, p, l] += v
                for p2 in range(p0, p1):
                    for l in range(W):
                        A[p, p2, l] += tmp[_HCDAMP, l] * wk[p, WK_GRAD, l] * wk[p2, WK_GRAD, l]


@njit(cache=True, error_model="numpy", inline="always")
def _head_restraint_force(w, hr_on, hr, f, wk, tp, b0, fhr, wide):
    """Part of :func:`assemble_lanes`: the head restraint's penalty force (into ``fhr``) on
    ``f``."""
    W = w.shape[1] if wide is not None else 1
    nt = 0 if tp is None else 2 * NJ
    # head restraint: a plane x = hr[0] in the sled frame, point hr[3:5] on the head (from its
    # proximal pivot, C0–C1), unilateral penalty hr[1] N/m, damping hr[2] N s/m
    k8 = NB - 1
    for l in range(W):
        fhr[l] = 0.0
        if not hr_on:
            continue
        b = b0 + l
        rx, rz = _rot(wk[k8, WK_COS, l], wk[k8, WK_SIN, l], hr[b, 3], hr[b, 4])
        pen = hr[b, 0] - (wk[k8, WK_PX, l] + rx)
        if pen > 0.0:
            # J_k,x of the point: -RL_k,z for k < 8, -r_z for k = 8
            vxp = 0.0
            for k in range(k8):
                vxp += -wk[k, WK_RLZ, l] * w[k, l]
            vxp += -rz * w[k8, l]
            if tp is not None:
                for p in range(NB, NB + nt, 2):
                    vxp += wk[p, WK_VX, l]
            fh = hr[b, 1] * pen - hr[b, 2] * vxp
            if fh < 0.0:
                fh = 0.0
            for k in range(k8):
                f[k, l] += fh * -wk[k, WK_RLZ, l]
            f[k8, l] += fh * -rz
            if tp is not None:
                for p in range(NB, NB + nt):
                    f[p, l] += fh * wk[p, WK_UX, l]
            fhr[l] = fh


@njit(cache=True, error_model="numpy")
def assemble_lanes(phi, w, act, ab_x, ab_z, cm, A, f, out_force, out_stretch, wk, tp, b0, fhr, msb, tmp, wide):
    """Mass matrix + implicit terms into ``A`` and the right-hand side into ``f`` at one state of
    every lane (design) ``l`` of a chunk; muscle tensions into ``out_force``, their strain
    ``lam - 1`` and strain rate (1/s) into ``out_stretch``; the head-restraint force into ``fhr``
    and the seat-back moment into ``msb``.

    ``cm``: the chunk's constants (:class:`ChunkModel`: the body and muscle arrays with the
    lane last, the per-design tables read at design ``b0 + l``).  The lane (design) is the last
    axis of the state too (``phi``, ``w``: (nq, W)) and of the outputs, so the inner loops run
    over lanes and compile to SIMD.  ``wk`` is the scratch of :func:`work_array` with a lane
    axis; on return it holds the cosines and sines of the angles and the rotated segment vectors
    (see there), which the integrator reuses; ``tmp`` (N_TEMP, W) holds per-lane temporaries
    (made by :func:`temporaries`).  ``tp``: None (pins), or the translational joints' parameters
    (B, NJ, N_TRANSLATION_PARAMS); their 2 NJ coordinates follow the angles in ``phi`` and ``w``.
    numba compiles the two cases apart (its dead-branch pruning of ``tp is None``, which needs
    ``tp`` as an argument, not a field), so the pins pay neither compile time nor run time for
    the translations.  Every lane sees the operations of one design in the same order whatever
    the number of lanes: a chunk of one gives the numbers of a chunk of many, bit for bit.
    ``wide``: None for one lane (numba then compiles the lane loops away), True for
    ``phi.shape[1]``."""
    _chain_kinematics(phi, cm.L, cm.cg, cm.m, cm.I, A, wk, tp, wide)
    _inertial_forces(w, ab_x, ab_z, cm.g, cm.m, f, wk, tp, tmp, wide)
    _joint_forces(phi, w, cm.jp, cm.neutral, cm.sb, cm.free0, cm.implicit_joints, cm.h, A, f, tp, b0, msb, wide)
    _muscle_forces(
        w,
        act,
        cm.body_a,
        cm.body_b,
        cm.da,
        cm.db,
        cm.l0,
        cm.fmax,
        cm.dmp_area,
        cm.vmax,
        cm.cer,
        cm.ssm,
        cm.h,
        A,
        f,
        out_force,
        out_stretch,
        wk,
        tp,
        tmp,
        wide,
    )
    _head_restraint_force(w, cm.hr_on, cm.hr, f, wk, tp, b0, fhr, wide)


#: the :class:`ChunkModel` fields that carry one value per design, given with the design axis last
LANE_FIELDS = ("g", "L", "cg", "m", "I", "neutral", "da", "db", "l0", "fmax", "dmp_area", "vmax", "cer", "ssm")


class ChunkModel(NamedTuple):
    """The constants :func:`assemble_lanes` reads at every step of a chunk of W designs, fields
    as in :class:`KernelInputs` (SI units): those of :data:`LANE_FIELDS` with the design axis
    last (``L`` (NB-1, 2, W), ``m`` (NB, W), ``da`` (ne, 2, W), ``vmax`` (W), …), the tables
    ``jp``, ``sb``, ``hr`` in the batch's layout (read at design ``b0 + l``), and the flags.
    Built by :func:`chunk_model` for the integrator, by :func:`assemble` for one design."""

    g: np.ndarray
    L: np.ndarray
    cg: np.ndarray
    m: np.ndarray
    I: np.ndarray
    neutral: np.ndarray
    da: np.ndarray
    db: np.ndarray
    l0: np.ndarray
    fmax: np.ndarray
    dmp_area: np.ndarray
    vmax: np.ndarray
    cer: np.ndarray
    ssm: np.ndarray
    jp: np.ndarray
    sb: np.ndarray
    hr: np.ndarray
    body_a: np.ndarray
    body_b: np.ndarray
    hr_on: bool
    free0: bool
    implicit_joints: bool
    h: float


def chunk_model(x, c0, c1):
    """The :class:`ChunkModel` of the designs ``c0 <= b < c1`` of the batch ``x``
    (:class:`KernelInputs`)."""
    lanes = {k: np.ascontiguousarray(np.moveaxis(getattr(x, k)[c0:c1], 0, -1)) for k in LANE_FIELDS}
    return ChunkModel(**lanes, **{k: getattr(x, k) for k in ChunkModel._fields if k not in lanes})


class DesignInputs(NamedTuple):
    """One design's constants as :func:`assemble` reads them, each by name, in the layout of one
    design (``L`` (NB-1, 2), ``jp`` (NJ, N_JOINT_PARAMS) …; SI units; the fields of
    :class:`KernelInputs` without the design axis)."""

    g: float  #: gravity (m/s²)
    L: np.ndarray  #: (NB-1, 2) segment vectors (m)
    cg: np.ndarray  #: (NB, 2) CG offsets (m)
    m: np.ndarray  #: (NB,) masses (kg)
    I: np.ndarray  #: (NB,) moments of inertia about the CG (kg m²)
    jp: np.ndarray  #: (NJ, N_JOINT_PARAMS) joint laws
    body_a: np.ndarray  #: (E,) lower body of each muscle element
    body_b: np.ndarray  #: (E,) upper body
    da: np.ndarray  #: (E, 2) attachment on body a (m)
    db: np.ndarray  #: (E, 2) attachment on body b (m)
    l0: np.ndarray  #: (E,) rest lengths (m)
    fmax: np.ndarray  #: (E,) maximum isometric forces (N)
    dmp_area: np.ndarray  #: (E,) parallel damping coefficients (N s/m)
    vmax: float  #: maximum shortening velocity (lengths/s)
    cer: float  #: exponent of the passive force-length curve
    ssm: float  #: strain at which the passive force reaches fmax
    neutral: np.ndarray | None = None  #: (NJ,) neutral deflections (rad); None: zeros
    sb: np.ndarray | None = None  #: (4,) seat back (as KernelInputs.sb); None: zeros
    hr: np.ndarray | None = None  #: (5,) head restraint (as KernelInputs.hr); None: none
    free0: bool = False  #: body 0 moves freely (sled pulse) instead of being imposed
    implicit_joints: bool = False  #: joint stiffness taken linearly implicit
    tp: np.ndarray | None = None  #: (NJ, N_TRANSLATION_PARAMS) translational joints, None: pins


def assemble(design: DesignInputs, phi, w, act, ab_x, ab_z, h, A, f, out_force, out_stretch, wk):
    """:func:`assemble_lanes` for one :class:`DesignInputs` at the state ``phi``, ``w`` ((nq,)) with
    muscle activations ``act`` and base acceleration ``ab_x``, ``ab_z`` (m/s²), time step ``h``.
    ``A`` (nq, nq), ``f`` (nq,), ``out_force``, ``out_stretch`` and ``wk`` (NQ, 12) are written
    in place; returns (head-restraint force, seat-back moment).  For checks and the initial
    balance, not the integrator."""
    d = design
    col = lambda x: np.ascontiguousarray(np.asarray(x, dtype=float)[..., None])
    one = lambda v: np.array([float(v)])
    nq = len(phi)
    A3, f2 = np.zeros((nq, nq, 1)), np.zeros((nq, 1))
    force, stretch, wk3 = np.zeros((len(out_force), 1)), np.zeros((len(out_force), 2, 1)), np.zeros((NQ, 12, 1))
    fhr, msb = np.zeros(1), np.zeros(1)
    cm = ChunkModel(
        g=one(d.g),
        L=col(d.L),
        cg=col(d.cg),
        m=col(d.m),
        I=col(d.I),
        neutral=col(np.zeros(NJ) if d.neutral is None else d.neutral),
        da=col(d.da),
        db=col(d.db),
        l0=col(d.l0),
        fmax=col(d.fmax),
        dmp_area=col(d.dmp_area),
        vmax=one(d.vmax),
        cer=one(d.cer),
        ssm=one(d.ssm),
        jp=np.asarray(d.jp, dtype=float)[None],
        sb=np.asarray(np.zeros(4) if d.sb is None else d.sb, dtype=float)[None],
        hr=np.asarray(np.zeros(5) if d.hr is None else d.hr, dtype=float)[None],
        body_a=d.body_a,
        body_b=d.body_b,
        hr_on=d.hr is not None,
        free0=d.free0,
        implicit_joints=d.implicit_joints,
        h=h,
    )
    tp = None if d.tp is None else np.ascontiguousarray(np.asarray(d.tp, dtype=float)[None])
    assemble_lanes(
        col(phi),
        col(w),
        col(act),
        one(ab_x),
        one(ab_z),
        cm,
        A3,
        f2,
        force,
        stretch,
        wk3,
        tp,
        0,
        fhr,
        msb,
        temporaries(cm.cer),
        None,
    )
    A[...] = A3[..., 0]
    f[...] = f2[..., 0]
    out_force[...] = force[..., 0]
    out_stretch[...] = stretch[..., 0]
    wk[...] = wk3[..., 0]
    return fhr[0], msb[0]


#: designs integrated together as the lanes of one chunk (SIMD over the design axis).  A batch of
#: 64 on one thread took 0.73, 0.64, 0.56 and 0.58 s with chunks of 8, 16, 32 and 64: wider
#: chunks spread each loop's set-up over more lanes, until the scratch outgrows the caches
CHUNK = 32


#: bytes a chunk's delay buffers may take: MLF keeps every muscle's length and rate of every step
#: for each lane (a 60 s run at 0.1 ms: 0.5 GB a design), so long runs take narrower chunks
CHUNK_BUFFER_BYTES = 2**28


def chunk_width(nsteps, n_muscles, mlf):
    """The designs advanced together: :data:`CHUNK`, fewer when the delay buffers of that many
    (``nsteps + 1`` samples of the head angle and its rate, and with MLF of every muscle's length
    and rate) would pass :data:`CHUNK_BUFFER_BYTES`; at least one."""
    per_lane = 8 * (nsteps + 1) * (2 + (2 * n_muscles if mlf else 0))
    return int(max(1, min(CHUNK, CHUNK_BUFFER_BYTES // per_lane)))


class KernelInputs(NamedTuple):
    """A batch of B designs as :func:`integrate` reads it, each array by name (SI units; a
    per-design array has the design first).  ``model._kernel_inputs`` builds it, in one place;
    :func:`integrate` hands the fields on to the compiled :func:`integrate_chunk`."""

    # bodies 0..8 (T1 carrier, C7 … C1, head), in the body's own axes
    L: np.ndarray  #: (B, NB-1, 2) segment vectors, proximal pivot -> distal joint (m)
    cg: np.ndarray  #: (B, NB, 2) CG offsets from the proximal pivot (m)
    m: np.ndarray  #: (B, NB) masses (kg)
    I: np.ndarray  #: (B, NB) moments of inertia about the CG (kg m²)
    # joints
    jp: np.ndarray  #: (B, NJ, N_JOINT_PARAMS) joint laws (columns JK … JBE)
    neutral: np.ndarray  #: (B, NJ) neutral deflections that hold the initial posture (rad)
    sb: np.ndarray  #: (B, 4) seat back: stiffness (N m/rad), damping in, preload angle (rad), damping out
    tp: np.ndarray | None  #: (B, NJ, N_TRANSLATION_PARAMS) translational joints (TKA … TX0), None: pins
    # muscle elements (ne)
    body_a: np.ndarray  #: (ne,) the body each element starts on
    body_b: np.ndarray  #: (ne,) the body it ends on
    da: np.ndarray  #: (B, ne, 2) its origin in body_a's axes, from that body's pivot (m)
    db: np.ndarray  #: (B, ne, 2) its insertion in body_b's axes (m)
    l0: np.ndarray  #: (B, ne) lengths in the initial posture (m)
    fmax: np.ndarray  #: (B, ne) maximum isometric forces (N)
    dmp_area: np.ndarray  #: (B, ne) parallel damping coefficients (N s/m)
    vmax: np.ndarray  #: (B,) maximum shortening velocity (lengths/s)
    cer: np.ndarray  #: (B,) exponent of the passive force-length curve
    ssm: np.ndarray  #: (B,) strain at which the passive force reaches fmax
    cc: np.ndarray  #: (B, ne) co-contraction: the excitation without feedback
    apf_w: np.ndarray  #: (B, ne) APF weight (+ flexor, - extensor)
    apf_on: np.ndarray  #: (B, ne) uint8: the element takes the angular-position feedback
    mlf_on: np.ndarray  #: (B, ne) uint8: the element takes its own length feedback
    ctrl: np.ndarray  #: (B, 5) KP, KD (1/rad, s/rad), neural delay (s), KP_MLF, KD_MLF
    actp: np.ndarray  #: (B, 3) activation time constants: excitation, activation, deactivation (s)
    # environment
    g: np.ndarray  #: (B,) gravity (m/s², 0 when off)
    hr_on: bool  #: a head restraint is present
    hr: np.ndarray  #: (B, 5) head restraint: contact x (m), stiffness (N/m), damping (N s/m), head point x, z (m)
    ab_x: np.ndarray  #: (B, nsteps+1) the sled frame's acceleration, x (m/s²)
    ab_z: np.ndarray  #: (B, nsteps+1) and z
    phi0_t: np.ndarray  #: (B, nsteps+1) body 0's imposed angle (rad) where its motion is imposed
    w0_t: np.ndarray  #: (B, nsteps+1) its rate (rad/s)
    al0_t: np.ndarray  #: (B, nsteps+1) its angular acceleration (rad/s²)
    apf_pts: np.ndarray  #: (B, 2) T1's centre in body 0's axes (the APF angle's lower point, m)
    free0: bool  #: body 0 moves freely (sled pulse) instead of being imposed (T1 pulse)
    implicit_joints: bool  #: joint stiffness taken linearly implicit
    # time
    h: float  #: time step (s)
    nsteps: int  #: steps
    every: int  #: a sample recorded every this many steps
    phi_init: np.ndarray  #: (B, NB) initial angles (rad)


def integrate(x: KernelInputs, raw, status, b0, b1, wide):
    """Integrate the designs ``b0 <= b < b1`` of the batch ``x``: with ``wide`` True in chunks of
    up to :data:`CHUNK` designs advanced together (:func:`integrate_chunk`), with ``wide`` None one
    by one (the kernel numba compiles for one lane, as fast as scalar code); ``raw[b, sample, :]``
    gets the recorded state (columns ``RAW_*``) and ``status[b] = (code, time)`` its end (a
    ``STATUS_*`` code and the time of the failure).  With translational joints (``x.tp``) their
    2 NJ coordinates start at 0 with the springs at their rest offsets.  The compiled chunks run
    without the GIL: the caller runs slices of a batch on threads.  (A plain function: a compiled
    one around the chunks would have numba optimise the whole kernel once more, 4 s of the first
    call.)"""
    step = chunk_width(x.nsteps, x.body_a.shape[0], bool(np.any(x.mlf_on[b0:b1]))) if wide is not None else 1
    if step == 1:
        wide = None
    for c0 in range(b0, b1, step):
        c1 = min(c0 + step, b1)
        integrate_chunk(x, chunk_model(x, c0, c1), raw, status, x.tp, c0, c1, wide)


@njit(cache=True, error_model="numpy", inline="always")
def _initial_state(x, c0, W, nq, ne):
    """The chunk's angles and rates ((nq, W): the designs' initial posture, body 0 at its imposed
    motion's start; translations and the other rates 0) and activations ((ne, W): the
    co-contraction)."""
    phi = np.zeros((nq, W))
    w = np.zeros((nq, W))
    act = np.zeros((ne, W))
    for l in range(W):
        for k in range(NB):
            phi[k, l] = x.phi_init[c0 + l, k]
        phi[0, l] = x.phi0_t[c0 + l, 0]
        w[0, l] = x.w0_t[c0 + l, 0]
        for e in range(ne):
            act[e, l] = x.cc[c0 + l, e]
    return phi, w, act


@njit(cache=True, error_model="numpy", inline="always")
def _lane_constants(x, c0, W):
    """Per lane of a chunk: the activation filters' decay factors over a step (en, ea_a, ea_d),
    the neural delay in steps, whether the lane takes the APF; and whether any lane takes the APF
    or the MLF (the chunk then keeps their delay buffers)."""
    en = np.zeros(W)
    ea_a = np.zeros(W)
    ea_d = np.zeros(W)
    shift = np.zeros(W)
    use_apf = np.zeros(W, dtype=np.bool_)
    any_apf = False
    any_mlf = False
    for l in range(W):
        b = c0 + l
        en[l], ea_a[l], ea_d[l] = activation_decay(x.h, x.actp[b, 0], x.actp[b, 1], x.actp[b, 2])
        shift[l] = x.ctrl[b, 2] / x.h
        for e in range(x.body_a.shape[0]):
            if x.apf_on[b, e]:
                use_apf[l] = True
                any_apf = True
            if x.mlf_on[b, e]:
                any_mlf = True
    return en, ea_a, ea_d, shift, use_apf, any_apf, any_mlf


@njit(cache=True, error_model="numpy", inline="always")
def _apf_angle(wk, w, tx0, tz0, nq, l):
    """The APF controller's angle of lane ``l`` (T1 centre -> head CG in the sled frame, +
    extension, rad) and its rate (rad/s), from :func:`assemble_lanes`' scratch (the cosines,
    sines and rotated vectors of this state); ``tx0``, ``tz0``: T1's centre in body 0's axes."""
    c0_ = wk[0, WK_COS, l]
    s0 = wk[0, WK_SIN, l]
    # position of the head CG and T1 centre relative to body 0's pivot, and rates
    hx = 0.0
    hz = 0.0
    hvx = 0.0
    hvz = 0.0
    for k in range(NB - 1):
        rx = wk[k, WK_RLX, l]
        rz = wk[k, WK_RLZ, l]
        hx += rx
        hz += rz
        hvx += -rz * w[k, l]
        hvz += rx * w[k, l]
    rx = wk[NB - 1, WK_RCX, l]
    rz = wk[NB - 1, WK_RCZ, l]
    hx += rx
    hz += rz
    hvx += -rz * w[NB - 1, l]
    hvz += rx * w[NB - 1, l]
    for p in range(NB, nq, 2):  # the joints' translation rates
        hvx += wk[p, WK_VX, l]
        hvz += wk[p, WK_VZ, l]
    tx, tz = _rot(c0_, s0, tx0, tz0)
    dx = hx - tx
    dz = hz - tz
    dvx = hvx + tz * w[0, l]
    dvz = hvz - tx * w[0, l]
    return math.atan2(-dx, dz), (-dvx * dz + dx * dvz) / (dx * dx + dz * dz)


@njit(cache=True, error_model="numpy", inline="always")
def _record_sample(raw, b, s, l, phi, w, f, act, force, fhr, apf_angle, u_apf, msb, ne, nt):
    """Lane ``l``'s state into the record of design ``b`` at sample ``s`` (``raw[b, s]``, the
    columns ``RAW_*``)."""
    for k in range(NB):
        raw[b, s, RAW_PHI + k] = phi[k, l]
        raw[b, s, RAW_OMEGA + k] = w[k, l]
        raw[b, s, RAW_ALPHA + k] = f[k, l]
    raw[b, s, RAW_HR_FORCE] = fhr
    raw[b, s, RAW_APF_ANGLE] = apf_angle
    raw[b, s, RAW_APF_U] = u_apf
    raw[b, s, RAW_SEATBACK_MOMENT] = msb
    for e in range(ne):
        raw[b, s, RAW_FIXED + e] = act[e, l]
        raw[b, s, RAW_FIXED + ne + e] = force[e, l]
    for c in range(nt):
        raw[b, s, RAW_FIXED + 2 * ne + c] = phi[NB + c, l]
        raw[b, s, RAW_FIXED + 2 * ne + nt + c] = w[NB + c, l]
        raw[b, s, RAW_FIXED + 2 * ne + 2 * nt + c] = f[NB + c, l]


@njit(cache=True, error_model="numpy", inline="always")
def _activate(
    apf_on, apf_w, mlf_on, ctrl, cc, actp, h, b, l, n, u_apf, shift, len_buf, lenr_buf, neu, act, en, ea_a, ea_d, ne
):
    """Lane ``l`` (design ``b``; the arrays as in :class:`KernelInputs`, passed one by one: the
    structure whole made the kernel 1-3 % slower, measured side by side) at step ``n``: each element's
    excitation (co-contraction plus the larger of its APF and its delayed MLF, clipped to
    [0, 1]) -> its neural excitation and activation (the exact filter update over the step)."""
    for e in range(ne):
        uc = 0.0
        if apf_on[b, e]:
            ua = apf_w[b, e] * u_apf
            if ua > uc:
                uc = ua
        if mlf_on[b, e]:
            um = ctrl[b, 3] * delayed(len_buf[l, e], n, shift) + ctrl[b, 4] * delayed(lenr_buf[l, e], n, shift)
            if um > uc:
                uc = um
        u = cc[b, e] + uc
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        neu[e, l], act[e, l] = activation_update(
            u, neu[e, l], act[e, l], h, actp[b, 0], actp[b, 1], actp[b, 2], en, ea_a, ea_d
        )


@njit(cache=True, error_model="numpy", inline="always")
def _advance(phi0_t, w0_t, free0, h, b, l, n, phi, w, f, nq):
    """Lane ``l`` (design ``b``; the arrays as in :class:`KernelInputs`) from step ``n`` to
    ``n + 1`` (symplectic Euler; body 0 set to its imposed motion where it is imposed); returns
    STATUS_OK, or the code of the state's failure."""
    for k in range(nq):
        w[k, l] += h * f[k, l]
        phi[k, l] += h * w[k, l]
    if not free0:
        phi[0, l] = phi0_t[b, n + 1]
        w[0, l] = w0_t[b, n + 1]
    code = STATUS_OK
    for k in range(NB):
        if not (math.isfinite(phi[k, l]) and math.isfinite(w[k, l])):
            code = STATUS_NOT_FINITE
        elif k > 0 and abs(phi[k, l] - phi[k - 1, l]) > 1.5:
            code = STATUS_RUNAWAY_ANGLE
    for k in range(NB, nq):
        if not math.isfinite(phi[k, l]) or not math.isfinite(w[k, l]):
            code = STATUS_NOT_FINITE
        elif abs(phi[k, l]) > RUNAWAY_TRANSLATION:
            code = STATUS_RUNAWAY_TRANSLATION
    return code


@njit(cache=True, nogil=True, error_model="numpy")
def integrate_chunk(x, cm, raw, status, tp, c0, c1, wide):
    """The designs ``c0 <= b < c1`` of the batch ``x`` (:class:`KernelInputs`) as the lanes of one
    state; ``cm``: their :class:`ChunkModel`; ``tp`` is ``x.tp`` (an argument, for numba's
    pruning of ``tp is None``).  A lane that fails keeps being computed (its numbers are not used)
    and records nothing after its failure, as a design alone would stop; the chunk stops when
    every lane has."""
    W = c1 - c0 if wide is not None else 1
    ne = x.body_a.shape[0]
    nt = 0 if tp is None else 2 * NJ
    nq = NB + nt
    phi, w, act = _initial_state(x, c0, W, nq, ne)
    neu = act.copy()
    force = np.zeros((ne, W))
    stretch = np.zeros((ne, 2, W))
    A = np.zeros((nq, nq, W))
    f = np.zeros((nq, W))
    wk = np.zeros((nq, N_WORK, W))  # work_array() with a lane axis, rows of the coordinates
    tmp = temporaries(cm.cer)
    abx, abz, fhr, msb, a0, acc = np.zeros(W), np.zeros(W), np.zeros(W), np.zeros(W), np.zeros(W), np.zeros(W)
    ok = np.ones(W, dtype=np.bool_)
    en, ea_a, ea_d, shift, use_apf, any_apf, any_mlf = _lane_constants(x, c0, W)
    nbuf = x.nsteps + 1
    first = 0 if x.free0 else 1  # the first coordinate solved for
    ang_buf = np.zeros((W, nbuf if any_apf else 1))  # the delayed signals, design by design
    angr_buf = np.zeros((W, nbuf if any_apf else 1))
    len_buf = np.zeros((W, ne, nbuf if any_mlf else 1))
    lenr_buf = np.zeros((W, ne, nbuf if any_mlf else 1))
    ang_ref = np.zeros(W)
    code = np.zeros(W, dtype=np.int64)
    tfail = np.zeros(W)
    alive = np.ones(W, dtype=np.bool_)
    n_alive = W
    for n in range(x.nsteps + 1):
        for l in range(W):
            abx[l] = x.ab_x[c0 + l, n]
            abz[l] = x.ab_z[c0 + l, n]
        assemble_lanes(phi, w, act, abx, abz, cm, A, f, force, stretch, wk, tp, c0, fhr, msb, tmp, wide)
        if not x.free0:  # T1 imposed: its acceleration known, the rest solved
            for l in range(W):
                a0[l] = x.al0_t[c0 + l, n]
            for k in range(1, nq):
                for l in range(W):
                    f[k, l] -= A[k, 0, l] * a0[l]
        _cholesky_solve(A, f, first, nq, ok, wide, acc)
        if not x.free0:
            for l in range(W):
                f[0, l] = a0[l]
        # the rest of the step design by design (scalar code: the controller, the activation
        # filters and the update are cheap beside assemble_lanes, and compile faster this way)
        last = n == x.nsteps
        for l in range(W):
            if not alive[l]:
                continue
            b = c0 + l
            if not ok[l]:
                code[l] = STATUS_SINGULAR
                tfail[l] = n * x.h
                alive[l] = False
                n_alive -= 1
                continue
            if any_apf or any_mlf:  # the controllers' signals at this step
                ang, angr = _apf_angle(wk, w, x.apf_pts[b, 0], x.apf_pts[b, 1], nq, l)
                if n == 0:
                    ang_ref[l] = ang
                if use_apf[l]:
                    ang_buf[l, n] = ang - ang_ref[l]
                    angr_buf[l, n] = angr
            u_apf = 0.0
            if use_apf[l]:
                u_apf = x.ctrl[b, 0] * delayed(ang_buf[l], n, shift[l]) + x.ctrl[b, 1] * delayed(
                    angr_buf[l], n, shift[l]
                )
            if any_mlf:
                for e in range(ne):
                    len_buf[l, e, n] = stretch[e, 0, l]
                    lenr_buf[l, e, n] = stretch[e, 1, l]
            if n % x.every == 0:
                apf_angle = ang_buf[l, n] if use_apf[l] else 0.0
                _record_sample(raw, b, n // x.every, l, phi, w, f, act, force, fhr[l], apf_angle, u_apf, msb[l], ne, nt)
            if last:
                continue
            _activate(
                x.apf_on,
                x.apf_w,
                x.mlf_on,
                x.ctrl,
                x.cc,
                x.actp,
                x.h,
                b,
                l,
                n,
                u_apf,
                shift[l],
                len_buf,
                lenr_buf,
                neu,
                act,
                en[l],
                ea_a[l],
                ea_d[l],
                ne,
            )
            code[l] = _advance(x.phi0_t, x.w0_t, x.free0, x.h, b, l, n, phi, w, f, nq)
            if code[l] != STATUS_OK:
                tfail[l] = (n + 1) * x.h
                alive[l] = False
                n_alive -= 1
        if last or n_alive == 0:
            break
    for l in range(W):
        status[c0 + l, 0] = code[l]
        status[c0 + l, 1] = tfail[l]
