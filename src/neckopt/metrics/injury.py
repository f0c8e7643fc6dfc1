"""Whiplash injury criteria from kinematic channels (docs/reference/rating-and-injury-metrics.md §4, §6)."""

from __future__ import annotations

import numpy as np

from .signals import cfc_filter


def nic(t, a_head, a_t1, t_end=None, *, cfc: float | None = 60, t0: float | None = None):
    """Neck Injury Criterion (Boström et al. 1996; UN GTR 7 / Euro NCAP procedure):
    ``NIC = 0.2 a_rel + v_rel²``, ``a_rel = a_x(T1) - a_x(head)``, ``v_rel = ∫_{T0} a_rel dt``.

    Accelerations in m/s² (0.2 in m, NIC in m²/s²).  Both channels are CFC 60 filtered before
    the subtraction unless ``cfc=None`` (input already filtered).  ``t0`` is the start of the
    integration (default the first sample; NIC is 0 before it); ``t_end`` the end of
    head-restraint contact T-HRC(end): NIC_max is taken over ``[t0, t_end]`` (whole record if
    None).  Returns ``(nic_history, nic_max)``."""
    t = np.asarray(t, float)
    ah, at = np.asarray(a_head, float), np.asarray(a_t1, float)
    if cfc is not None:
        dt = float(np.median(np.diff(t)))
        ah, at = cfc_filter(ah, dt, cfc), cfc_filter(at, dt, cfc)
    a_rel = at - ah
    start = 0 if t0 is None else int(np.searchsorted(t, t0))
    v_rel = np.zeros_like(t)
    v_rel[start:] = _cumulative_trapezoid(a_rel[start:], t[start:], initial=0.0)
    history = 0.2 * a_rel + v_rel**2
    history[:start] = 0.0
    window = t >= t[start]
    if t_end is not None:
        window &= t <= t_end
    return history, float(np.max(history[window]))


def relative_displacement(x_head, z_head, x_t1, z_t1, theta_t1, theta_head=None):
    """NDC-style head (occipital condyle) motion relative to T1 in T1's frame (Viano & Davidsson
    2002): returns ``(dx, dz)`` and, when ``theta_head`` is given, the relative angle
    ``theta_head - theta_t1`` (rad, the angles' sign convention)."""
    dx, dz = np.asarray(x_head) - np.asarray(x_t1), np.asarray(z_head) - np.asarray(z_t1)
    c, s = np.cos(theta_t1), np.sin(theta_t1)
    out = (c * dx + s * dz, -s * dx + c * dz)
    if theta_head is not None:
        out = out + (np.asarray(theta_head) - np.asarray(theta_t1),)
    return out


def iv_nic(angles: dict, physiological_range: dict) -> dict:
    """IV-NIC per level (Panjabi et al. 1999): the intervertebral angle divided by its
    physiological range of motion in the same direction.  ``angles[level]`` is a history (rad);
    ``physiological_range[level] = (flexion_limit, extension_limit)`` with flexion negative and
    extension positive, or one positive number for both.  Returns ``{level: history}``."""
    out = {}
    for level, theta in angles.items():
        theta = np.asarray(theta, float)
        rom = physiological_range[level]
        flex, ext = (-abs(rom), abs(rom)) if np.isscalar(rom) else rom
        out[level] = np.where(theta >= 0, theta / ext, theta / flex)
    return out


def _cumulative_trapezoid(*args, **kwargs):
    from scipy.integrate import cumulative_trapezoid

    return cumulative_trapezoid(*args, **kwargs)
