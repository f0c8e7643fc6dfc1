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

    def to_unit_axis(self, k: int, values) -> np.ndarray:
        """The allowed ``values`` of variable ``k`` inside the region, in normalised coordinates
        (the nearest one when none lies inside)."""
        v = np.asarray(values, float)
        inside = v[(v >= self.lower[k] - 1e-12 * self.width[k]) & (v <= self.upper[k] + 1e-12 * self.width[k])]
        if not len(inside):
            inside = v[[np.argmin(np.abs(v - self.centre[k]))]]
        return 2.0 * (inside - self.centre[k]) / self.width[k]

    def contains(self, x, tol: float = 1e-12) -> np.ndarray:
        x = np.atleast_2d(x)
        w = self.width * tol
        return np.all((x >= self.lower - w) & (x <= self.upper + w), axis=1)


@dataclass(frozen=True)
class Space:
    """The design space: parameter names, their bounds and, for integer, discrete and categorical
    parameters, the allowed values (``levels``; a categorical parameter's are the indices of its
    ``choices``).  Points are arrays of numbers; :meth:`as_dict` gives the values the evaluator
    sees (a choice by name, an integer as an int)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    levels: tuple = ()  # per parameter: None or a sorted array of allowed values
    choices: tuple = ()  # per parameter: None or the list of named options
    integer: tuple = ()  # per parameter: the values are ints
    noise: tuple = ()  # per parameter: a noise variable (its region is always its whole range)
    scatter: tuple = ()  # per parameter: the standard deviation of its distribution, or 0

    @classmethod
    def from_study(cls, spec) -> "Space":
        names = tuple(spec.parameters)
        ps = [spec.parameters[n] for n in names]
        lo = np.array([p.lower for p in ps], float)
        hi = np.array([p.upper for p in ps], float)
        levels = tuple(None if p.levels is None else np.array(p.levels, float) for p in ps)
        return cls(
            names,
            lo,
            hi,
            levels,
            tuple(p.choices for p in ps),
            tuple(p.type == "integer" for p in ps),
            tuple(p.noise for p in ps),
            tuple(p.scatter for p in ps),
        )

    @property
    def discrete(self) -> list[int]:
        """The indices of the parameters that take only listed values."""
        return [i for i, lv in enumerate(self.levels) if lv is not None]

    @property
    def min_width(self) -> np.ndarray:
        """The narrowest region per parameter: a discrete parameter's widest gap between allowed
        values (so that a region holds two of them and a surface can tell them apart); a
        scattering one's ±3 standard deviations (its scatter stays on the surfaces); else 0."""
        gaps = (
            np.array([0.0 if lv is None else float(np.max(np.diff(lv))) for lv in self.levels])
            if self.levels
            else np.zeros(len(self.names))
        )
        return np.maximum(gaps, 6.0 * np.asarray(self.scatter, float)) if self.scatter else gaps

    @property
    def design(self) -> np.ndarray:
        """The indices of the design variables (those an optimiser chooses: not noise)."""
        return np.array([i for i in range(len(self.names)) if not (self.noise and self.noise[i])], int)

    def snap(self, X) -> np.ndarray:
        """Each discrete coordinate of the points ``X`` moved to its nearest allowed value (the lower
        one on a tie)."""
        X = np.array(X, float)
        out = np.atleast_2d(X).copy()
        for i in self.discrete:
            lv = self.levels[i]
            j = np.clip(np.searchsorted(lv, out[:, i]), 1, len(lv) - 1)
            lower_is_nearer = out[:, i] - lv[j - 1] <= lv[j] - out[:, i]
            out[:, i] = np.where(lower_is_nearer, lv[j - 1], lv[j])
        return out.reshape(X.shape)

    def clip(self, X) -> np.ndarray:
        """The points ``X`` with every coordinate inside its bounds (a point a rounding put 1 ulp
        outside, at ``lower - 2e-18``, back on its bound)."""
        return np.clip(np.asarray(X, float), self.lower, self.upper)

    def from_dict(self, values: dict) -> np.ndarray:
        """The point of stored parameter values (a choice's name becomes its index)."""
        return np.array(
            [
                self.choices[i].index(values[n]) if self.choices and self.choices[i] is not None else values[n]
                for i, n in enumerate(self.names)
            ],
            float,
        )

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
        width = np.minimum(np.maximum(np.asarray(width, float), self.min_width), self.upper - self.lower)
        lo, hi = centre - 0.5 * width, centre + 0.5 * width
        if boundary == "shift":
            shift = np.where(lo < self.lower, self.lower - lo, 0.0) + np.where(hi > self.upper, self.upper - hi, 0.0)
            lo, hi = lo + shift, hi + shift
        lo, hi = np.maximum(lo, self.lower), np.minimum(hi, self.upper)
        if any(self.noise):  # no optimiser moves a noise variable
            mask = np.asarray(self.noise, bool)
            lo, hi = np.where(mask, self.lower, lo), np.where(mask, self.upper, hi)
        return Region(lo, hi)

    def as_dict(self, x) -> dict:
        out = {}
        for i, (n, v) in enumerate(zip(self.names, x)):
            if self.choices and self.choices[i] is not None:
                out[n] = self.choices[i][int(round(float(v)))]
            elif self.integer and self.integer[i]:
                out[n] = int(round(float(v)))
            else:
                out[n] = float(v)
        return out
