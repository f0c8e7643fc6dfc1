"""The built-in head-neck simulator: the ten checks of headneck-simulator.md §7, and its plumbing."""

import math
import re

import numpy as np
import pytest

from neckopt.headneck import _kernel, joints, model, pulses, validation
from neckopt.headneck.model import simulate
from neckopt.headneck.settings import PRESETS

SLED_58 = {"type": "sled", "delta_v": 1.61, "peak": 42.0}  # Sato 2014 5.8 km/h, 42 m/s²
ACTIVE = {"preset": "apf_pde"}  # APF + PDE + co-contraction: the shipped active female model


def _raw(settings):
    """Run one design through the internals; returns (settings, geometry, raw states, joint params, neutral)."""
    s = model.validate({"type": "headneck", **settings})
    it = model._Design(s, model._geometry(s), None)
    h = float(s.dt)
    it.pulse = model._pulse(s, None, np.arange(int(round(float(s.duration) / h)) + 1) * h)
    cap = {}
    orig = model.channels

    def spy(ss, geos, t, raw, pulses, jp=None, neutral=None, tp=None):
        cap.update(raw=raw[0].copy(), jp=jp[0], neutral=neutral[0], t=t, tp=tp[0])
        return orig(ss, geos, t, raw, pulses, jp, neutral, tp)

    model.channels = spy
    try:
        assert model._run_group([it])[1][0][0] == "ok"
    finally:
        model.channels = orig
    return s, it.geo, cap


@pytest.fixture(scope="module")
def sled_runs():
    """Passive (PSV) and APF + PDE + co-contraction, female50, 5.8 km/h sled, 0.3 s."""
    base = {"pulse": SLED_58, "duration": 0.3}
    psv, act = simulate(base, [{}]), simulate({**base, **ACTIVE}, [{}])
    assert psv[0].ok and act[0].ok
    return psv[0], act[0]


# 1 -------------------------------------------------------------------------------------------
DISCS = {"translation": {"enabled": True}}  # translational joints (shear and axial springs)


def _design(geo, jp, fmax, dmp_area, *, vmax=10.0, cer=6.0, ssm=0.375, g=0.0, **bodies):
    """The one-design input of ``_kernel.assemble`` from ``model._geometry``'s bodies and muscle
    elements (``bodies``: L, cg, m, I in their place), the joint laws ``jp`` and the muscles'."""
    parts = {k: geo[k] for k in ("L", "cg", "m", "I", "body_a", "body_b", "da", "db", "l0")}
    return _kernel.DesignInputs(
        g=g, jp=jp, fmax=fmax, dmp_area=dmp_area, vmax=vmax, cer=cer, ssm=ssm, **{**parts, **bodies}
    )


@pytest.mark.parametrize("joint", ["pins", "discs"])
def test_energy_is_conserved_without_damping(joint):
    """Kinetic + gravitational + spring energy, summed in numpy from the recorded states, stays
    constant when nothing dissipates: the equations of motion, with or without the sixteen
    translational coordinates, are those of a conservative system."""
    dt = 5e-5
    s, geo, cap = _raw(
        {
            "gravity": "on",
            "muscles": {"enabled": False},
            "implicit_joints": False,
            "joints": {"damping_scale": 0.0, **(DISCS if joint == "discs" else {})},
            "initial_extension": 0.2,
            "dt": dt,
            "output_interval": dt,
        }
    )
    E = model.energy(s, geo, cap["raw"], cap["jp"], cap["neutral"], tp=cap["tp"])
    ke = model.energy(s, geo, cap["raw"], cap["jp"], cap["neutral"], g=0.0, tp=cap["tp"]) - np.array(
        [
            sum(_kernel.joint_energy(float(d), cap["jp"][j]) for j, d in enumerate(r[1:9] - r[0:8] - cap["neutral"]))
            for r in cap["raw"][:, :9]
        ]
    )
    if joint == "discs":
        trans = model._translations(geo, cap["raw"])
        ke -= model.translational_forces(trans, cap["tp"])[2]
        assert np.abs(trans[0]).max() > 1e-5  # the discs really deflect
    drift = np.abs(E - E[0]).max()
    assert ke.max() > 0.05  # the head really swings
    assert drift < 0.01 * ke.max(), (drift, ke.max())
    assert drift < 0.001 * abs(E[0]), (drift, E[0])


