"""Assemble a batch of head-neck runs from settings, integrate it, and turn the states into channels.

``simulate(settings, designs)`` is the public entry (docs/headneck.md).  Designs whose settings give
the same structure (model, pulse type, controller type, duration, step, …) are integrated together
by the compiled kernel; the channels of §6 of the spec are computed afterwards from the recorded
angles, rates and angular accelerations.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numba
import numpy as np
from pydantic import ValidationError

from . import _kernel, anatomy, joints, pulses
from .settings import GROUPS, HeadneckSettings

G = 9.81
# Seated torso (sled pulses), E: a rigid trunk + arms pinned at the hip, leaning on the seat-back
# (20°, Sato 2014 rigid seat).  Hip 0.50 m below-front of T1 along the 20° line; mass of what
# rotates about the hip ≈ 0.48 × body mass (Dempster trunk + arms, part carried by the pelvis);
# CG at 45 % of hip–T1; inertia about the CG 1.0 / 1.3 kg m².  Seat-back stiffness and damping are
# chosen so that T1 meets the spec's literature-typical response in the 5.8 km/h case (check in
# tests/test_headneck.py): T1 x-acceleration peak 1.0–1.6× the sled's, 5–25 ms later; T1
# extension 3–12° at 150 ms.
TORSO = {
    "female50": {"length": 0.50, "mass": 30.0, "inertia": 1.0},
    "male50": {"length": 0.55, "mass": 37.0, "inertia": 1.3},
}
SEATBACK_ANGLE = math.radians(20.0)
SEATBACK_STIFFNESS = 5000.0  # N m/rad about the hip (E, tuned as above)
SEATBACK_DAMPING = 70.0  # N m s/rad while loading (E)
SEATBACK_REBOUND_DAMPING = 15000.0  # N m s/rad while unloading (E: foam hysteresis)
_KERNEL_LOCK = threading.Lock()  # numba's workqueue threading layer is not re-entrant
HEAD_BACK = 0.095  # m behind the head CG: back of the head (E, 50F head length ≈ 0.19 m)


class HeadneckSettingsError(ValueError):
    """Head-neck settings that cannot be run; ``errors`` lists (key path, message).  Not
    :class:`neckopt.evaluators.base.SettingsError` (an evaluator not made): these fail one run."""

    def __init__(self, errors):
        self.errors = errors
        super().__init__("; ".join(f"{'.'.join(map(str, loc))}: {msg}" for loc, msg in errors))


def validate(settings: dict) -> HeadneckSettings:
    try:
        return HeadneckSettings.model_validate(settings)
    except ValidationError as exc:
        raise HeadneckSettingsError([(tuple(e["loc"]), e["msg"]) for e in exc.errors()]) from None


def _rot(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


@dataclass
class _Design:
    """One run's arrays, before stacking into the batch."""

    s: HeadneckSettings
    geo: dict
    pulse: dict


def _geometry(s: HeadneckSettings):
    ana = anatomy.build(s.model)
    sled = s.pulse.type == "sled"
    if s.pulse.type == "t1" and s.pulse.t1_inclination is not None:
        tilt = -(float(s.pulse.t1_inclination) - ana.t1_inclination)  # more forward lean = flexion
    else:
        tilt = 0.0
    R = _rot(tilt)
    joints_xz = ana.joints @ R.T
    cg = ana.cg @ R.T
    t1c = np.zeros(2)
    if sled:
        tor = TORSO[s.model]
        up = np.array([-math.sin(SEATBACK_ANGLE), math.cos(SEATBACK_ANGLE)])  # hip -> T1, reclined
        pivot = t1c - tor["length"] * up
        torso_cg = pivot + 0.45 * tor["length"] * up
        m0, i0 = tor["mass"], tor["inertia"]
    else:
        pivot = t1c.copy()
        torso_cg = pivot.copy()
        m0, i0 = 0.0, 1.0
    P = np.vstack([pivot, joints_xz])  # proximal pivots of bodies 0..8
    L = np.diff(P, axis=0)  # (8, 2)
    cgs = np.vstack([torso_cg, cg[1:]]) - P  # (9, 2)
    m = np.r_[m0, ana.mass]
    I = np.r_[i0, ana.inertia]
    els = ana.elements
    pa = np.array([e.point_a for e in els]) @ R.T
    pb = np.array([e.point_b for e in els]) @ R.T
    ba = np.array([e.body_a for e in els])
    bb = np.array([e.body_b for e in els])
    da, db = pa - P[ba], pb - P[bb]
    l0 = np.linalg.norm(pb - pa, axis=1)
    return dict(
        anatomy=ana,
        L=L,
        cg=cgs,
        m=m,
        I=I,
        da=da,
        db=db,
        l0=l0,
        body_a=ba,
        body_b=bb,
        t1c=t1c - pivot,
        pivot=pivot,
        P=P,
        tilt=tilt,
    )


