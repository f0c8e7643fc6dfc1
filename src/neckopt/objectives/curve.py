"""Curve terms: a history against a target curve on the target's times — ``curve_mse`` (LS-OPT's
MSE, docs/reference/lsopt-methods.md §0), ``cora`` and ``iso18571`` (1 - rating;
docs/reference/rating-and-injury-metrics.md §2-3).  On the metamodel they are computed from the
*predicted curve* (one surface per target
time), never from a surface fitted to the term itself (LS-OPT's behaviour)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field

from ..metrics import cora, resample
from ..metrics.cora import CoraReference
from ..registry import Options
from .base import Term, TermOptions


class _CurveOptions(TermOptions):
    target: str = Field(description="'target_name.column'")


class CurveMSEOptions(_CurveOptions):
    """LS-OPT's MSE: mean over target points of ((model - target)/scale)²."""

    type: Literal["curve_mse"]
    scale: float | None = Field(None, gt=0, description="defaults to max |target|")


class CORAOptions(Options):
    """CORAplus 4.0.5 defaults (docs/reference/rating-and-injury-metrics.md §2.2)."""

    a_0: float = Field(0.05, gt=0, description="relative half-width of the inner corridor")
    b_0: float = Field(0.5, gt=0, description="relative half-width of the outer corridor")
    k: float = Field(2, gt=0, description="transition of the corridor rating between 1 and 0 (1 linear, 2 quadratic)")
    d_min: float = Field(0.01, ge=0, description="time shift rated 1 and under, as a share of the interval")
    d_max: float = Field(0.12, gt=0, description="time shift rated 0 and over, as a share of the interval")
    int_min: float = Field(
        0.8, gt=0, le=1, description="minimum overlap of the shifted curves (limits the shift search)"
    )
    k_v: float = Field(10, gt=0, description="transition exponent of the progression (shape) rating")
    k_g: float = Field(1, gt=0, description="transition exponent of the size rating")
    k_p: float = Field(1, gt=0, description="transition exponent of the phase-shift rating")
    g_v: float = Field(0.5, ge=0, description="weight of the progression rating")
    g_g: float = Field(0.25, ge=0, description="weight of the size rating")
    g_p: float = Field(0.25, ge=0, description="weight of the phase-shift rating")
    g_1: float = Field(0.5, ge=0, description="weight of the corridor method")
    g_2: float = Field(0.5, ge=0, description="weight of the cross-correlation method")
    a_thres: float = Field(0.03, ge=0, description="automatic interval: threshold of its start (fraction of Y_norm)")
    b_thres: float = Field(0.075, ge=0, description="automatic interval: threshold of its end")
    a_eval: float = Field(0.01, ge=0, description="automatic interval: its extension")
    b_delta_end: float = Field(0.2, ge=0, description="automatic interval: band that shortens its end (0: off)")


class ISO18571Options(Options):
    """ISO/TS 18571 parameters (docs/reference/rating-and-injury-metrics.md §3.2)."""

    k_z: Literal[1, 2, 3] = Field(2, description="exponent of the corridor score")
    k_p: Literal[1, 2, 3] = Field(1, description="exponent of the phase score")
    k_m: Literal[1, 2, 3] = Field(1, description="exponent of the magnitude score")
    eps_m: float = Field(0.5, gt=0, description="magnitude error scored 0 and over")
    e_s: float = Field(2.0, gt=0, description="slope error scored 0 and over")
    init_min: float = Field(
        0.8, gt=0, lt=1, description="1 - the largest phase shift searched, as a share of the interval"
    )
    a_0: float = Field(0.05, gt=0, description="relative half-width of the inner corridor")
    b_0: float = Field(0.5, gt=0, description="relative half-width of the outer corridor")
    rate: float = Field(10_000.0, gt=0, le=1e7, description="resampling rate in Hz (the standard asks for 10 kHz)")


class _RatingOptions(_CurveOptions):
    t_min: float | None = Field(None, description="start of the interval of evaluation, s")
    t_max: float | None = Field(None, description="end of the interval of evaluation, s")


class CORATermOptions(_RatingOptions):
    """1 - CORA rating of a history against a target curve (minimised)."""

    type: Literal["cora"]
    interval: Literal["explicit", "auto"] = Field(
        "explicit", description="auto: the reconstructed automatic interval of CORA [L]"
    )
    options: CORAOptions = Field(CORAOptions(), description="CORA's parameters (CORAplus 4.0.5 defaults)")


class ISO18571TermOptions(_RatingOptions):
    """1 - ISO/TS 18571 rating of a history against a target curve (minimised)."""

    type: Literal["iso18571"]
    options: ISO18571Options = Field(ISO18571Options(), description="ISO/TS 18571's parameters")


