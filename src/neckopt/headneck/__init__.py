"""The built-in reduced head-neck simulator (reference/headneck-simulator.md).

A planar chain T1 – C7 … C1 – head with nonlinear passive joints, Hill-type muscles with
activation dynamics, reflex controllers (APF, MLF, combined, distributed) with a true transport
delay, sled or T1 pulses and an optional head restraint.  ``simulate(settings, designs)`` runs a
batch; see ``docs/headneck.md`` for the equations and what the model leaves out.
"""

from __future__ import annotations


def simulate(settings, designs=None, constants=None, base_dir=None):
    """Run the model for each design; ``settings`` is the study's evaluator block as a dict
    (``"{NAME}"`` placeholders allowed), ``designs`` a list of ``{NAME: value}``.  Returns one
    :class:`neckopt.headneck.model.Simulation` per design (status, message, scalars, histories,
    wall_time)."""
    from .model import simulate as _simulate

    return _simulate(settings, designs, constants=constants, base_dir=base_dir)


__all__ = ["simulate"]