def _pulse(s: HeadneckSettings, base_dir, t):
    """Base motion on the step grid: sled acceleration (+ prescribed T1 motion relative to it)."""
    n = len(t)
    out = dict(
        ab_x=np.zeros(n), ab_z=np.zeros(n), phi0=np.zeros(n), w0=np.zeros(n), al0=np.zeros(n), sled_ax=np.zeros(n)
    )
    p = s.pulse
    if p.type == "sled":
        if p.shape == "half_sine":
            a = pulses.half_sine(t, float(p.delta_v), float(p.peak), float(p.onset))
        elif p.shape == "trapezoid":
            a = pulses.trapezoid(t, float(p.delta_v), float(p.peak), float(p.rise), float(p.onset))
        elif p.shape == "matched":
            a = pulses.matched(t, float(p.delta_v), float(p.mean), float(p.peak), float(p.onset))
        else:
            d = pulses.read_csv(pulses.file_path(base_dir, p.file), ("sled_ax",))
            a = np.interp(t, d["time"] + float(p.onset), d["sled_ax"], left=0.0, right=0.0)
        out["ab_x"] = a
        out["sled_ax"] = a
    elif p.type == "t1":
        from scipy.interpolate import CubicSpline

        d = pulses.read_csv(pulses.file_path(base_dir, p.file), ("sled_ax",), aliases={"sled_ax": ("t1_ax",)})
        a = np.interp(t, d["time"], d["sled_ax"], left=0.0, right=0.0)
        out["sled_ax"] = a
        out["ab_x"] = a.copy()
        for col, key in (("t1_x", "ab_x"), ("t1_z", "ab_z")):
            if col in d:
                out[key] = out[key] + CubicSpline(d["time"], d[col])(np.clip(t, d["time"][0], d["time"][-1]), 2)
        if "t1_rot" in d:
            sp = CubicSpline(d["time"], d["t1_rot"] - d["t1_rot"][0])
            tc = np.clip(t, d["time"][0], d["time"][-1])
            out["phi0"], out["w0"], out["al0"] = sp(tc), sp(tc, 1), sp(tc, 2)
    return out


def _muscle_arrays(s: HeadneckSettings, geo):
    els = geo["anatomy"].elements
    mu, ctrl = s.muscles, s.controller
    cc_groups = mu.cocontraction if isinstance(mu.cocontraction, dict) else {g: mu.cocontraction for g in GROUPS}
    pcsa = np.array([e.pcsa * e.out_of_plane for e in els]) * (1.0 if mu.enabled else 0.0)
    fmax = float(mu.pis) * pcsa
    dmp = float(mu.damping) * pcsa
    cc = np.array([float(cc_groups.get(e.group, 0.0)) for e in els])
    w = np.array([float(ctrl.weights.get(e.group, 1.0)) * (1.0 if e.flexor else -1.0) for e in els])
    sup = np.array([e.superficial for e in els])
    t = ctrl.type
    apf_on = np.full(len(els), t in ("apf", "combined")) | ((t == "distributed") & sup)
    mlf_on = np.full(len(els), t in ("mlf", "combined")) | ((t == "distributed") & ~sup)
    return dict(fmax=fmax, dmp=dmp, cc=cc, apf_w=w, apf_on=apf_on.astype(np.uint8), mlf_on=mlf_on.astype(np.uint8))


def _structure(s: HeadneckSettings):
    p = s.pulse
    return (
        s.model,
        p.type,
        getattr(p, "shape", None),
        s.controller.type,
        s.gravity,
        float(s.duration),
        float(s.dt),
        float(s.output_interval),
        s.head_restraint is not None,
        bool(s.implicit_joints),
        getattr(p, "t1_inclination", None) is not None,
        bool(s.joints.translation.enabled),
    )


def _balance(batch, geo_list, jp, sb, tp, nt, free0, gravity, cc_list):
    """Neutral joint angles, rest offsets of the translational joints (``tp``, in place) and the
    seat-back preload making the initial posture static (spec §2)."""
    B = len(geo_list)
    neutral = np.zeros((B, 8))
    zero = np.tile([0.0, 0, 1, 10, 1, 0, 1, 10, 1, 0, 0, 0], (8, 1)).astype(float)  # joints without moment
    for b, geo in enumerate(geo_list):
        nq = 9 + nt
        A = np.zeros((nq, nq))
        f = np.zeros(nq)
        force = np.zeros(len(geo["l0"]))
        design = _kernel.DesignInputs(
            g=batch["g"][b],
            L=geo["L"],
            cg=geo["cg"],
            m=geo["m"],
            I=geo["I"],
            jp=zero,
            body_a=geo["body_a"],
            body_b=geo["body_b"],
            da=geo["da"],
            db=geo["db"],
            l0=geo["l0"],
            fmax=batch["fmax"][b],
            dmp_area=batch["dmp"][b],
            vmax=batch["vmax"][b],
            cer=batch["cer"][b],
            ssm=batch["ssm"][b],
            free0=free0,
            tp=np.zeros((8, _kernel.N_TRANSLATION_PARAMS)) if nt else None,
        )
        _kernel.assemble(
            design,
            np.zeros(nq),
            np.zeros(nq),
            cc_list[b],
            0.0,
            0.0,
            1e-4,
            A,
            f,
            force,
            np.zeros((len(force), 2)),
            _kernel.work_array(),
        )
        need = -np.cumsum(f[1:9][::-1])[::-1]  # joint moments M_i = -sum_{k>=i} Q_k
        if gravity == "balanced":
            for j in range(8):
                neutral[b, j] = -_kernel.deflection_for(need[j], jp[b, j])
                if nt:  # springs at 0 carrying the load: k (0 - rest) = -Q
                    q_s, q_a = f[9 + 2 * j], f[10 + 2 * j]
                    k_s = tp[b, j, _kernel.TKA] if q_s > 0 else tp[b, j, _kernel.TKP]
                    tp[b, j, _kernel.TS0] = -q_s / k_s
                    tp[b, j, _kernel.TX0] = -q_a / tp[b, j, _kernel.TKX]
            m1 = need[0]
        else:
            m1 = 0.0
        if free0:
            msb = m1 - f[0]  # seat-back moment needed on the torso
            sb[b, 2] = max(0.0, -msb / sb[b, 0])
    return neutral