@dataclass
class CurveTerm(Term):
    """A history against a target curve, on the target's times.  Runs and surfaces go through
    the same path: the model curve is sampled at the target times (what the history surfaces
    predict)."""

    name: str
    weight: float
    response: str
    t: np.ndarray
    y: np.ndarray
    scale: float
    kind: str = "curve_mse"
    options: dict = field(default_factory=dict)
    _cora: CoraReference | None = field(default=None, init=False, repr=False)  # prepared on first use

    needs = "history"

    @classmethod
    def build(cls, options, study, name):
        t, y = study.target_curve(options.target)
        scale = getattr(options, "scale", None) or (float(np.max(np.abs(y))) or 1.0)
        return cls(name, options.weight, options.response, t, y, scale, options.type, _rating_options(options))

    @property
    def smooth(self) -> bool:
        return self.kind == "curve_mse"

    @property
    def output(self) -> str:
        return self.name

    def from_run(self, histories, scalars) -> float:
        t, y = histories[self.response]
        return self.value(resample(t, y, self.t))

    def value(self, model_at_t: np.ndarray) -> float:
        if self.kind == "curve_mse":
            return float(np.mean(self.residuals(model_at_t) ** 2))
        if self.kind == "cora":
            if self._cora is None:
                self._cora = CoraReference(self.t, self.y, **self.options)
            return 1.0 - self._cora.rate(model_at_t)["total"]
        return 1.0 - rate_curve(self.kind, self.t, self.y, model_at_t, self.options)

    def residuals(self, model_at_t: np.ndarray) -> np.ndarray:
        return (model_at_t - self.y) / self.scale

    def from_prediction(self, pred: dict, jac: dict | None = None):
        """Value (and, for the MSE, the gradient when ``jac`` is given) from the predicted curve."""
        m = pred[self.name]
        if jac is None or not self.smooth:
            return self.value(m), None
        r = self.residuals(m)
        return float(np.mean(r**2)), (2.0 / len(r)) * (r @ jac[self.name]) / self.scale


class CurveMSETerm(CurveTerm):
    Options = CurveMSEOptions


class CORATerm(CurveTerm):
    Options = CORATermOptions


class ISO18571Term(CurveTerm):
    Options = ISO18571TermOptions


class CurveDistanceOptions(_CurveOptions):
    """A distance between a response curve and a target curve as point sets (LS-OPT's curve
    mapping): both curves scaled by the target's extent along each axis, so abscissa and ordinate
    weigh alike; on a run the response's own points are used (a hysteresis loop, a crossplot, a
    curve sampled elsewhere), on the metamodel its prediction at the target's abscissa."""

    type: Literal["curve_mapping", "frechet", "dtw"] = Field(
        description="curve_mapping: partial curve mapping (LS-OPT's); frechet: the discrete Fréchet distance; "
        "dtw: dynamic time warping"
    )


class CurveDistanceTerm(CurveTerm):
    Options = CurveDistanceOptions
    follows_loops = True

    @property
    def smooth(self) -> bool:
        return False

    def from_run(self, histories, scalars) -> float:
        t, y = histories[self.response]
        return self._distance(np.asarray(t, float), np.asarray(y, float))

    def value(self, model_at_t: np.ndarray) -> float:
        return self._distance(self.t, np.asarray(model_at_t, float))

    def _distance(self, x, y) -> float:
        from ..metrics import dtw, frechet, partial_curve_mapping

        sx = float(np.ptp(self.t)) or 1.0
        sy = float(np.ptp(self.y)) or 1.0
        ref = np.column_stack([self.t / sx, self.y / sy])
        cur = np.column_stack([x / sx, y / sy])
        return {"curve_mapping": partial_curve_mapping, "frechet": frechet, "dtw": dtw}[self.kind](ref, cur)


def rate_curve(kind: str, t, reference, comparison, options: dict) -> float:
    """CORA or ISO/TS 18571 total rating of ``comparison`` against ``reference`` on times ``t``."""
    opts = dict(options)
    t_min, t_max = opts.pop("t_min", None), opts.pop("t_max", None)
    if kind == "cora":
        return cora(t, reference, comparison, t_min=t_min, t_max=t_max, **opts)["total"]
    from ..metrics import iso18571  # numba's kernel: loaded when a study rates with ISO/TS 18571

    rate = opts.pop("rate", 10_000.0)
    return iso18571((t, reference), (t, comparison), rate=rate, t_min=t_min, t_max=t_max, **opts)["total"]


def _rating_options(term) -> dict:
    if term.type in ("curve_mse", "curve_mapping", "frechet", "dtw"):
        return {}
    opts = term.options.model_dump()
    opts.update(t_min=term.t_min, t_max=term.t_max)
    if term.type == "cora" and term.interval == "auto":
        opts["interval"] = "auto"
    return opts
