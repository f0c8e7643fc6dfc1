"""Design space, regions of interest and the normalisation between them.

A :class:`Region` is a box ``[lower, upper]`` in physical units.  Designs are made and surfaces are
fitted in the region's normalised coordinates ``z = 2 (x - centre) / width`` in ``[-1, 1]``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Region:
    lower: np.ndarray
    upper: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lower + self.upper)

    @property
    def width(self) -> np.ndarray:
        return self.upper - self.lower

    def to_unit(self, x) -> np.ndarray:
        """Physical -> normalised ``[-1, 1]``."""
        return 2.0 * (np.asarray(x, float) - self.centre) / self.width

    def from_unit(self, z) -> np.ndarray:
        return self.centre + 0.5 * np.asarray(z, float) * self.width

    def contains(self, x, tol: float = 1e-12) -> np.ndarray:
        x = np.atleast_2d(x)
        w = self.width * tol
        return np.all((x >= self.lower - w) & (x <= self.upper + w), axis=1)


@dataclass(frozen=True)
class Space:
    """The design space: parameter names and their bounds."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def from_study(cls, spec) -> "Space":
        names = tuple(spec.parameters)
        lo = np.array([spec.parameters[n].lower for n in names], float)
        hi = np.array([spec.parameters[n].upper for n in names], float)
        return cls(names, lo, hi)

    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def full(self) -> Region:
        return Region(self.lower.copy(), self.upper.copy())

    def region_around(self, centre, width, boundary: str = "shift") -> Region:
        """A box of ``width`` around ``centre`` kept inside the bounds.

        ``shift`` keeps the size and moves the box back inside (LS-OPT, as recalled [R]);
        ``trim`` cuts what sticks out (bayes_opt's SequentialDomainReductionTransformer).
        """
        centre = np.asarray(centre, float)
        width = np.minimum(np.asarray(width, float), self.upper - self.lower)
        lo, hi = centre - 0.5 * width, centre + 0.5 * width
        if boundary == "shift":
            shift = np.where(lo < self.lower, self.lower - lo, 0.0) + np.where(hi > self.upper, self.upper - hi, 0.0)
            lo, hi = lo + shift, hi + shift
        lo, hi = np.maximum(lo, self.lower), np.minimum(hi, self.upper)
        return Region(lo, hi)

    def as_dict(self, x) -> dict:
        return {n: float(v) for n, v in zip(self.names, x)}