def translation_parameters(s: HeadneckSettings):
    """The kernel's (8, N_TRANSLATION_PARAMS) translational-joint parameters (rest offsets 0;
    :func:`_balance` sets them), or zeros when the joints are pins."""
    t = s.joints.translation
    out = np.zeros((8, _kernel.N_TRANSLATION_PARAMS))
    if not t.enabled:
        return out
    scale = joints.FEMALE_MOMENT_SCALE if s.model == "female50" else 1.0
    ka, kp, kx = (
        scale * float(v) for v in (t.shear_stiffness_anterior, t.shear_stiffness_posterior, t.axial_stiffness)
    )
    tau = float(t.damping_time) * float(s.joints.damping_scale)
    out[:, _kernel.TKA], out[:, _kernel.TKP], out[:, _kernel.TKX] = ka, kp, kx
    out[:, _kernel.TCS], out[:, _kernel.TCX] = tau * 0.5 * (ka + kp), tau * kx
    return out


def joint_parameters(s: HeadneckSettings):
    """The kernel's (8, N_JOINT_PARAMS) joint parameters of validated settings ``s``, C7–T1 … C0–C1."""
    j = s.joints
    return joints.parameters(
        s.model, float(j.stiffness_scale), float(j.damping_scale), j.failure_moment.as_dict(), float(j.failure_reach)
    )


def _or(value, default):
    return float(default if value is None else value)


def _run_group(items):
    """Integrate designs of one structure; returns the output times and per design (status, reason,
    channels, scalars)."""
    s0 = items[0].s
    h = float(s0.dt)
    nsteps = int(round(float(s0.duration) / h))
    every = max(1, int(round(float(s0.output_interval) / h)))
    t_step = np.arange(nsteps + 1) * h
    free0 = s0.pulse.type == "sled"
    B = len(items)
    geos = [it.geo for it in items]
    ne = len(geos[0]["l0"])
    mus = [_muscle_arrays(it.s, it.geo) for it in items]
    batch = {
        "g": np.array([0.0 if it.s.gravity == "off" else G for it in items]),
        "fmax": np.array([m["fmax"] for m in mus]),
        "dmp": np.array([m["dmp"] for m in mus]),
        "vmax": np.array([float(it.s.muscles.vmax) for it in items]),
        "cer": np.array([float(it.s.muscles.cer) for it in items]),
        "ssm": np.array([float(it.s.muscles.ssm) for it in items]),
    }
    jp = np.array([joint_parameters(it.s) for it in items])
    sb = np.array(
        [
            [
                _or(it.s.torso.seatback_stiffness, SEATBACK_STIFFNESS),
                _or(it.s.torso.seatback_damping, SEATBACK_DAMPING),
                0.0,
                _or(it.s.torso.seatback_rebound_damping, SEATBACK_REBOUND_DAMPING),
            ]
            for it in items
        ]
    )
    cc = np.array([m["cc"] for m in mus])
    tp = np.array([translation_parameters(it.s) for it in items])
    nt = 2 * _kernel.NJ if s0.joints.translation.enabled else 0
    neutral = _balance(batch, geos, jp, sb, tp, nt, free0, s0.gravity, cc)
    hr = np.zeros((B, 5))
    if s0.head_restraint is not None:
        for b, it in enumerate(items):
            r = it.s.head_restraint
            geo = it.geo
            d_head = geo["cg"][8] + np.array([-HEAD_BACK, float(r.height)])  # from C0–C1, head frame
            x0 = geo["P"][8][0] + d_head[0] - geo["P"][0][0]
            hr[b] = [x0 - float(r.distance), float(r.stiffness), float(r.damping), d_head[0], d_head[1]]
    ctrl = np.array(
        [
            [
                float(it.s.controller.kp),
                float(it.s.controller.kd),
                float(it.s.controller.delay),
                float(it.s.controller.kp_mlf),
                float(it.s.controller.kd_mlf),
            ]
            for it in items
        ]
    )
    actp = np.array(
        [[float(it.s.activation.tne), float(it.s.activation.tna_a), float(it.s.activation.tna_d)] for it in items]
    )
    pl = [it.pulse for it in items]
    nout = nsteps // every + 1
    raw = np.zeros((B, nout, _kernel.RAW_FIXED + 2 * ne + 3 * nt))
    status = np.zeros((B, 2))
    phi_init = np.zeros((B, 9))
    phi_init[:, 8] = [float(it.s.initial_extension) for it in items]
    x = _kernel_inputs(
        geos,
        jp,
        neutral,
        sb,
        tp if nt else None,
        batch,
        cc,
        mus,
        ctrl,
        actp,
        s0,
        hr,
        pl,
        free0,
        phi_init,
        h=h,
        nsteps=nsteps,
        every=every,
    )
    with _KERNEL_LOCK:
        _integrate(x, raw, status)
    t_out = t_step[::every][:nout]
    return t_out, _collect(items, t_out, raw, status, jp, neutral, tp, every, nout)