def test_discs_mass_matrix_and_velocity_terms_are_the_lagrangians():
    """With the sixteen translational coordinates, the kernel's mass matrix equals
    sum m J^T J + I over Jacobians of the CG positions by central differences, and its
    generalised forces equal -sum m J^T (dJ/dt q' + a_base - g) (Kane's equations; the chain
    written out here independently: pivot_k+1 = pivot_k + R(phi_k) (L_k + s n_k + a t_k))."""
    s = model.validate({"type": "headneck", "muscles": {"enabled": False}, "joints": DISCS})
    geo = model._geometry(s)
    L, cg, m, I = geo["L"], geo["cg"], geo["m"], geo["I"]
    nb, nq = 9, _kernel.NQ

    def rot(a):
        return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

    def cg_positions(q):
        out, pivot = [], np.zeros(2)
        for k in range(nb):
            out.append(pivot + rot(q[k]) @ cg[k])
            if k < nb - 1:
                t = L[k] / np.linalg.norm(L[k])
                pivot = pivot + rot(q[k]) @ (L[k] + q[nb + 2 * k] * np.array([t[1], -t[0]]) + q[nb + 2 * k + 1] * t)
        return np.array(out)

    def jacobian(q, eps=1e-7):
        return np.stack(
            [(cg_positions(q + eps * e) - cg_positions(q - eps * e)) / (2 * eps) for e in np.eye(nq)], axis=2
        )

    rng = np.random.default_rng(1)
    q, w = np.r_[rng.normal(0, 0.3, nb), rng.normal(0, 0.003, nq - nb)], rng.normal(0, 2.0, nq)
    ab, g = np.array([30.0, -5.0]), 9.81
    J = jacobian(q)
    velocity = lambda qq: np.einsum("ixa,a->ix", jacobian(qq), w)  # J(q) q'
    bias = (velocity(q + 1e-6 * w) - velocity(q - 1e-6 * w)) / 2e-6  # dJ/dt q'

    M = np.einsum("i,ixa,ixb->ab", m, J, J) + np.diag(np.r_[I, np.zeros(nq - nb)])
    f_ref = -np.einsum("i,ixa,ix->a", m, J, bias + ab + [0.0, g])
    A, f, ne = np.zeros((nq, nq)), np.zeros(nq), len(geo["l0"])
    free = np.tile([0.0, 0, 1, 10, 1, 0, 1, 10, 1, 0, 0, 0], (8, 1)).astype(float)  # joints without moment
    design = _design(geo, free, np.zeros(ne), np.zeros(ne), g=g, L=L, cg=cg, m=m, I=I)
    design = design._replace(tp=np.zeros((8, _kernel.N_TRANSLATION_PARAMS)))
    _kernel.assemble(
        design, q, w, np.zeros(ne), ab[0], ab[1], 1e-4, A, f, np.zeros(ne), np.zeros((ne, 2)), _kernel.work_array()
    )
    np.testing.assert_allclose(A, M, atol=1e-7 * np.abs(M).max())
    np.testing.assert_allclose(f, f_ref, atol=1e-5 * np.abs(f_ref).max())


def test_every_kernel_input_is_read_by_the_compiled_kernel():
    """Each field of KernelInputs is read by the kernel, as ``x.<field>`` or through the chunk's
    ChunkModel, whose every field assemble_lanes reads as ``cm.<field>`` (a field added but never
    used fails here); and the model builds every field by name."""
    import inspect

    fields = set(_kernel.KernelInputs._fields)
    source = inspect.getsource(_kernel)
    chunk = set(_kernel.ChunkModel._fields)
    assert chunk - fields == set(), "ChunkModel fields that are not KernelInputs fields"
    assert chunk - set(re.findall(r"\bcm\.(\w+)", source)) == set(), "ChunkModel fields never read"
    read = set(re.findall(r"\bx\.(\w+)", source)) | chunk
    assert fields - read == set(), "KernelInputs fields the kernel never reads"
    built = set(re.findall(r"^\s+(\w+)=", inspect.getsource(model._kernel_inputs), re.M))
    assert built == fields


# 2 -------------------------------------------------------------------------------------------
def test_one_link_oscillates_at_sqrt_k_over_i():
    """Only the top body moves (the others are massless, welded by stiff joints) on a linear
    spring: the period matches 2 pi sqrt(I/k) within 1 %."""
    k_spring, inertia = 2.0, 0.02
    h, nsteps = 1e-4, 20000
    B = 1
    L = np.zeros((B, 8, 2))
    cg = np.zeros((B, 9, 2))
    m = np.zeros((B, 9))
    I = np.full((B, 9), 1e-7)
    I[0, 8] = inertia
    jp = np.tile([1e3, 0.0, 1.0, 10.0, 1.0, 0.0, 1.0, 10.0, 1.0, 0.0], (B, 8, 1)).astype(float)
    jp[0, 7, 0] = k_spring
    ne = 1
    z = np.zeros((B, nsteps + 1))
    raw = np.zeros((B, nsteps + 1, _kernel.RAW_FIXED + 2 * ne))
    status = np.zeros((B, 2))
    phi_init = np.zeros((B, 9))
    phi_init[0, 8] = 0.1
    x = _kernel.KernelInputs(
        L=L,
        cg=cg,
        m=m,
        I=I,
        jp=jp,
        neutral=np.zeros((B, 8)),
        sb=np.zeros((B, 4)),
        tp=None,
        body_a=np.array([1]),
        body_b=np.array([2]),
        da=np.zeros((B, ne, 2)) + [[0.0, 0.01]],
        db=np.zeros((B, ne, 2)) + [[0.0, 0.02]],
        l0=np.full((B, ne), 0.03),
        fmax=np.zeros((B, ne)),
        dmp_area=np.zeros((B, ne)),
        vmax=np.ones(B),
        cer=np.full(B, 6.0),
        ssm=np.full(B, 0.375),
        cc=np.zeros((B, ne)),
        apf_w=np.zeros((B, ne)),
        apf_on=np.zeros((B, ne), np.uint8),
        mlf_on=np.zeros((B, ne), np.uint8),
        ctrl=np.zeros((B, 5)),
        actp=np.full((B, 3), 0.01),
        g=np.zeros(B),
        hr_on=False,
        hr=np.zeros((B, 5)),
        ab_x=z,
        ab_z=z,
        phi0_t=z,
        w0_t=z,
        al0_t=z,
        apf_pts=np.zeros((B, 2)),
        free0=False,
        implicit_joints=True,
        h=h,
        nsteps=nsteps,
        every=1,
        phi_init=phi_init,
    )
    _kernel.integrate(x, raw, status, 0, B, None)
    assert status[0, 0] == _kernel.STATUS_OK
    y = raw[0, :, _kernel.RAW_PHI + 8]
    t = np.arange(nsteps + 1) * h
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    tc = t[up] - y[up] * h / (y[up + 1] - y[up])  # interpolated upward zero crossings
    period = np.mean(np.diff(tc))
    assert period == pytest.approx(2 * math.pi * math.sqrt(inertia / k_spring), rel=0.01)


