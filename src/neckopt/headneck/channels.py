"""The channels (histories) and scalars of the head-neck model, with units (spec §6)."""

from __future__ import annotations

from .anatomy import BODIES, build
from .joints import LEVELS

_VERTEBRAE = [b for b in BODIES if b not in ("head",)]
HISTORIES = {
    "head_cg_x": ("m", "head CG x displacement from t = 0, sled frame (+ forward)"),
    "head_cg_z": ("m", "head CG z displacement from t = 0, sled frame (+ up)"),
    "head_cg_x_rel_t1": ("m", "head CG x minus T1 x, from t = 0 (retraction < 0)"),
    "head_cg_z_rel_t1": ("m", "head CG z minus T1 z, from t = 0"),
    "oc_x_rel_t1": ("m", "C0–C1 joint x minus T1 x, from t = 0"),
    "oc_z_rel_t1": ("m", "C0–C1 joint z minus T1 z, from t = 0"),
    "head_rot_y": ("rad", "head rotation from t = 0 (+ extension)"),
    "head_rot_rel_t1": ("rad", "head rotation relative to T1 (+ extension)"),
    "neck_link_rot_y": ("rad", "rotation of the neck link T1 centre -> C0–C1 from t = 0 (+ extension)"),
    "head_rot_rel_link": ("rad", "head rotation relative to the neck link (Sato 2014's S-shape: < 0 flexed)"),
    "link_rot_rel_t1": ("rad", "neck link rotation relative to T1 (Sato 2014's S-shape: > 0 extended)"),
    **{f"{b}_rot_y": ("rad", f"{b.upper()} rotation from t = 0 (+ extension)") for b in _VERTEBRAE},
    **{
        f"{b}_rot_rel_t1": ("rad", f"{b.upper()} rotation relative to T1 (+ extension; thesis Fig. 4.14)")
        for b in _VERTEBRAE
        if b != "t1"
    },
    "head_rot_vel_y": ("rad/s", "head rotational velocity"),
    **{f"{b}_rot_vel_y": ("rad/s", f"{b.upper()} rotational velocity") for b in _VERTEBRAE},
    **{lv: ("rad", f"relative rotation of joint {lv.upper()} from t = 0 (+ extension)") for lv in LEVELS},
    **{
        f"{lv}_moment": (
            "N m",
            f"passive moment of joint {lv.upper()} on the upper body, spring and damper (+ extension)",
        )
        for lv in LEVELS
    },
    **{
        f"{lv}_shear_force": (
            "N",
            f"force joint {lv.upper()} carries across the lower body's axis, its pin's "
            "or its shear spring's (+ pushing the upper body anteriorly)",
        )
        for lv in LEVELS
    },
    **{
        f"{lv}_axial_force": (
            "N",
            f"force joint {lv.upper()} carries along the lower body's axis, its pin's "
            "or its axial spring's (+ compression)",
        )
        for lv in LEVELS
    },
    **{
        f"{lv}_shear": (
            "m",
            f"shear translation of joint {lv.upper()} from t = 0, the upper body along the lower "
            "one's anterior axis (0 with pins: joints.translation off)",
        )
        for lv in LEVELS
    },
    **{
        f"{lv}_axial": ("m", f"axial translation of joint {lv.upper()} from t = 0 (+ elongation; 0 with pins)")
        for lv in LEVELS
    },
    "t1_x": ("m", "T1 centre x displacement from t = 0, sled frame"),
    "t1_z": ("m", "T1 centre z displacement from t = 0, sled frame"),
    "head_cg_ax": ("m/s²", "head CG x acceleration, inertial, along the sled x axis, without gravity"),
    "head_cg_ax_local": ("m/s²", "head CG acceleration along the head's own x axis, without gravity"),
    "oc_ax": ("m/s²", "C0–C1 joint x acceleration, inertial"),
    "t1_ax": ("m/s²", "T1 centre x acceleration, inertial"),
    "sled_ax": ("m/s²", "the sled's acceleration (the input pulse)"),
    "nic": ("m²/s²", "NIC(t) = 0.2 a_rel + v_rel², head CG and T1, CFC 60 (Boström 1996)"),
    "hr_force": ("N", "head-restraint contact force"),
    "seatback_moment": ("N m", "seat-back moment on the torso about the hip"),
    "apf_angle": ("rad", "APF's measured angle T1 centre -> head CG, from t = 0 (undelayed)"),
    "apf_u": ("1", "APF command kp e + kd de/dt of the delayed error (before the split and clipping)"),
}
SCALARS = {
    "nic_max": ("m²/s²", "maximum NIC (to the end of head-restraint contact, if any)"),
    "head_rot_max": ("rad", "maximum head extension relative to T1"),
    "retraction_max": ("m", "maximum rearward head CG displacement relative to T1"),
    "retraction_time": ("s", "time of retraction_max"),
    "oc_retraction_time": ("s", "time of the peak retraction of the C0–C1 joint (minimum oc_x_rel_t1)"),
    "head_rot_rel_link_at_oc_retraction": ("rad", "head_rot_rel_link at oc_retraction_time (< 0 flexed)"),
    "link_rot_rel_t1_at_oc_retraction": ("rad", "link_rot_rel_t1 at oc_retraction_time (> 0 extended)"),
    "s_shape_margin": (
        "rad",
        "Sato 2014's female S-shape at the peak C0–C1 retraction (spec §7 check 8): "
        "min(head flexion relative to the link, link extension relative to T1); "
        "> 0: the S-shape is there",
    ),
    "joint_moment_failure_ratio": (
        "1",
        "largest |joint spring moment| / the failure moment of its level and "
        "direction (1: failure; the law cannot pass it)",
    ),
    "joint_shear_force_max": ("N", "largest |shear force| any joint carries (its pin's or its shear spring's)"),
    "flexor_activation_max": ("1", "largest activation of any flexor element"),
    "extensor_activation_max": ("1", "largest activation of any extensor element"),
    "flexor_saturated_time": ("s", "time during which at least one flexor element's activation is >= 0.99"),
    "extensor_saturated_time": ("s", "time during which at least one extensor element's activation is >= 0.99"),
    "c4_c7_rot_vel_rms_late": (
        "rad/s",
        "RMS of the C4–C7 rotational velocities after 150 ms (late oscillation, check 10; thesis Figs 4.13–4.14)",
    ),
    "hr_contact_start": ("s", "first head-restraint contact (the duration when none; only with a restraint)"),
    "hr_contact_end": ("s", "last head-restraint contact (the duration when none; only with a restraint)"),
    "hr_first_contact_end": (
        "s",
        "end of the first head-restraint contact, before any later one (the duration when none; only with a restraint)",
    ),
}


def muscle_channels(model: str = "female50"):
    out = {}
    for e in build(model).elements:
        out[f"act_{e.name}"] = (
            "1",
            f"activation of {e.name} ({e.group}, {'flexor' if e.flexor else 'extensor'}, "
            f"{'superficial' if e.superficial else 'deep'})",
        )
        out[f"force_{e.name}"] = ("N", f"tension of {e.name} (out-of-plane factor applied)")
    return out


def channel_names(model: str = "female50"):
    return list(HISTORIES) + list(muscle_channels(model))


def table(model: str = "female50"):
    """Rows (kind, name, unit, description) for ``neckopt channels headneck``."""
    rows = [("history", k, u, d) for k, (u, d) in HISTORIES.items()]
    rows += [("history", k, u, d) for k, (u, d) in muscle_channels(model).items()]
    rows += [("scalar", k, u, d) for k, (u, d) in SCALARS.items()]
    return rows