def _integrate(x, raw, status):
    """The kernel over the batch ``x`` (:class:`_kernel.KernelInputs`): contiguous slices of its
    designs on ``numba``'s thread count of threads (the kernel releases the GIL), the designs of a
    slice advanced together as the lanes of one state (a slice of one design by the one-lane
    kernel)."""
    B = x.L.shape[0]
    n = max(1, min(B, int(numba.config.NUMBA_NUM_THREADS)))
    run = lambda b0, b1: _kernel.integrate(x, raw, status, b0, b1, True if b1 - b0 > 1 else None)
    if n == 1:
        run(0, B)
        return
    cuts = np.linspace(0, B, n + 1).astype(int)
    with ThreadPoolExecutor(n) as pool:
        list(pool.map(lambda ab: run(int(ab[0]), int(ab[1])), zip(cuts[:-1], cuts[1:])))


def _kernel_inputs(
    geos, jp, neutral, sb, tp, batch, cc, mus, ctrl, actp, s0, hr, pl, free0, phi_init, *, h, nsteps, every
):
    """The batch as the kernel reads it (:class:`_kernel.KernelInputs`), from the designs'
    geometries, muscle arrays and pulses; ``h`` the time step (s), ``nsteps`` the steps,
    ``every`` the steps between recorded samples."""
    return _kernel.KernelInputs(
        L=np.array([g["L"] for g in geos]),
        cg=np.array([g["cg"] for g in geos]),
        m=np.array([g["m"] for g in geos]),
        I=np.array([g["I"] for g in geos]),
        jp=jp,
        neutral=neutral,
        sb=sb,
        tp=tp,
        body_a=geos[0]["body_a"],
        body_b=geos[0]["body_b"],
        da=np.array([g["da"] for g in geos]),
        db=np.array([g["db"] for g in geos]),
        l0=np.array([g["l0"] for g in geos]),
        fmax=batch["fmax"],
        dmp_area=batch["dmp"],
        vmax=batch["vmax"],
        cer=batch["cer"],
        ssm=batch["ssm"],
        cc=cc,
        apf_w=np.array([m["apf_w"] for m in mus]),
        apf_on=np.array([m["apf_on"] for m in mus]),
        mlf_on=np.array([m["mlf_on"] for m in mus]),
        ctrl=ctrl,
        actp=actp,
        g=batch["g"],
        hr_on=s0.head_restraint is not None,
        hr=hr,
        ab_x=np.array([p["ab_x"] for p in pl]),
        ab_z=np.array([p["ab_z"] for p in pl]),
        phi0_t=np.array([p["phi0"] for p in pl]),
        w0_t=np.array([p["w0"] for p in pl]),
        al0_t=np.array([p["al0"] for p in pl]),
        apf_pts=np.array([g["t1c"] for g in geos]),
        free0=free0,
        implicit_joints=bool(s0.implicit_joints),
        h=h,
        nsteps=nsteps,
        every=every,
        phi_init=phi_init,
    )


def _collect(items, t_out, raw, status, jp, neutral, tp, every, nout):
    out = [None] * len(items)
    done = []
    for b in range(len(items)):
        code, tfail = int(status[b, 0]), float(status[b, 1])
        if code:
            why = {
                _kernel.STATUS_NOT_FINITE: "the state became non-finite (NaN or inf)",
                _kernel.STATUS_RUNAWAY_ANGLE: "a joint rotated beyond 1.5 rad (runaway angles)",
                _kernel.STATUS_SINGULAR: "the mass matrix became singular",
                _kernel.STATUS_RUNAWAY_TRANSLATION: (
                    f"a joint translated beyond {1000 * _kernel.RUNAWAY_TRANSLATION:.0f} mm (runaway)"
                ),
            }[code]
            out[b] = ("failed", f"diverged at t = {tfail:.4f} s: {why}", {}, {})
        else:
            done.append(b)
    if done:
        pick = (lambda x: x) if len(done) == len(items) else (lambda x: x[done])
        found = channels(
            [items[b].s for b in done],
            [items[b].geo for b in done],
            t_out,
            pick(raw),
            [{k: v[::every][:nout] for k, v in items[b].pulse.items()} for b in done],
            pick(jp),
            pick(neutral),
            pick(tp),
        )
        for b, (ch, sc) in zip(done, found):
            out[b] = ("ok", "", ch, sc)
    return out