# 3 -------------------------------------------------------------------------------------------
def _assert_same_run(r, alone):
    """Two results of one design: the same status and message, every history and scalar equal
    bit for bit."""
    assert (r.status, r.message) == (alone.status, alone.message)
    assert r.histories.keys() == alone.histories.keys() and r.scalars.keys() == alone.scalars.keys()
    for name, (_t, y) in r.histories.items():
        np.testing.assert_array_equal(y, alone.histories[name][1], err_msg=name)
    np.testing.assert_array_equal([r.scalars[k] for k in r.scalars], [alone.scalars[k] for k in r.scalars])


def test_a_batch_wider_than_a_chunk_with_failing_designs_gives_each_design_alone(monkeypatch):
    """The kernel advances up to ``_kernel.CHUNK`` designs together as SIMD lanes; a lane that
    diverges stops recording while the others go on.  A batch of CHUNK + 3 designs, two in three
    diverging at different times, on one thread (chunks of 32 and 3) and on two (17 and 18),
    gives every design what it gives alone (the one-lane kernel), bit for bit."""
    import numba

    settings = {
        "duration": 0.12,
        "pulse": {"type": "sled", "delta_v": "{DV}", "peak": 400.0},
        "joints": {"stiffness_scale": 0.05},
        "controller": {"type": "apf", "kp": "{KP}", "kd": 0.2, "delay": 0.02},
    }
    n = _kernel.CHUNK + 3
    order = np.random.default_rng(3).permutation(n)
    designs = [{"DV": dv, "KP": kp} for dv, kp in zip(np.linspace(1, 12, n)[order], np.linspace(10, 0, n)[order])]
    alone = [simulate(settings, [d])[0] for d in designs]
    assert 8 < sum(r.status == "failed" for r in alone) < n - 8
    for threads in (1, 2):
        monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", threads)
        for r, a in zip(simulate(settings, designs), alone):
            _assert_same_run(r, a)


def test_long_runs_with_muscle_length_feedback_take_narrower_chunks():
    """MLF's delay buffers hold every muscle's length and rate of every step per lane: a 60 s run
    at 0.1 ms would take 16 GB in a chunk of 32; chunks narrow to keep them under 256 MB."""
    ne, steps = 51, lambda seconds: int(round(seconds / 1e-4))
    assert _kernel.chunk_width(steps(0.3), ne, mlf=True) == _kernel.CHUNK == _kernel.chunk_width(steps(10), ne, False)
    for seconds in (3.0, 10.0, 60.0):
        w = _kernel.chunk_width(steps(seconds), ne, mlf=True)
        assert 1 <= w < _kernel.CHUNK
        assert w == 1 or w * 8 * (steps(seconds) + 1) * (2 + 2 * ne) <= _kernel.CHUNK_BUFFER_BYTES
    assert _kernel.chunk_width(steps(60), ne, mlf=True) == 1


def test_the_kernels_compile_ahead_with_a_command():
    """``python -m neckopt.headneck.compile`` (run by the install script) fills numba's cache."""
    from neckopt.headneck import compile as ahead

    assert ahead.main([]) == 0
    assert ahead.main(["--what"]) == 2


@pytest.mark.parametrize("joint", ["pins", "discs"])
def test_batch_equals_batches_of_one(joint):
    settings = {
        "pulse": SLED_58,
        "duration": 0.15,
        "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}"},
        "muscles": {"damping": 3e4},
        "joints": DISCS if joint == "discs" else {},
    }
    designs = [
        {"KP": kp, "KD": kd, "TND": tnd}
        for kp, kd, tnd in [(0.5, 0.05, 0.01), (3.0, 0.3, 0.03), (8.0, 1.0, 0.05), (1.0, 0.0, 0.02)]
    ]
    batch = simulate(settings, designs)
    for d, r in zip(designs, batch):
        _assert_same_run(r, simulate(settings, [d])[0])
    # and the designs really differ
    diff = batch[0].histories["head_cg_x_rel_t1"][1] - batch[2].histories["head_cg_x_rel_t1"][1]
    assert np.abs(diff).max() > 1e-3


# 4 -------------------------------------------------------------------------------------------
def test_halving_the_step_changes_peak_head_rotation_by_under_1_percent():
    peaks = []
    for dt in (1e-4, 5e-5):
        r = simulate({"pulse": SLED_58, "duration": 0.25, "dt": dt, **ACTIVE})[0]
        peaks.append(r.scalars["head_rot_max"])
    assert abs(peaks[1] - peaks[0]) < 0.01 * abs(peaks[1]), peaks


# 5 -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "muscles",
    [{}, {"cocontraction": 0.05}, {"cocontraction": {"splenius": 0.1, "scm": 0.03}}, PRESETS["apf_pde"]["muscles"]],
)
def test_balanced_gravity_holds_the_posture(muscles):
    r = simulate({"gravity": "balanced", "muscles": muscles, "controller": {"type": "apf"}})[0]
    for name in ("head_rot_y", "c4_rot_y", "head_rot_rel_t1"):
        assert np.abs(r.histories[name][1]).max() < math.radians(0.01), name
    sag = simulate({"gravity": "on", "muscles": muscles})[0]
    assert np.abs(sag.histories["head_rot_y"][1]).max() > math.radians(1.0)  # without balance it moves


