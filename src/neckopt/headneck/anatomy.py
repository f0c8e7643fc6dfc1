"""Anatomy of the reduced head-neck models ``female50`` (default) and ``male50``, as data.

Every number carries its source (``reference/head-neck-model-data.md``, cited as §n; tags as
there: V verified, L recalled, E engineering estimate).  Positions are mm in the seated model
posture, x anterior, z superior, relative to the T1 vertebral-body centre (VIVA+ convention);
:func:`build` turns them into SI arrays for the mechanics.

Bodies, bottom to top: T1 (driven, or carried by the torso), C7 … C1, head.  Joint ``i`` joins
body ``i - 1`` to body ``i``: C7–T1, C6–C7, …, C1–C2, C0–C1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

BODIES = ("t1", "c7", "c6", "c5", "c4", "c3", "c2", "c1", "head")
JOINTS = ("c7t1", "c6c7", "c5c6", "c4c5", "c3c4", "c2c3", "c1c2", "c0c1")

# --- geometry (§2.3a, VIVA+ seated reference points, V; C0–C1 and head CG estimated, E) -------
# joint (disc-centre) positions, in JOINTS order
_JOINT_POS = {
    "female50": [
        (3.0, 8.9),
        (7.1, 24.9),
        (10.2, 40.2),
        (12.6, 54.3),
        (15.0, 69.6),
        (17.5, 86.0),
        (17.9, 104.3),
        (19.0, 114.0),
    ],  # C0–C1: C1–C2 + HYOID offset (0.9, 11.4) ×0.9 (§2.3, E)
    "male50": [
        (3.5, 10.3),
        (7.5, 28.6),
        (9.9, 46.4),
        (11.6, 63.3),
        (14.1, 81.6),
        (17.4, 101.0),
        (19.0, 122.2),
        (19.9, 133.6),
    ],  # C0–C1: C1–C2 + HYOID offset (0.9, 11.4) (§2.3b, E)
}
# centres of gravity, in BODIES order (T1 first; used only for T1's own output point)
_CG = {
    "female50": [
        (0.2, 2.0),
        (-6.9, 21.7),
        (-0.7, 36.8),
        (3.3, 50.7),
        (5.0, 64.6),
        (7.4, 80.8),
        (9.2, 97.6),
        (12.8, 112.3),
        (34.0, 171.0),
    ],  # head CG ≈ C0–C1 + (15, 57) (§2.3, E, ±10 mm)
    "male50": [
        (0.2, 2.3),
        (-9.0, 25.7),
        (-3.2, 43.7),
        (0.7, 60.3),
        (2.5, 77.0),
        (6.0, 96.0),
        (9.1, 115.4),
        (14.2, 131.5),
        (37.2, 196.6),
    ],  # head CG = C0–C1 + HYOID (17.3, 63.0) (§2.2a, V/E)
}
# masses (kg) C7 … C1 and head; pitch inertias (kg m²) about the CG
_MASS = {
    # §2.2d: 0.82 kg neck split in the de Jager pattern ×0.50 (E); head 3.82 kg (V, VIVA+ 50F)
    "female50": [0.11, 0.12, 0.12, 0.12, 0.12, 0.13, 0.11, 3.82],
    # 1.16 kg neck (VIVA+ 50M, V) in the same pattern ×0.71 (E); head 4.42 kg (V)
    "male50": [0.16, 0.17, 0.17, 0.17, 0.16, 0.18, 0.16, 4.42],
}
_INERTIA = {
    # vertebrae 1e-4 kg m² (§2.2d, E); head 0.0184 (V, VIVA+ 50F I_yy)
    "female50": [1.0e-4] * 7 + [0.0184],
    # vertebrae: male 2.2–2.5e-4 (de Jager lineage, 1.63 kg) × 1.16/1.63 ≈ 1.6e-4 (E); head 0.0233 (V)
    "male50": [1.6e-4] * 7 + [0.0233],
}
#: inclination of T1's anterior body to the vertical in the seated posture, rad (§2.3a: 16.3°,
#: 50F; assumed equal for 50M, E)
T1_INCLINATION = {"female50": np.deg2rad(16.3), "male50": np.deg2rad(16.3)}

# --- muscles (§4.3 HYOID paths, male, relative to the C7–T1 joint, V; §4.1/§4.5 VIVA+ PCSA) ----
# HYOID joint positions (mm, rel. C7–T1, §2.3b, V): each HYOID attachment is moved with its body:
# r_model = P_model(body) + s * (r_hyoid - P_hyoid(body)), P = the body's lower joint (the skull's
# is C0–C1, the thorax's is C7–T1) and s = the model's C7–T1-to-C0–C1 height / HYOID's (123.5 mm).
_HYOID_LOWER_JOINT = {
    "t1": (0.0, 0.0),
    "c7": (0.0, 0.0),
    "c6": (6.4, 18.0),
    "c5": (6.8, 31.8),
    "c4": (9.6, 47.4),
    "c3": (11.9, 65.5),
    "c2": (12.4, 79.6),
    "c1": (13.9, 112.1),
    "head": (14.8, 123.5),
}
_HYOID_NECK_HEIGHT = 123.5


@dataclass(frozen=True)
class MuscleGroup:
    """A lumped sagittal muscle group (§4.5): bilateral 50F PCSA (mm², VIVA+ §4.1, V), its parts
    (HYOID muscle name or an anatomy-placed path) with their share of the PCSA, and tags."""

    name: str
    pcsa_mm2: float
    flexor: bool
    parts: tuple  # ((part name, share of the group PCSA, path, superficial), ...)
    out_of_plane: float = 1.0  # force factor: cosine of the angle out of the sagittal plane (E)


# A path is a tuple of (body, (x, z) mm): HYOID points (``hyoid=True``) or model-anatomy points
# relative to the body's CG (``hyoid=False``, placed from the anatomy where HYOID has no path).
def _h(*pts):
    return ("hyoid", pts)


def _a(*pts):
    return ("anatomy", pts)


# Shares: by VIVA+ PCSA of the constituents where VIVA+ lists them (§4.1), else by HYOID Fmax (§4.3).
GROUPS = (
    MuscleGroup(
        "scm",
        580.0,
        True,
        (  # SCM: shares by HYOID Fmax 186.2 : 93.1 : 93.1
            ("stern_mast", 0.5, _h(("t1", (47, -34)), ("head", (10, 130))), True),
            ("cleid_mast", 0.25, _h(("t1", (40, -21)), ("head", (10, 130))), True),
            ("cleid_occ", 0.25, _h(("t1", (40, -21)), ("head", (-20, 147))), True),
        ),
        out_of_plane=0.95,
    ),  # E: mastoid ≈30 mm more lateral than the sternum over ≈150 mm -> ≈11°
    MuscleGroup(
        "deep_anterior",
        540.0,
        True,
        (
            # longus colli 188.2 mm² (VIVA+) over its three HYOID parts; longus capitis 178.4;
            # rectus capitis anterior + lateralis 172.6 (no HYOID path: placed from the anatomy)
            (
                "long_col_c1thx",
                188.2 / 3 / 540,
                _h(
                    ("t1", (-1, -58)),
                    ("c7", (16, 7)),
                    ("c6", (20, 24)),
                    ("c5", (23, 42)),
                    ("c4", (27, 62)),
                    ("c3", (29, 81)),
                    ("c2", (28, 101)),
                    ("c1", (30, 113)),
                ),
                False,
            ),
            (
                "long_col_c1c5",
                188.2 / 3 / 540,
                _h(("c5", (8, 49)), ("c4", (16, 67)), ("c2", (24, 92)), ("c1", (29, 113))),
                False,
            ),
            (
                "long_col_c5thx",
                188.2 / 3 / 540,
                _h(("t1", (5, -3)), ("c7", (4, 13)), ("c6", (7, 29)), ("c5", (8, 49))),
                False,
            ),
            (
                "long_cap",
                178.4 / 540,
                _h(("c4", (11, 71)), ("c3", (19, 85)), ("c2", (24, 99)), ("c1", (30, 112)), ("head", (25, 140))),
                False,
            ),
            # anterior arch of C1 (≈15 mm in front of its CG) to the basiocciput in front of the
            # condyles (≈10 mm anterior, 8 mm above the C0–C1 joint): E, from the anatomy
            ("rect_cap_ant", 172.6 / 540, _a(("c1", (15, 0)), ("head", (-5, -49))), False),
        ),
    ),
    MuscleGroup(
        "scalenes",
        711.0,
        True,
        (  # ant 164.2, med 368.2, post 178.4 (VIVA+ ×2)
            ("scalenus_ant", 164.2 / 711, _h(("t1", (26, -29)), ("c4", (12, 67))), False),
            ("scalenus_med", 368.2 / 711, _h(("t1", (14, -18)), ("c3", (-2, 84))), False),
            ("scalenus_post", 178.4 / 711, _h(("t1", (11, -49)), ("c5", (-2, 54))), False),
        ),
    ),
    # Infrahyoid, "head/neck flexor (via hyoid)" (§4.5): the hyoid and the thyroid cartilage hang
    # from the skull and mandible by the suprahyoid group, which the lumped set leaves out, so
    # the upper ends ride on the head — as in VIVA+ 50F, whose omohyoid, sternohyoid and
    # sternothyroid parts name "Head" as their upper end (vivaplus_v0.2,
    # model/common/vivaplus-22-Neck-Muscles.k, parts NE-Muscle-<muscle>-<origin>-<insertion>;
    # §4.1, V).  HYOID fixes them to C3 because it models the suprahyoids separately (C1 -> skull);
    # on C3 here, the flexor group's moment about C0–C1 was +0.4 N m (net extension, from SCM)
    # instead of -6.7 N m (the apf_pde preset and its S-shape were calibrated with the head ends).
    MuscleGroup(
        "infrahyoid",
        260.0,
        True,
        (  # sternohyoid 68.2, sternothyroid 102.8, omohyoid 88.8
            ("sterno_hyoid", 68.2 / 260, _h(("head", (65, 51)), ("t1", (33, -49))), True),
            ("sterno_thyroid", 102.8 / 260, _h(("head", (48, 31)), ("t1", (33, -56))), True),
            ("omo_hyoid", 88.8 / 260, _h(("head", (59, 61)), ("t1", (26, 10))), True),
        ),
    ),
    MuscleGroup(
        "splenius",
        698.0,
        False,
        (  # capitis 500 (two HYOID parts), cervicis 198
            ("splen_cap_c6", 250.0 / 698, _h(("c6", (-52, 39)), ("head", (-47, 143))), True),
            ("splen_cap_thx", 250.0 / 698, _h(("t1", (-56, -22)), ("head", (-25, 135))), True),
            ("splen_cerv", 198.0 / 698, _h(("t1", (-81, -99)), ("c3", (-1, 85))), False),
        ),
    ),
    MuscleGroup(
        "semispinalis_capitis",
        853.0,
        False,
        (
            ("semi_cap_c5", 0.5, _h(("c5", (-8, 52)), ("head", (-60, 144))), True),
            ("semi_cap_thx", 0.5, _h(("t1", (-38, 16)), ("head", (-62, 144))), True),
        ),
    ),
    MuscleGroup(
        "deep_posterior",
        1784.0,
        False,
        (
            # semispinalis cervicis 736.6 (HYOID path); multifidus 885.2 and interspinalis 161.8 have
            # no HYOID path: placed from the anatomy, articular pillar (12 mm behind the CG) of the
            # vertebra two levels below to the spinous process (30 mm behind, 5 mm below the CG),
            # and spinous process to spinous process one level apart (E).  Each element is one of
            # the parallel parts of VIVA+ (§4.1), so it carries its share.
            ("semi_cerv", 736.6 / 1784, _h(("t1", (-41, -11)), ("c3", (-33, 71))), False),
            *(
                (f"multifidus_{up}", 885.2 / 6 / 1784, _a((lo, (-12, 0)), (up, (-30, -5))), False)
                for lo, up in (("c4", "c2"), ("c5", "c3"), ("c6", "c4"), ("c7", "c5"), ("t1", "c6"), ("t1", "c7"))
            ),
            *(
                (f"interspinalis_{up}", 161.8 / 5 / 1784, _a((lo, (-30, -5)), (up, (-30, -5))), False)
                for lo, up in (("c3", "c2"), ("c4", "c3"), ("c5", "c4"), ("c6", "c5"), ("c7", "c6"))
            ),
        ),
    ),
    MuscleGroup(
        "trapezius",
        1697.0,
        False,
        (  # shares by HYOID Fmax 108.6 : 527.7
            ("trap_cl", 108.6 / 636.3, _h(("t1", (6, -3)), ("head", (-66, 150))), True),
            ("trap_acr", 527.7 / 636.3, _h(("t1", (-13, -8)), ("c7", (-55, 25))), True),
        ),
        out_of_plane=0.6,
    ),  # E: occiput/nuchal line to the lateral clavicle and acromion, ≈55°
    MuscleGroup(
        "levator_scapulae",
        489.0,
        False,
        (("levator_scap", 1.0, _h(("t1", (-87, -35)), ("c2", (-5, 98))), True),),
        out_of_plane=0.85,
    ),  # E: transverse processes C1–C4 to the scapula's superior angle, ≈30°
    MuscleGroup(
        "suboccipitals",
        816.0,
        False,
        (  # VIVA+ ×2: 108.2, 180.6, 184.4, 342.6
            ("rectcap_post_maj", 108.2 / 816, _h(("c2", (-29, 84)), ("head", (-46, 133))), False),
            ("rectcap_post_min", 180.6 / 816, _h(("c1", (-28, 110)), ("head", (-52, 133))), False),
            ("obl_cap_sup", 184.4 / 816, _h(("c1", (7, 112)), ("head", (-33, 133))), False),
            ("obl_cap_inf", 342.6 / 816, _h(("c2", (-29, 84)), ("c1", (1, 112))), False),
        ),
    ),
)
GROUP_NAMES = tuple(g.name for g in GROUPS)
#: male PCSA factor: VIVA+ uses its 50F PCSA for both sexes (§4.4, V); the male model scales it
#: by 1/0.7, the middle of the 0.6–0.8 female/male ratio of §4.2 (E)
MALE_PCSA_FACTOR = 1.0 / 0.7


@dataclass
class Element:
    """One straight-line muscle element between two bodies (lower body ``a``, upper ``b``)."""

    name: str
    group: str
    flexor: bool
    superficial: bool
    pcsa: float  # m² (with the out-of-plane factor applied to the force, not here)
    out_of_plane: float
    body_a: int
    body_b: int
    point_a: np.ndarray  # m, model posture, relative to the T1 centre
    point_b: np.ndarray


@dataclass
class Anatomy:
    """SI arrays of one model in its seated posture (relative to the T1 body centre)."""

    model: str
    joints: np.ndarray  # (8, 2) m
    cg: np.ndarray  # (9, 2) m, BODIES order
    mass: np.ndarray  # (8,) kg, C7 … head
    inertia: np.ndarray  # (8,) kg m²
    t1_inclination: float
    elements: list = field(default_factory=list)


def _lower_joint(model, body):
    j = _JOINT_POS[model]
    i = BODIES.index(body)
    return np.array(j[0] if i <= 1 else j[i - 1], float)  # T1 -> C7–T1 joint


def _place(model, body, xz, kind):
    if kind == "hyoid":
        s = (_JOINT_POS[model][7][1] - _JOINT_POS[model][0][1]) / _HYOID_NECK_HEIGHT
        return _lower_joint(model, body) + s * (np.array(xz, float) - np.array(_HYOID_LOWER_JOINT[body]))
    return np.array(_CG[model][BODIES.index(body)], float) + np.array(xz, float)


@lru_cache(maxsize=None)
def build(model: str = "female50") -> Anatomy:
    """The model's bodies and its straight-line muscle elements (multi-point paths split into
    one element per segment, each carrying its part's PCSA); built once per model, shared: do
    not modify it."""
    if model not in _JOINT_POS:
        raise ValueError(f"unknown model {model!r}; expected one of {sorted(_JOINT_POS)}")
    factor = MALE_PCSA_FACTOR if model == "male50" else 1.0
    elements = []
    for g in GROUPS:
        for name, share, (kind, pts), superficial in g.parts:
            placed = [(BODIES.index(b), _place(model, b, xz, kind) * 1e-3) for b, xz in pts]
            segs = list(zip(placed[:-1], placed[1:]))
            for k, ((ba, pa), (bb, pb)) in enumerate(segs):
                if ba > bb:
                    (ba, pa), (bb, pb) = (bb, pb), (ba, pa)
                if ba == bb:
                    continue  # both ends on one body (a path point on the same vertebra)
                suffix = f"_{k + 1}" if len(segs) > 1 else ""
                elements.append(
                    Element(
                        name + suffix,
                        g.name,
                        g.flexor,
                        superficial,
                        g.pcsa_mm2 * share * factor * 1e-6,
                        g.out_of_plane,
                        ba,
                        bb,
                        pa,
                        pb,
                    )
                )
    return Anatomy(
        model,
        np.array(_JOINT_POS[model], float) * 1e-3,
        np.array(_CG[model], float) * 1e-3,
        np.array(_MASS[model], float),
        np.array(_INERTIA[model], float),
        float(T1_INCLINATION[model]),
        elements,
    )