#: "late" oscillation: after 150 ms, the window of the thesis' Figs 4.13–4.14 and check 10 (s)
LATE_OSCILLATION_FROM = 0.150
#: an activation at or above this counts as saturated (the controller's command clipped at 1)
SATURATED = 0.99


def joint_forces(geo, raw, pulse, g=G):
    """(shear, axial) forces (N, (n, 8)) the joints' pins carry per recorded sample
    (:func:`_kernel.pin_forces`; what translational joints would bear)."""
    ne = len(geo["l0"])
    base = np.ascontiguousarray(np.stack([pulse["ab_x"], pulse["ab_z"]], axis=1), dtype=float)
    return _kernel.pin_forces(
        np.ascontiguousarray(raw[:, _kernel.RAW_PHI : _kernel.RAW_PHI + _kernel.NB]),
        np.ascontiguousarray(raw[:, _kernel.RAW_OMEGA : _kernel.RAW_OMEGA + _kernel.NB]),
        np.ascontiguousarray(raw[:, _kernel.RAW_ALPHA : _kernel.RAW_ALPHA + _kernel.NB]),
        base,
        geo["L"],
        geo["cg"],
        geo["m"],
        geo["body_a"],
        geo["body_b"],
        geo["da"],
        geo["db"],
        np.ascontiguousarray(raw[:, _kernel.RAW_FIXED + ne : _kernel.RAW_FIXED + 2 * ne]),
        np.ascontiguousarray(raw[:, _kernel.RAW_HR_FORCE]),
        float(g),
    )


def channels(ss, geos, t, raw, pulses, jp=None, neutral=None, tp=None):
    """Histories (name -> y on ``t``) and scalars of B runs from their recorded raw states, a
    (histories, scalars) per run: ``ss``, ``geos``, ``pulses`` a list each, ``raw`` (B, n, columns),
    ``jp`` (B, 8, N_JOINT_PARAMS), ``neutral`` (B, 8), ``tp`` (B, 8, N_TRANSLATION_PARAMS).  The
    histories are computed for every run in one array operation each (a run's channels cost about
    as much as its kernel when computed one by one), with each operation's inner layout as it is
    for one run, so a run's numbers do not depend on the runs beside it."""
    from ..metrics.signals import cfc_filter

    B, n = raw.shape[0], raw.shape[1]
    ne = len(geos[0]["l0"])
    stacked = lambda key: np.array([g[key] for g in geos])
    base = np.array([np.stack([p["ab_x"], p["ab_z"]], axis=1).astype(float) for p in pulses])
    chain = _Chain({"L": stacked("L"), "l0": geos[0]["l0"]}, raw, base)
    phi, w = chain.phi, chain.w
    c, sn = chain.cos, chain.sin
    cg = stacked("cg")
    head, _, a_head = chain.point(8, cg[:, 8])
    oc, a_oc = chain.pos[8], chain.acc[8]  # the C0–C1 joint is the head's pivot
    t1, _, a_t1 = chain.point(0, stacked("t1c"))
    rel = lambda x: x - x[..., :1]
    link = oc - t1  # the neck link T1 centre -> C0–C1 (Sato 2014)
    link_angle = np.unwrap(np.arctan2(-link[..., 0], link[..., 1]))
    ch = {
        "head_cg_x": rel(head[..., 0]),
        "head_cg_z": rel(head[..., 1]),
        "head_cg_x_rel_t1": rel(head[..., 0] - t1[..., 0]),
        "head_cg_z_rel_t1": rel(head[..., 1] - t1[..., 1]),
        "oc_x_rel_t1": rel(oc[..., 0] - t1[..., 0]),
        "oc_z_rel_t1": rel(oc[..., 1] - t1[..., 1]),
        "head_rot_rel_t1": rel(phi[..., 8] - phi[..., 0]),
        "neck_link_rot_y": rel(link_angle),
        "head_rot_rel_link": rel(phi[..., 8] - link_angle),
        "link_rot_rel_t1": rel(link_angle - phi[..., 0]),
        "t1_x": rel(t1[..., 0]),
        "t1_z": rel(t1[..., 1]),
        "head_cg_ax": a_head[..., 0],
        "head_cg_ax_local": a_head[..., 0] * c[..., 8] + a_head[..., 1] * sn[..., 8],
        "oc_ax": a_oc[..., 0],
        "t1_ax": a_t1[..., 0],
        "sled_ax": np.array([p["sled_ax"] for p in pulses]),
        "hr_force": raw[..., _kernel.RAW_HR_FORCE],
        "apf_angle": raw[..., _kernel.RAW_APF_ANGLE],
        "apf_u": raw[..., _kernel.RAW_APF_U],
        "seatback_moment": raw[..., _kernel.RAW_SEATBACK_MOMENT],
    }
    for k, nm in enumerate(anatomy.BODIES):
        ch[f"{nm}_rot_y"] = rel(phi[..., k])
        ch[f"{nm}_rot_vel_y"] = w[..., k]
        if 0 < k < 8:  # the vertebrae C7 … C1
            ch[f"{nm}_rot_rel_t1"] = rel(phi[..., k] - phi[..., 0])
    for j, nm in enumerate(joints.LEVELS):
        ch[nm] = rel(phi[..., j + 1] - phi[..., j])
    failure_ratio = [0.0] * B
    if jp is not None:
        for j, nm in enumerate(joints.LEVELS):
            d = phi[..., j + 1] - phi[..., j] - neutral[:, j, None]
            spring = np.array([_kernel.joint_moments(np.ascontiguousarray(d[b]), jp[b, j]) for b in range(B)])
            ch[f"{nm}_moment"] = spring - jp[:, j, _kernel.JC, None] * (w[..., j + 1] - w[..., j])
            limit = np.where(d >= 0.0, jp[:, j, _kernel.JLE, None], jp[:, j, _kernel.JLF, None])
            ratio = np.max(np.abs(spring) / limit, axis=-1)
            failure_ratio = [max(r, float(x)) for r, x in zip(failure_ratio, ratio)]
    trans = _translations(geos[0], raw)
    if trans is None:  # pins: the force from Newton's law
        forces = [joint_forces(geos[b], raw[b], pulses[b], G if ss[b].gravity != "off" else 0.0) for b in range(B)]
        moved = np.zeros((B, n, 16))
    else:  # discs: the springs' and dampers' force
        forces = [
            translational_forces([x[b] for x in trans], translation_parameters(ss[b]) if tp is None else tp[b])
            for b in range(B)
        ]
        moved = trans[0]
    shear, axial = np.array([f[0] for f in forces]), np.array([f[1] for f in forces])
    for j, nm in enumerate(joints.LEVELS):
        ch[f"{nm}_shear_force"], ch[f"{nm}_axial_force"] = shear[..., j], axial[..., j]
        ch[f"{nm}_shear"], ch[f"{nm}_axial"] = rel(moved[..., 2 * j]), rel(moved[..., 2 * j + 1])
    for e, el in enumerate(geos[0]["anatomy"].elements):
        ch[f"act_{el.name}"] = raw[..., _kernel.RAW_FIXED + e]
        ch[f"force_{el.name}"] = raw[..., _kernel.RAW_FIXED + ne + e]
    filtered = None
    if n > 1:  # NIC's CFC 60 of both accelerations, every run at once
        dt = float(np.median(np.diff(t)))
        filtered = cfc_filter(ch["head_cg_ax"], dt, 60), cfc_filter(ch["t1_ax"], dt, 60)
    out = []
    for b in range(B):
        chb = {k: v[b] for k, v in ch.items()}
        out.append(
            _scalars(
                ss[b],
                geos[b],
                t,
                raw[b],
                chb,
                w[b],
                shear[b],
                failure_ratio[b] if jp is not None else None,
                None if filtered is None else (filtered[0][b], filtered[1][b]),
            )
        )
    return out