# 6 -------------------------------------------------------------------------------------------
def test_muscle_law_matches_its_formulas():
    assert _kernel.force_length(1.0) == 1.0
    assert _kernel.force_length(1.25) == pytest.approx(math.exp(-1), rel=1e-12)  # 0.368 (VIVA+)
    assert _kernel.force_velocity(0.0)[0] == 1.0
    assert _kernel.force_velocity(-1.0)[0] == 0.0
    assert _kernel.force_velocity(-0.5)[0] == pytest.approx(0.5 / 3.0)  # (1+x)/(1-x/0.25)
    assert _kernel.force_velocity(1.0)[0] == pytest.approx(1.0 + 0.5 / 1.1)  # 1.455 (VIVA+)
    for eps, hval in ((0.1, 0.010), (0.2, 0.059), (0.3, 0.30), (0.375, 1.0), (0.45, 3.3)):  # §5.2
        assert _kernel.passive_elastic(1 + eps, 6.0, 0.375) == pytest.approx(hval, rel=0.05, abs=1e-3)
    # isometric force at optimal length and full activation = PIS * PCSA (times the in-plane factor)
    s = model.validate({"type": "headneck"})
    geo = model._geometry(s)
    mus = model._muscle_arrays(s, geo)
    A, f, force = np.zeros((9, 9)), np.zeros(9), np.zeros(len(geo["l0"]))
    zero = np.tile([0.0, 0, 1, 10, 1, 0, 1, 10, 1, 0], (8, 1)).astype(float)
    _kernel.assemble(
        _design(geo, zero, mus["fmax"], mus["dmp"]),
        np.zeros(9),
        np.zeros(9),
        np.ones(len(geo["l0"])),
        0.0,
        0.0,
        1e-4,
        A,
        f,
        force,
        np.zeros((len(force), 2)),
        _kernel.work_array(),
    )
    els = geo["anatomy"].elements
    np.testing.assert_allclose(force, [5e5 * e.pcsa * e.out_of_plane for e in els], rtol=1e-12)


def test_a_moving_stretched_muscle_follows_mat_muscle_with_f_v_of_the_strain_rate_over_vmax():
    """LS-DYNA ``*MAT_MUSCLE``: tension = PIS·PCSA·(a f_L(λ) f_V(ε̇/vmax) + h(λ)) + DMP·PCSA·λ·ε̇,
    with ε̇ the strain rate (1/s) and vmax in lengths per second — f_V's argument is not λ ε̇.
    At a bent, moving posture (λ ≠ 1, ε̇ ≠ 0 for every element) the kernel's tensions equal the
    formula evaluated on its own λ and ε̇."""
    s = model.validate({"type": "headneck"})
    geo = model._geometry(s)
    mus = model._muscle_arrays(s, geo)
    ne = len(geo["l0"])
    A, f, force, stretch = np.zeros((9, 9)), np.zeros(9), np.zeros(ne), np.zeros((ne, 2))
    zero = np.tile([0.0, 0, 1, 10, 1, 0, 1, 10, 1, 0], (8, 1)).astype(float)
    phi = np.linspace(0.0, 0.4, 9)  # each level bent by 0.05 rad
    w = np.linspace(-3.0, 5.0, 9)  # rad/s, every body moving
    act, vmax, cer, ssm = np.full(ne, 0.7), 10.0, 6.0, 0.375
    design = _design(geo, zero, mus["fmax"], mus["dmp"], vmax=vmax, cer=cer, ssm=ssm)
    _kernel.assemble(design, phi, w, act, 0.0, 0.0, 1e-4, A, f, force, stretch, _kernel.work_array())
    lam, rate = 1.0 + stretch[:, 0], stretch[:, 1]
    assert np.abs(lam - 1).min() > 1e-4 and np.abs(rate).min() > 1e-3
    want = [
        mus["fmax"][e]
        * (
            act[e] * _kernel.force_length(lam[e]) * _kernel.force_velocity(rate[e] / vmax)[0]
            + _kernel.passive_elastic(lam[e], cer, ssm)
        )
        + mus["dmp"][e] * lam[e] * rate[e]
        for e in range(ne)
    ]
    np.testing.assert_allclose(force, want, rtol=1e-12)


def test_activation_filters_follow_the_closed_form():
    tne, ta, td, h = 0.025, 0.010, 0.040, 1e-4
    n = a = 0.0
    for k in range(1, 801):
        n, a = _kernel.activation_step(1.0, n, a, h, tne, ta, td)
        t = k * h
        assert n == pytest.approx(1 - math.exp(-t / tne), abs=1e-12)
        assert a == pytest.approx(1 - (tne * math.exp(-t / tne) - ta * math.exp(-t / ta)) / (tne - ta), abs=1e-12)
    # falling: u = 0 from a steady 1 with N and A both 1: A decays with TNA_d after N
    n, a = 1.0, 1.0
    n, a = _kernel.activation_step(0.0, n, a, h, tne, ta, td)
    assert n == pytest.approx(math.exp(-h / tne)) and a < 1.0


def test_apf_delay_is_an_exact_transport_delay():
    dt, delay, kp = 1e-4, 0.0123, 3.0
    r = simulate(
        {
            "pulse": SLED_58,
            "duration": 0.12,
            "dt": dt,
            "output_interval": dt,
            "controller": {"type": "apf", "kp": kp, "kd": 0.0, "delay": delay},
        }
    )[0]
    ang, u = r.histories["apf_angle"][1], r.histories["apf_u"][1]
    lag = round(delay / dt)
    np.testing.assert_allclose(u[lag:], kp * ang[:-lag], rtol=0, atol=1e-15)
    assert np.all(u[:lag] == 0.0) and np.abs(ang).max() > 0.01
    buf = np.arange(10.0) ** 2
    assert _kernel.delayed(buf, 9, 2.5) == pytest.approx(0.5 * (36 + 49))  # linear between samples


