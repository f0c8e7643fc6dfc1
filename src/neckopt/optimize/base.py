"""The metamodel-optimiser seam: :class:`Optimizer` and the registry :data:`OPTIMIZERS`.

An optimiser minimises a :class:`~neckopt.optimize.Problem` (objective, bounds, constraints
``g <= 0``) from ``x0`` with a seeded generator and returns an :class:`OptimizeResult`.  Its
options are a block of the study's ``strategy`` named by ``options_key`` (``asa: {...}``); an
optimiser may also read other optimisers' blocks (``hybrid_sa`` reads ``asa`` and ``lfopc``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from ..registry import Options, Registry


class Optimizer(ABC):
    Options: type[Options] | None = None
    options_key: str | None = None
    reads: tuple[str, ...] = ()  # the option blocks it reads (its own, or its parts')

    @classmethod
    def option_blocks(cls) -> tuple[str, ...]:
        return cls.reads or ((cls.options_key,) if cls.options_key else ())

    @classmethod
    @abstractmethod
    def minimize(cls, problem, x0, rng, options: dict):
        """Minimise ``problem`` from ``x0``; ``options``: ``{block name: options model}``."""

    @classmethod
    def block(cls, options: dict, key: str, default_model):
        """The options block ``key`` of ``options``, or the defaults of ``default_model``."""
        value = (options or {}).get(key)
        return default_model() if value is None else value


#: ``strategy.optimizer`` -> the Optimizer class
OPTIMIZERS = Registry(
    "optimizer",
    {
        "hybrid_sa": "neckopt.optimize.hybrid:HybridSA",
        "asa": "neckopt.optimize.asa:ASA",
        "lfopc": "neckopt.optimize.lfopc:LFOPC",
    },
)