def _scalars(s, geo, t, raw, ch, w, shear, failure_ratio, filtered):
    """One run's NIC history and scalars from its channels (``filtered``: its CFC 60 head and T1
    accelerations, or None to filter here); returns (histories, scalars)."""
    from ..metrics import nic as nic_fn

    ne = len(geo["l0"])
    contact = np.flatnonzero(raw[:, _kernel.RAW_HR_FORCE] > 0)
    duration = float(t[-1])
    hr_start = float(t[contact[0]]) if len(contact) else duration
    hr_end = float(t[contact[-1]]) if len(contact) else duration
    first_end = hr_end
    if len(contact):
        gaps = np.flatnonzero(np.diff(contact) > 1)  # where the first contact's samples end
        first_end = float(t[contact[gaps[0]]]) if len(gaps) else hr_end
    a_head, a_t1, cfc = (ch["head_cg_ax"], ch["t1_ax"], 60) if filtered is None else (*filtered, None)
    nic_hist, nic_max = nic_fn(t, a_head, a_t1, t_end=hr_end if len(contact) else None, cfc=cfc)
    ch["nic"] = nic_hist
    i, k = int(np.argmin(ch["head_cg_x_rel_t1"])), int(np.argmin(ch["oc_x_rel_t1"]))
    head_link, link_t1 = float(ch["head_rot_rel_link"][k]), float(ch["link_rot_rel_t1"][k])
    sc = {
        "nic_max": nic_max,
        "head_rot_max": float(np.max(ch["head_rot_rel_t1"])),
        "retraction_max": float(-ch["head_cg_x_rel_t1"][i]),
        "retraction_time": float(t[i]),
        "oc_retraction_time": float(t[k]),
        "head_rot_rel_link_at_oc_retraction": head_link,
        "link_rot_rel_t1_at_oc_retraction": link_t1,
        "s_shape_margin": min(-head_link, link_t1),
    }
    sc["joint_shear_force_max"] = float(np.abs(shear).max())
    if failure_ratio is not None:
        sc["joint_moment_failure_ratio"] = failure_ratio
    sc.update(_activation_levels(geo["anatomy"].elements, t, raw[:, _kernel.RAW_FIXED : _kernel.RAW_FIXED + ne]))
    late = t > LATE_OSCILLATION_FROM
    v = np.concatenate([w[late, anatomy.BODIES.index(b)] for b in ("c4", "c5", "c6", "c7")])
    sc["c4_c7_rot_vel_rms_late"] = float(np.sqrt(np.mean(v**2))) if v.size else float("nan")
    if s.head_restraint is not None:
        sc["hr_contact_start"], sc["hr_contact_end"] = hr_start, hr_end
        sc["hr_first_contact_end"] = first_end
    if s.channels is not None:
        ch = {k: ch[k] for k in s.channels}
    return ch, sc