# 7 -------------------------------------------------------------------------------------------
def test_passive_male_model_lies_in_the_pmhs_corridors(capsys):
    r = simulate(validation.settings())[0]
    assert r.ok, r.message
    res = validation.evaluate(r.histories)
    with capsys.disabled():
        print(
            "\nStemper 2004 1.8 m/s, male50 passive:",
            ", ".join(f"{k} {v['inside']:.0%} (CORA {v['cora']:.2f})" for k, v in res.items()),
        )
    assert set(res) == set(validation.CHANNELS)
    for name, v in res.items():
        assert v["inside"] >= 0.70, (name, v)


def test_translational_joints_change_the_pmhs_case_little():
    """docs/validation.md: with discs (Moroney 1988's stiffnesses, HYOID's damping ratio) the PMHS
    case stays inside its corridors (every channel >= 70 % of 0–140 ms) and retracts within
    1 mm of the pins up to 100 ms, though every level shears by tenths of a millimetre."""
    pins = simulate(validation.settings())[0].histories
    discs = simulate(validation.settings(joints=DISCS))[0].histories
    for name, v in validation.evaluate(discs).items():
        assert v["inside"] >= 0.7, name
    t, x = discs["head_cg_x_rel_t1"]
    early = t <= 0.1
    assert np.abs(x - pins["head_cg_x_rel_t1"][1])[early].max() < 1e-3
    assert min(np.abs(discs[f"{lv}_shear"][1]).max() for lv in joints.LEVELS) > 1e-4


# 8 -------------------------------------------------------------------------------------------
def test_active_female_58_kmh_is_plausible(sled_runs):
    _, act = sled_runs
    h = act.histories
    t = h["head_rot_rel_t1"][0]
    assert 10 <= math.degrees(h["head_rot_rel_t1"][1].max()) <= 45
    retraction = -h["head_cg_x_rel_t1"][1]
    assert 0.020 <= retraction.max() <= 0.080
    assert 0.080 <= t[retraction.argmax()] <= 0.160


def test_active_female_58_kmh_shows_the_s_shape(sled_runs):
    """Sato 2014's female S-shape as the spec defines it (check 8).  The preset is calibrated on
    it (studies/validation/sato2014-s-shape.yaml), so this checks that the shipped numbers still
    give it, by a margin (1.7°) that step halving and 5 % parameter changes keep above 1°."""
    r = sled_runs[1]
    h = r.histories
    i = np.argmin(h["oc_x_rel_t1"][1])  # peak retraction of C0–C1
    head_link, link = h["head_rot_rel_link"][1][i], h["link_rot_rel_t1"][1][i]
    assert head_link < 0 < link  # head flexed rel. the link, link extended
    assert r.scalars["s_shape_margin"] == pytest.approx(min(-head_link, link), abs=1e-12)
    assert r.scalars["oc_retraction_time"] == pytest.approx(h["oc_x_rel_t1"][0][i], abs=1e-12)
    assert math.degrees(r.scalars["s_shape_margin"]) > 1.0


def test_the_s_shape_needs_the_calibrated_controller(sled_runs):
    """The same check at §8.2's suggested start (KP 2 /rad, KD 0.2 s/rad, TND 25 ms, PDE 3e4 Pa s,
    2 % co-contraction) fails: there the head is extended relative to the link at the peak C0–C1
    retraction.  So check 8 tells the calibration from a guess."""
    start = {
        "controller": {"type": "apf", "kp": 2.0, "kd": 0.2, "delay": 0.025},
        "muscles": {"damping": 3e4, "cocontraction": 0.02},
    }
    r = simulate({"pulse": SLED_58, "duration": 0.3, **start})[0]
    assert r.scalars["head_rot_rel_link_at_oc_retraction"] > 0 and r.scalars["s_shape_margin"] < 0
    assert sled_runs[0].scalars["s_shape_margin"] < 0  # passive: none either


def test_a_preset_is_overridden_key_by_key():
    s = model.validate({"preset": "apf_pde", "controller": {"kp": 3.0}, "muscles": {"cocontraction": 0.01}})
    assert (s.controller.type, s.controller.kp, s.controller.kd) == ("apf", 3.0, PRESETS["apf_pde"]["controller"]["kd"])
    assert s.muscles.cocontraction == 0.01 and s.muscles.damping == PRESETS["apf_pde"]["muscles"]["damping"]
    assert model.validate(s.model_dump(exclude_none=True)) == s
    with pytest.raises(model.HeadneckSettingsError, match="preset"):
        model.validate({"preset": "apf"})


def test_seated_torso_gives_a_typical_t1_response(sled_runs):
    _, act = sled_runs
    h = act.histories
    t, a, sled = h["t1_ax"][0], h["t1_ax"][1], h["sled_ax"][1]
    assert 1.0 <= a.max() / sled.max() <= 1.6
    assert 0.005 <= t[a.argmax()] - t[sled.argmax()] <= 0.025
    assert 3 <= math.degrees(np.interp(0.150, t, h["t1_rot_y"][1])) <= 12


# 9 -------------------------------------------------------------------------------------------
def test_isometric_strength_about_c7t1():
    ext, flex = model.isometric_moments("female50")
    assert 25 <= ext[0] <= 55
    assert 15 <= -flex[0] <= 35


