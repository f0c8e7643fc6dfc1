"""The ``evaluator`` block of a ``type: headneck`` study (headneck-simulator.md §3–§5), validated.

Any number may be a ``"{NAME}"`` placeholder for a parameter or constant of the study; it is
checked as a name here and replaced per design before the run.  Defaults tagged E/L are
estimates or recalled values (head-neck-model-data.md): they are settings so users can change them.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

Placeholder = Annotated[str, Field(pattern=r"^\{[A-Za-z_][A-Za-z0-9_]*\}$")]
Num = Union[float, Placeholder]
NonNeg = Union[Annotated[float, Field(ge=0)], Placeholder]
Pos = Union[Annotated[float, Field(gt=0)], Placeholder]
Fraction = Union[Annotated[float, Field(ge=0, le=1)], Placeholder]

GROUPS = (
    "scm",
    "deep_anterior",
    "scalenes",
    "infrahyoid",
    "splenius",
    "semispinalis_capitis",
    "deep_posterior",
    "trapezius",
    "levator_scapulae",
    "suboccipitals",
)
Group = Literal[GROUPS]  # the groups' names, as a type (Literal flattens the tuple)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


MAX_STEPS = 5_000_000  # integration steps of one event (0.3 s at 1e-4 s is 3000)


class SledPulse(_Strict):
    """A sled pulse on the seated torso.  ``shape``: half_sine (delta_v, peak), trapezoid
    (delta_v, peak, rise), matched (delta_v, mean, peak: the real-world recorder pulses) or csv
    (``file`` with ``time`` and ``sled_ax``)."""

    type: Literal["sled"]
    shape: Literal["half_sine", "trapezoid", "matched", "csv"] = Field("half_sine", description="the pulse's shape")
    delta_v: Pos | None = Field(None, description="velocity change, m/s")
    peak: Pos | None = Field(None, description="peak acceleration, m/s²")
    mean: Pos | None = Field(None, description="mean acceleration, m/s² (shape: matched)")
    rise: NonNeg = Field(0.015, description="rise and fall time of a trapezoid, s (E)")
    onset: NonNeg = Field(0.0, description="time the pulse starts, s")
    file: str | None = Field(None, description="CSV with time (s) and sled_ax (m/s²) (shape: csv)")

    @model_validator(mode="after")
    def _needs(self):
        need = {
            "half_sine": ("delta_v", "peak"),
            "trapezoid": ("delta_v", "peak"),
            "matched": ("delta_v", "mean", "peak"),
            "csv": ("file",),
        }[self.shape]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.shape} pulse needs {', '.join(missing)}")
        return self


class T1Pulse(_Strict):
    """T1 motion from a CSV (``time``, ``sled_ax`` or ``t1_ax``; optional ``t1_x``, ``t1_z`` in m
    and ``t1_rot`` in rad relative to the sled): the isolated head-neck of PMHS tests."""

    type: Literal["t1"]
    file: str = Field(description="the CSV of T1's motion, relative to the study file")
    t1_inclination: Num | None = Field(
        None, description="T1 anterior body to the vertical, rad (PMHS tests: 0.436); default the seated posture"
    )


class NoPulse(_Strict):
    type: Literal["none"]


class Controller(_Strict):
    """Reflex control (spec §4): u = kp e + kd de/dt of the delayed error.  kp in 1/rad, kd in
    s/rad (APF) or per unit strain and per unit strain rate (MLF); delay in s."""

    type: Literal["none", "apf", "mlf", "combined", "distributed"] = Field(
        "none",
        description="none, apf (head angle), mlf (muscle length), combined, distributed (APF superficial, MLF deep)",
    )
    kp: NonNeg = Field(2.0, description="1/rad (shipped default, E: §8.2 suggests 2–5)")
    kd: NonNeg = Field(0.2, description="s/rad (shipped default, E: §8.2 suggests 0.1–0.3)")
    delay: NonNeg = Field(0.025, description="neural transmission delay TND, s (Wochner 2022: 25 ms)")
    kp_mlf: NonNeg = Field(3.5, description="per unit strain (MyoSuite calibration 3.5, EHTM 15.49)")
    kd_mlf: NonNeg = Field(0.0, description="per unit strain rate, s")
    weights: dict[Group, NonNeg] = Field(default_factory=dict, description="APF spatial tuning per group (default 1)")


class Muscles(_Strict):
    enabled: bool = Field(True, description="false: no muscle forces at all (mechanics checks)")
    damping: NonNeg = Field(0.0, description="parallel damping element DMP, Pa s (thesis optimum 3e4)")
    cocontraction: Fraction | dict[Group, Fraction] = Field(0.0, description="baseline excitation")
    pis: Pos = Field(5e5, description="peak isometric stress, Pa (VIVA+ 0.5 MPa)")
    vmax: Pos = Field(10.0, description="maximum shortening velocity, optimal lengths/s (OpenSim 10)")
    cer: NonNeg = Field(6.0, description="passive exponential shape (VIVA+)")
    ssm: Pos = Field(0.375, description="strain at which the passive stress reaches PIS (VIVA+)")


class Activation(_Strict):
    tne: NonNeg = Field(0.025, description="neural excitation time constant, s (DSEM 27–34 ms)")
    tna_a: NonNeg = Field(0.010, description="activation time constant, s (OpenSim 10 ms)")
    tna_d: NonNeg = Field(0.040, description="deactivation time constant, s (OpenSim 40 ms)")


class FailureMoment(_Strict):
    """Failure moments (N m, male; the female model takes 0.8 ×) that bound the joint laws beyond
    the data: O–C2 (C0–C1, C1–C2) and the lower levels.  Recalled (L) from Nightingale 2007."""

    upper_flexion: Pos = Field(39.0, description="O–C2 flexion, N m (L)")
    upper_extension: Pos = Field(49.5, description="O–C2 extension, N m (L)")
    lower_flexion: Pos = Field(15.0, description="C2–T1 levels, flexion, N m (L)")
    lower_extension: Pos = Field(20.0, description="C2–T1 levels, extension, N m (L)")

    def as_dict(self):
        return {
            "upper": (float(self.upper_flexion), float(self.upper_extension)),
            "lower": (float(self.lower_flexion), float(self.lower_extension)),
        }


class Translation(_Strict):
    """Shear and axial springs at every level, so each joint is a planar disc instead of a pin:
    Moroney et al. 1988's lower-cervical motion-segment stiffnesses (RECALLED, L), applied to every
    level (E), 0.8 × for the female model like the rotations (E), damped by HYOID's ratio
    (damping = ``damping_time`` × stiffness, the rule of the rotational joints; E)."""

    enabled: bool = Field(False, description="shear and axial translation at every level (16 more coordinates)")
    shear_stiffness_anterior: Pos = Field(
        62e3, description="N/m, the upper vertebra moving anteriorly (Moroney 1988, L)"
    )
    shear_stiffness_posterior: Pos = Field(
        50e3, description="N/m, the upper vertebra moving posteriorly (Moroney 1988, L)"
    )
    axial_stiffness: Pos = Field(1.3e6, description="N/m, compression and tension (Moroney 1988's compression, L)")
    damping_time: NonNeg = Field(
        0.1,
        description="s: damping = this × stiffness × joints.damping_scale "
        "(HYOID's 10 % rule of the rotational joints, E)",
    )


class Joints(_Strict):
    """Scales on the joint laws of joints.py: stiffness (× the moments fitted to the segment
    data), damping (× HYOID's 10 % of the stiffness at neutral), and the failure moments that
    bound the laws beyond the data.  Nothing here is fitted to a dynamic test."""

    stiffness_scale: Pos = Field(1.0, description="× the moments fitted to Panjabi 2001 / Nightingale 2007")
    damping_scale: NonNeg = Field(1.0, description="× 0.1 s times each law's stiffness at neutral (HYOID's ratio)")
    failure_moment: FailureMoment = Field(default_factory=FailureMoment)
    failure_reach: Pos = Field(
        0.5,
        description="past the data, 90 % of the failure moment within this fraction of the level's range of motion (E)",
    )
    translation: Translation = Field(default_factory=Translation)


class Torso(_Strict):
    """Seated torso (sled pulses): estimates (E) chosen so T1's response in the 5.8 km/h case is
    literature-typical (see joints.py/model.py)."""

    seatback_stiffness: Pos | None = Field(None, description="N m/rad about the hip (default 5000, E)")
    seatback_damping: NonNeg | None = Field(None, description="N m s/rad while the torso presses in (default 70, E)")
    seatback_rebound_damping: NonNeg | None = Field(
        None, description="N m s/rad while it comes back (default 15000, E)"
    )


class HeadRestraint(_Strict):
    distance: NonNeg = Field(description="horizontal gap behind the head at t = 0, m (thesis: 0.0563)")
    stiffness: Pos = Field(5e4, description="penalty stiffness, N/m (E, foam)")
    damping: NonNeg = Field(200.0, description="contact damping, N s/m (E)")
    height: Num = Field(0.0, description="contact height above the head CG, m")


#: Named starting settings (``preset: NAME``); a study's own sections override them key by key
#: (``controller.kp`` replaces the preset's kp, the rest of its controller stays).
#: ``apf_pde``: the active female model of spec §7 check 8 — APF + parallel damping +
#: co-contraction per group, calibrated on female50 in the 5.8 km/h sled case by
#: studies/validation/sato2014-s-shape.yaml (CMA-ES, 2048 runs: the S-shape margin maximised
#: inside head-neck-model-data.md §8.2's bounds and check 8's other ranges), rounded to 2–3
#: digits.  It is a calibration on a definition and literature ranges, not on volunteer curves
#: (Sato's are not public); on male50 it is uncalibrated.  Activation and Vmax: the defaults.
PRESETS = {
    "apf_pde": {
        "controller": {"type": "apf", "kp": 18.5, "kd": 1.74, "delay": 0.0107},
        "muscles": {
            "damping": 2.01e4,
            "cocontraction": {
                "scm": 0.096,
                "deep_anterior": 0.001,
                "scalenes": 0.1,
                "infrahyoid": 0.001,
                "splenius": 0.064,
                "semispinalis_capitis": 0.001,
                "deep_posterior": 0.002,
                "trapezius": 0.008,
                "levator_scapulae": 0.019,
                "suboccipitals": 0.0,
            },
        },
    },
}


class HeadneckSettings(_Strict):
    type: Literal["headneck"] = "headneck"
    preset: Literal["apf_pde"] | None = Field(
        None, description="start from named settings (PRESETS); the study's own keys override them"
    )
    model: Literal["female50", "male50"] = Field(
        "female50", description="VIVA+ 50th-percentile female or male geometry"
    )
    duration: Union[Annotated[float, Field(gt=0, le=60.0)], Placeholder] = Field(
        0.3, description="simulated time, s (at most 60)"
    )
    dt: Union[Annotated[float, Field(ge=1e-7, le=1e-2)], Placeholder] = Field(
        1e-4, description="integration step, s (convergence study: docs/headneck.md)"
    )
    output_interval: Union[Annotated[float, Field(ge=1e-7, le=60.0)], Placeholder] = Field(
        1e-3, description="sampling of the histories, s"
    )
    gravity: Literal["balanced", "on", "off"] = Field(
        "balanced", description="balanced: the joints' neutral angles hold the initial posture; on; off"
    )
    implicit_joints: bool = Field(True, description="joint stiffness linearly implicit (damps stiff stops)")
    pulse: Annotated[Union[SledPulse, T1Pulse, NoPulse], Field(discriminator="type")] = Field(
        NoPulse(type="none"), description="the loading: a sled pulse on the seated torso, T1's motion, or none"
    )
    controller: Controller = Field(Controller(), description="the reflex controller")
    muscles: Muscles = Field(Muscles(), description="the muscle law's parameters, damping, co-contraction")
    activation: Activation = Field(Activation(), description="neural excitation and activation time constants")
    joints: Joints = Field(Joints(), description="scales of the passive joint laws")
    torso: Torso = Field(Torso(), description="the seated torso's seat-back (sled pulses)")
    head_restraint: HeadRestraint | None = Field(None, description="a plane behind the head (Paper F)")
    channels: list[str] | None = Field(None, description="histories to return (default: all)")
    initial_extension: Num = Field(
        0.0, description="start with the head rotated about C0–C1 by this angle, rad (free-vibration tests)"
    )

    @model_validator(mode="after")
    def _steps(self):
        if isinstance(self.duration, float) and isinstance(self.dt, float) and self.duration / self.dt > MAX_STEPS:
            raise ValueError(
                f"duration / dt = {self.duration / self.dt:.3g} steps, more than {MAX_STEPS:g}: "
                "shorten the duration or lengthen dt"
            )
        return self

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data):
        """The preset's sections under the study's own (an unknown name is the field's error)."""
        if not isinstance(data, dict) or data.get("preset") not in PRESETS:
            return data
        out = dict(data)
        for key, section in PRESETS[data["preset"]].items():
            mine = data.get(key)
            if mine is None:
                out[key] = section
            elif isinstance(mine, dict):
                out[key] = {**section, **mine}
        return out