def _activation_levels(elements, t, act):
    """Per side (flexors, extensors): the largest activation of any element, and how long (s)
    at least one element is saturated — near bang-bang control shows as long saturation."""
    out = {}
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    for side, flexor in (("flexor", True), ("extensor", False)):
        a = act[:, [el.flexor == flexor for el in elements]]
        out[f"{side}_activation_max"] = float(a.max()) if a.size else 0.0
        out[f"{side}_saturated_time"] = float(np.count_nonzero((a >= SATURATED).any(axis=1))) * dt
    return out


def _translations(geo, raw):
    """(translations, rates, accelerations), each (..., n, 16) with the shear and axial coordinate
    of every joint, from a run's raw record (..., n, columns); None when its joints are pins."""
    start = _kernel.RAW_FIXED + 2 * len(geo["l0"])
    nt = (raw.shape[-1] - start) // 3
    if nt == 0:
        return None
    return (
        raw[..., start : start + nt],
        raw[..., start + nt : start + 2 * nt],
        raw[..., start + 2 * nt : start + 3 * nt],
    )


def _segment_axes(L):
    """Unit vectors (t along the segment, n anterior) of a body-frame segment vector, or of each
    of a stack of them (B, 2)."""
    if L.ndim > 1:
        axes = [_segment_axes(v) for v in L]
        return np.array([a for a, _ in axes]), np.array([b for _, b in axes])
    t = L / np.linalg.norm(L)
    return t, np.array([t[1], -t[0]])


class _Chain:
    """Positions (from body 0's pivot, sled frame), velocities and inertial accelerations of the
    chain's pivots for every recorded sample; ``point`` adds a point fixed on a body.  With
    translational joints each segment vector is ``L_k + s n_k + a t_k`` and moves with them.
    ``raw`` is one run's record (n, columns), or B runs' (B, n, columns) with ``geo["L"]``
    (B, 9, 2) and ``base_acc`` (B, n, 2)."""

    def __init__(self, geo, raw, base_acc=None):
        nb = _kernel.NB
        self.phi = raw[..., _kernel.RAW_PHI : _kernel.RAW_PHI + nb]
        self.w = raw[..., _kernel.RAW_OMEGA : _kernel.RAW_OMEGA + nb]
        self.al = raw[..., _kernel.RAW_ALPHA : _kernel.RAW_ALPHA + nb]
        self.cos, self.sin = np.cos(self.phi), np.sin(self.phi)
        self._runs = raw.ndim - 2  # 0 for one run, 1 for a stack of runs
        shape = raw.shape[:-1] + (2,)
        pos, vel = np.zeros(shape), np.zeros(shape)
        acc = np.zeros(shape) if base_acc is None else base_acc
        trans = _translations(geo, raw)
        L = np.asarray(geo["L"])
        self.pos, self.vel, self.acc = [], [], []
        for k in range(9):
            self.pos.append(pos)
            self.vel.append(vel)
            self.acc.append(acc)
            if k < 8:
                if trans is None:
                    rl = self.rot(L[..., k, :], k)
                    v, a_t, a_n = self._moving(rl, k)
                else:
                    (q, qd, qdd), (t, nn) = trans, _segment_axes(L[..., k, :])
                    t, nn = t[..., None, :], nn[..., None, :]  # against every sample
                    along = lambda x: x[..., [2 * k]] * nn + x[..., [2 * k + 1]] * t
                    rl = self.rot(L[..., k, None, :] + along(q), k)
                    rd, rdd = self.rot(along(qd), k), self.rot(along(qdd), k)
                    v, a_t, a_n = self._moving(rl, k)
                    v = v + rd
                    a_n = a_n + 2.0 * self.w[..., [k]] * np.stack([-rd[..., 1], rd[..., 0]], axis=-1) + rdd
                pos, vel, acc = pos + rl, vel + v, acc + a_t + a_n

    def rot(self, v, k):
        """R(phi_k) v for every sample (v one vector per run, or one per sample)."""
        c, s = self.cos[..., k], self.sin[..., k]
        if v.ndim == self._runs + 1 and self._runs:  # one vector per run: against every sample
            v = v[:, None, :]
        return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)

    def _moving(self, r, k):
        """Velocity and the two acceleration parts of a body-fixed vector r of body k."""
        perp = np.stack([-r[..., 1], r[..., 0]], axis=-1)
        return perp * self.w[..., [k]], perp * self.al[..., [k]], -r * self.w[..., [k]] ** 2

    def point(self, k, d):
        r = self.rot(d, k)
        v, a_t, a_n = self._moving(r, k)
        return self.pos[k] + r, self.vel[k] + v, self.acc[k] + a_t + a_n