def test_flexor_and_extensor_groups_act_as_such_at_every_joint():
    """§4.5's 2-D functions summed: the flexor groups together flex, the extensor groups extend,
    every level from C7–T1 to C0–C1 (SCM alone extends C0–C1; the infrahyoid and deep anterior
    groups outweigh it)."""
    ext, flex = model.isometric_moments("female50")
    assert (ext > 5).all() and (flex < -5).all(), (ext, flex)


# 10 ------------------------------------------------------------------------------------------
def test_apf_with_pde_reduces_extension_and_oscillation(sled_runs):
    psv, act = sled_runs
    assert act.scalars["head_rot_max"] <= 0.8 * psv.scalars["head_rot_max"]

    def rms(r):
        t = r.histories["c4_rot_vel_y"][0]
        v = np.concatenate([r.histories[f"c{k}_rot_vel_y"][1][t > 0.150] for k in (4, 5, 6, 7)])
        return np.sqrt(np.mean(v**2))

    assert rms(act) < rms(psv)


def test_activation_levels_and_late_oscillation_are_read_from_the_histories(sled_runs):
    """The scalars that say how hard the controller works (near bang-bang control shows as long
    saturation) and how much the neck still oscillates late, recomputed from the histories."""
    from neckopt.headneck.anatomy import build

    act = sled_runs[1]
    h, sc = act.histories, act.scalars
    els = build("female50").elements
    t = h["head_rot_rel_t1"][0]
    dt = t[1] - t[0]
    for side, flexor in (("flexor", True), ("extensor", False)):
        a = np.column_stack([h[f"act_{e.name}"][1] for e in els if e.flexor == flexor])
        assert sc[f"{side}_activation_max"] == a.max()
        assert sc[f"{side}_saturated_time"] == pytest.approx(np.count_nonzero((a >= 0.99).any(axis=1)) * dt)
    v = np.concatenate([h[f"c{k}_rot_vel_y"][1][t > 0.150] for k in (4, 5, 6, 7)])
    assert sc["c4_c7_rot_vel_rms_late"] == pytest.approx(np.sqrt(np.mean(v**2)), rel=1e-12)
    assert sled_runs[0].scalars["flexor_activation_max"] == 0.0  # the passive model: none


def test_vertebral_rotations_relative_to_t1_are_the_differences_of_the_absolute_ones(sled_runs):
    h = sled_runs[1].histories
    for k in range(1, 8):
        np.testing.assert_allclose(h[f"c{k}_rot_rel_t1"][1], h[f"c{k}_rot_y"][1] - h["t1_rot_y"][1], atol=1e-12)


# plumbing ------------------------------------------------------------------------------------
def _shipped_joints(model_name="male50"):
    """The joint parameters a study gets when it says nothing about the joints."""
    return model.joint_parameters(model.validate({"type": "headneck", "model": model_name}))


def _rotations_deg(level, moments, direction, jp):
    p = jp[joints.LEVELS.index(level)]
    sign = -1 if direction == "flexion" else 1
    return np.rad2deg([abs(_deflection(sign * m, p)) for m in moments])


@pytest.mark.parametrize("direction", ["flexion", "extension"])
def test_shipped_joints_match_panjabi_2001_per_level(direction):
    """Panjabi's rotations (from the neutral-zone centre, to 1 N m) at every level C2–C3 … C6–C7
    within 1°; C0–C1 and C1–C2 share their O–C2 rotation as Panjabi's levels do."""
    jp = _shipped_joints()
    for lv in ("c2c3", "c3c4", "c4c5", "c5c6", "c6c7"):
        m, r = joints._panjabi(lv, direction)
        assert np.abs(_rotations_deg(lv, m, direction, jp) - r).max() < 1.0, lv
    share = [np.interp(1.0, *joints._panjabi(lv, direction)) for lv in joints.UPPER]
    model_share = [_rotations_deg(lv, [1.0], direction, jp)[0] for lv in joints.UPPER]
    assert model_share[0] / sum(model_share) == pytest.approx(share[0] / sum(share), abs=0.05)


@pytest.mark.parametrize("direction", ["flexion", "extension"])
def test_shipped_joints_lie_in_nightingale_2007_corridors(direction):
    """At 0.5 … 3.5 N m, O–C2 (C0–C1 plus C1–C2 in series), C4–C5 and C6–C7 rotate inside the
    published corridor of their segment."""
    jp = _shipped_joints()
    moments = np.arange(0.5, 3.51, 0.5)
    for segment, levels in (("OC2", joints.UPPER), ("C45", ("c4c5",)), ("C67", ("c6c7",))):
        rot = sum(_rotations_deg(lv, moments, direction, jp) for lv in levels)
        lo = np.interp(moments, *joints.nightingale(segment, direction, "L"))
        hi = np.interp(moments, *joints.nightingale(segment, direction, "U"))
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        assert ((rot >= lo - 0.3) & (rot <= hi + 0.3)).all(), (segment, rot, lo, hi)


def test_joint_moments_stay_below_the_failure_moments_beyond_the_data():
    """Beyond 3.5 N m the law rises, tangent-continuous, towards the segment's failure moment, nears
    it within half the level's range of motion and never passes it; its energy is the integral of
    its moment; the female joints are 0.8 × male."""
    male, female = _shipped_joints(), _shipped_joints("female50")
    for i, lv in enumerate(joints.LEVELS):
        p = male[i]
        for sign, jd, jf in ((1, _kernel.JDE, _kernel.JLE), (-1, _kernel.JDF, _kernel.JLF)):
            d = sign * np.linspace(0.0, 1.5, 301)
            m = np.array([-sign * _kernel.joint_moment(x, p)[0] for x in d])
            assert np.all(np.diff(m) >= 0) and m.max() <= p[jf]  # rising, bounded
            assert np.all(np.diff(m[np.abs(d) < 2 * p[jd]]) > 0)
            assert m[-1] > 0.95 * p[jf]  # and reaches it,
            x90 = np.abs(d[np.argmax(m >= 0.9 * p[jf])])  # within half the ROM
            assert x90 <= p[jd] + 0.5 * np.deg2rad(joints.RANGE_OF_MOTION[lv]) + 1e-2
            dt = p[jd]
            k_in, k_out = (_kernel.joint_moment(sign * (dt + e), p)[1] for e in (-1e-7, 1e-7))
            assert k_in == pytest.approx(k_out, rel=1e-4)  # no kink at the data's end
            for x in (0.5 * dt, 1.5 * dt, 3 * dt):
                e1, e0 = _kernel.joint_energy(sign * (x + 1e-6), p), _kernel.joint_energy(sign * (x - 1e-6), p)
                assert (e1 - e0) / 2e-6 == pytest.approx(-sign * _kernel.joint_moment(sign * x, p)[0], rel=1e-5)
            x = sign * 0.5
            assert _kernel.joint_moment(x, female[i])[0] == pytest.approx(0.8 * _kernel.joint_moment(x, p)[0], rel=1e-9)


def test_joint_damping_is_hyoids_ratio_to_the_stiffness_at_neutral():
    p = _shipped_joints()
    for i in range(len(joints.LEVELS)):
        k0 = 0.5 * (_kernel.joint_moment(1e-7, p[i])[1] + _kernel.joint_moment(-1e-7, p[i])[1])
        assert p[i, _kernel.JC] == pytest.approx(0.1 * k0, rel=1e-4)


def _deflection(moment, p):
    # joint_moment(d) = -m(d) for extension, so an applied extension moment m needs joint_moment = -m
    return _kernel.deflection_for(-moment, p)


def test_pulses_match_their_definitions():
    t = np.linspace(0, 0.3, 300001)
    for a in (
        pulses.half_sine(t, 1.61, 42.0),
        pulses.trapezoid(t, 1.61, 42.0, 0.015),
        pulses.matched(t, 1.61, 20.0, 42.0),
    ):
        assert np.trapezoid(a, t) == pytest.approx(1.61, rel=1e-4)
        assert a.max() == pytest.approx(42.0, rel=1e-4)
    m = pulses.matched(t, 1.61, 20.0, 42.0)
    assert np.trapezoid(m, t) / (1.61 / 20.0) == pytest.approx(20.0, rel=1e-3)  # mean over its duration
    assert np.argmax(pulses.half_sine(t, 1.61, 42.0)) * 1e-6 == pytest.approx(math.pi * 1.61 / 84.0 / 2, rel=1e-3)


def test_a_diverging_design_fails_alone():
    """An explicit step 40× too long makes the stiff joints blow up: that run fails with its
    reason; the others of the same call are unaffected."""
    settings = {"pulse": SLED_58, "duration": 0.3, "implicit_joints": False, "dt": "{DT}"}
    out = simulate(settings, [{"DT": 1e-4}, {"DT": 4e-3}, {"DT": 1e-4}])
    assert out[0].ok and out[2].ok
    assert out[1].status == "failed" and "diverged" in out[1].message
    np.testing.assert_array_equal(out[0].histories["head_rot_y"][1], out[2].histories["head_rot_y"][1])


def test_invalid_settings_fail_the_run_with_a_reason():
    out = simulate({"controller": {"type": "apf", "kp": "{KP}"}}, [{"KP": -1.0}])
    assert out[0].status == "failed" and "kp" in out[0].message


def test_mlf_combined_and_distributed_controllers_feed_the_right_elements():
    els = model.anatomy.build("female50").elements
    sup = np.array([e.superficial for e in els])
    for ctype, apf, mlf in (
        ("none", 0 * sup, 0 * sup),
        ("apf", 1 + 0 * sup, 0 * sup),
        ("mlf", 0 * sup, 1 + 0 * sup),
        ("combined", 1 + 0 * sup, 1 + 0 * sup),
        ("distributed", sup, ~sup),
    ):
        s = model.validate({"type": "headneck", "controller": {"type": ctype}})
        m = model._muscle_arrays(s, model._geometry(s))
        np.testing.assert_array_equal(m["apf_on"], np.asarray(apf, np.uint8), err_msg=ctype)
        np.testing.assert_array_equal(m["mlf_on"], np.asarray(mlf, np.uint8), err_msg=ctype)
    base = {"pulse": SLED_58, "duration": 0.15}
    runs = {
        c: simulate({**base, "controller": {"type": c, "kp": 3.0, "kd": 0.3, "kp_mlf": 5.0}})[0]
        for c in ("none", "apf", "mlf")
    }
    peak = {c: {e.name: r.histories[f"act_{e.name}"][1].max() for e in els} for c, r in runs.items()}
    assert max(peak["none"].values()) == 0.0
    assert max(peak["mlf"][e.name] for e in els if not e.flexor) > 0.05  # extensors stretch in extension
    assert max(peak["apf"][e.name] for e in els if e.flexor) > 0.5  # APF drives the flexors
    assert max(peak["apf"][e.name] for e in els if not e.flexor) < 0.05