def translational_forces(raw_trans, tp):
    """(shear, axial) forces (N, (n, 8)) of the translational joints' springs and dampers at each
    recorded state: shear + = pushing the upper body anteriorly, axial + = compression (the
    signs of :func:`joint_forces`), and their energies (J, (n,))."""
    q, qd, _ = raw_trans
    ds, da = q[:, 0::2] - tp[:, _kernel.TS0], q[:, 1::2] - tp[:, _kernel.TX0]
    ks = np.where(ds > 0, tp[:, _kernel.TKA], tp[:, _kernel.TKP])
    shear = -(ks * ds + tp[:, _kernel.TCS] * qd[:, 0::2])
    axial = -(tp[:, _kernel.TKX] * da + tp[:, _kernel.TCX] * qd[:, 1::2])
    energy = 0.5 * (ks * ds**2 + tp[:, _kernel.TKX] * da**2).sum(axis=1)
    return shear, axial, energy


def energy(s: HeadneckSettings, geo, raw, jp, neutral, g=G, tp=None):
    """Kinetic + gravitational + joint-spring energy (J) of each recorded sample (no pulse)."""
    chain = _Chain(geo, raw)
    E = np.zeros(len(raw))
    for k in range(9):
        pc, vc, _ = chain.point(k, geo["cg"][k])
        E += 0.5 * geo["m"][k] * (vc**2).sum(1) + 0.5 * geo["I"][k] * chain.w[:, k] ** 2 + geo["m"][k] * g * pc[:, 1]
    for j in range(8):
        d = chain.phi[:, j + 1] - chain.phi[:, j] - neutral[j]
        E += np.array([_kernel.joint_energy(float(x), jp[j]) for x in d])
    trans = _translations(geo, raw)
    if trans is not None:
        E += translational_forces(trans, translation_parameters(s) if tp is None else tp)[2]
    return E


def prepare(settings: dict, designs, constants=None):
    """Substitute placeholders and validate per design; one _Design or the error per design."""
    from ..placeholders import substitute

    out = []
    for d in designs:
        values = {**(constants or {}), **d}
        try:
            s = validate(substitute(settings, values))
            out.append(_Design(s, _geometry(s), None))
        except (HeadneckSettingsError, KeyError, ValueError) as exc:
            out.append(exc)
    return out


@dataclass
class Simulation:
    """One simulated event: status (``ok`` / ``failed``), why it failed, scalars, histories
    ``{name: (t, y)}`` (SI) and the wall time (s); the evaluator turns it into a run result."""

    status: str
    message: str = ""
    scalars: dict = field(default_factory=dict)
    histories: dict = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def simulate(settings: dict, designs=None, constants=None, base_dir=None):
    """Run the model for each design (dicts of placeholder values); one :class:`Simulation` per
    design.  ``settings`` is the study's ``evaluator`` block as a dict (``type`` optional)."""
    designs = [{}] if designs is None else list(designs)
    settings = {k: v for k, v in dict(settings).items()}
    settings.setdefault("type", "headneck")
    items = prepare(settings, designs, constants)
    results: list = [None] * len(designs)
    groups: dict = {}
    for i, it in enumerate(items):
        if isinstance(it, Exception):
            results[i] = Simulation("failed", f"invalid settings: {it}")
            continue
        try:
            h = float(it.s.dt)
            t = np.arange(int(round(float(it.s.duration) / h)) + 1) * h
            it.pulse = _pulse(it.s, base_dir, t)
        except ValueError as exc:
            results[i] = Simulation("failed", str(exc))
            continue
        groups.setdefault(_structure(it.s), []).append(i)
    for idx in groups.values():
        t0 = time.perf_counter()
        t_out, outs = _run_group([items[i] for i in idx])
        wall = (time.perf_counter() - t0) / len(idx)
        for i, (status, msg, ch, sc) in zip(idx, outs):
            results[i] = Simulation(status, msg, sc, {k: (t_out, v) for k, v in ch.items()}, wall)
    return results


def isometric_moments(model: str = "female50", pis: float = 5e5):
    """Moments (N m, + = extension) about each joint (C7–T1 … C0–C1) of all extensor and of all
    flexor elements at full activation and optimal length, in the seated posture (check 9)."""
    ana = anatomy.build(model)
    P = ana.joints
    ext, flex = np.zeros(8), np.zeros(8)
    for e in ana.elements:
        F = pis * e.pcsa * e.out_of_plane
        u = (e.point_a - e.point_b) / np.linalg.norm(e.point_a - e.point_b)
        for j in range(8):
            if e.body_a <= j < e.body_b:  # joint j joins body j and j + 1
                r = e.point_b - P[j]
                mom = r[0] * F * u[1] - r[1] * F * u[0]
                (flex if e.flexor else ext)[j] += mom
    return ext, flex