def test_head_restraint_contact_limits_extension_and_ends_the_nic_window():
    base = {"pulse": {"type": "sled", "delta_v": 2.78, "peak": 42.0}, "duration": 0.3}
    free = simulate(base)[0]
    hr = simulate({**base, "head_restraint": {"distance": 0.0563}})[0]
    assert hr.histories["hr_force"][1].max() > 10.0
    s = hr.scalars
    assert 0 < s["hr_contact_start"] < s["hr_contact_end"] <= 0.3
    assert s["hr_contact_start"] < s["hr_first_contact_end"] <= s["hr_contact_end"]
    t, f = hr.histories["hr_force"]
    first = (t >= s["hr_contact_start"]) & (t <= s["hr_first_contact_end"])
    after = np.searchsorted(t, s["hr_first_contact_end"]) + 1
    assert (f[first] > 0).all() and (after == len(t) or f[after] == 0)  # one unbroken contact
    assert s["head_rot_max"] < 0.7 * free.scalars["head_rot_max"]
    assert -free.histories["head_cg_x_rel_t1"][1].min() > 0.0563  # without it the head passes the plane


@pytest.mark.parametrize("joint", ["pins", "discs"])
def test_joint_forces_carry_the_weight_above_at_rest(joint):
    """With no pulse and no muscles, the balanced posture is static: each joint's pin (or each
    disc's springs, deflected by just that load) carries the weight of the bodies above it,
    whatever its split into shear and axial force."""
    settings = {
        "model": "male50",
        "pulse": {"type": "none"},
        "duration": 0.01,
        "muscles": {"enabled": False},
        "joints": DISCS if joint == "discs" else {},
    }
    geo = model._geometry(model.validate({"type": "headneck", **settings}))
    r = simulate(settings)[0]
    for j, lv in enumerate(joints.LEVELS):
        shear, axial = r.histories[f"{lv}_shear_force"][1], r.histories[f"{lv}_axial_force"][1]
        weight = geo["m"][j + 1 :].sum() * model.G
        np.testing.assert_allclose(np.hypot(shear, axial), weight, rtol=1e-6)
        assert axial.min() > 0.8 * weight  # mostly compression
        assert np.abs(r.histories[f"{lv}_shear"][1]).max() < 1e-9  # and nothing moves


def _pin_forces_numpy(geo, raw, pulse, g):
    """The same Newton's law as _kernel.pin_forces, summed with the _Chain's kinematics."""
    chain = model._Chain(geo, raw, np.stack([pulse["ab_x"], pulse["ab_z"]], axis=1).astype(float))
    R = np.zeros((8, len(raw), 2))
    for k in range(1, 9):
        _, _, acc = chain.point(k, geo["cg"][k])
        R[:k] += geo["m"][k] * (acc + np.array([0.0, g]))
    R[:, :, 0] -= raw[:, _kernel.RAW_HR_FORCE]  # the restraint pushes the head
    ne = len(geo["l0"])
    for e in range(ne):
        pa, _, _ = chain.point(geo["body_a"][e], geo["da"][e])
        pb, _, _ = chain.point(geo["body_b"][e], geo["db"][e])
        u = (pa - pb) / np.linalg.norm(pa - pb, axis=1, keepdims=True)
        R[geo["body_a"][e] : geo["body_b"][e]] -= raw[:, [_kernel.RAW_FIXED + ne + e]] * u
    ax = np.stack([chain.rot(geo["L"][j], j) for j in range(8)])
    ax /= np.linalg.norm(ax, axis=2, keepdims=True)
    return (R[..., 0] * ax[..., 1] - R[..., 1] * ax[..., 0]).T, (R * ax).sum(2).T


def test_pin_forces_match_newtons_law_summed_another_way():
    """Muscles pulling, the head on its restraint: the compiled pin forces equal the same law
    summed from the chain's kinematics in numpy."""
    s, geo, cap = _raw({"preset": "apf_pde", "pulse": SLED_58, "duration": 0.2, "head_restraint": {"distance": 0.03}})
    raw = cap["raw"]
    assert raw[:, _kernel.RAW_HR_FORCE].max() > 10  # the restraint pushes
    pulse = model._pulse(s, None, cap["t"])
    shear, axial = model.joint_forces(geo, raw, pulse)
    ref_shear, ref_axial = _pin_forces_numpy(geo, raw, pulse, model.G)
    np.testing.assert_allclose(shear, ref_shear, atol=1e-9)
    np.testing.assert_allclose(axial, ref_axial, atol=1e-9)


def test_disc_springs_carry_what_newtons_law_says_the_joints_carry():
    """With translational joints the shear and axial forces are the springs' (k d + c d'); they
    must equal the force Newton's law needs on the bodies above each joint, summed in numpy from
    the recorded motion (translations included), with muscles stretched and the head on its
    restraint.  Without damping and with explicit springs the kernel's equations carry no
    step-size terms, so the two agree to rounding."""
    s, geo, cap = _raw(
        {
            "pulse": SLED_58,
            "duration": 0.2,
            "head_restraint": {"distance": 0.03},
            "implicit_joints": False,
            "joints": {"damping_scale": 0.0, **DISCS},
        }
    )
    raw = cap["raw"]
    assert raw[:, _kernel.RAW_HR_FORCE].max() > 10  # the restraint pushes
    assert raw[:, _kernel.RAW_FIXED + len(geo["l0"]) :].max() > 1.0  # the muscles pull
    shear, axial, _ = model.translational_forces(model._translations(geo, raw), cap["tp"])
    assert np.abs(shear).max() > 50.0
    ref_shear, ref_axial = _pin_forces_numpy(geo, raw, model._pulse(s, None, cap["t"]), model.G)
    np.testing.assert_allclose(shear, ref_shear, atol=1e-6 * np.abs(ref_shear).max())
    np.testing.assert_allclose(axial, ref_axial, atol=1e-6 * np.abs(ref_axial).max())
