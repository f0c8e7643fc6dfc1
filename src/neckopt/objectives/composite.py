"""The study's composite objective and constraints, from simulated runs and from surfaces.

The objective is ``Σ weight · term``; terms (docs/keywords.md, Objective and constraints):
  * ``curve_mse`` — LS-OPT MSE of a history against a target curve (:func:`metrics.curve_mse`);
    on the metamodel it is computed from the *predicted curve* (one surface per target time),
    never from a surface fitted to the MSE itself (LS-OPT's behaviour, docs/reference/lsopt-methods.md §0);
  * ``response`` — a scalar response, minimised, or maximised (its negative is minimised).
  * ``cora`` / ``iso18571`` — 1 - the rating of a history against a target (metrics.cora,
    metrics.iso18571), also from the predicted curve; their gradients are finite differences.
Constraints ``lower <= response <= upper`` are written ``g <= 0`` with ``g`` scaled by |bound|.

On the metamodel a composite that cannot be computed where the optimiser looks, and an optimiser
that runs past :data:`OPTIMIZER_SECONDS`, stop the study with a message (:class:`StudyFailed`).
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import StudyFailed
from ..metrics import resample
from ..surrogate import PolynomialSurface
from ..terms import model_gradient, model_matrix
from .base import TERMS, rating_pairs, term_name
from .curve import CurveTerm, rate_curve
from .scalar import ScalarTerm

#: s one metamodel optimisation (an iteration's) may take; the heaviest shipped study needs
#: about 3 s an iteration (BENCHMARKS.md), so past this it is not searching, it is stuck
OPTIMIZER_SECONDS = 900.0


@dataclass
class ConstraintBound:
    name: str
    response: str
    bound: float
    side: str  # "upper" or "lower"
    probability: float | None = None  # a probabilistic constraint: P(beyond the bound) at most this

    @property
    def scale(self) -> float:
        return abs(self.bound) if self.bound != 0 else 1.0

    def g(self, value: float) -> float:
        v = (value - self.bound) if self.side == "upper" else (self.bound - value)
        return v / self.scale

    def dg(self, grad: np.ndarray) -> np.ndarray:
        return (grad if self.side == "upper" else -grad) / self.scale


class Composite:
    """Objective terms and constraints of a study."""

    def __init__(self, study):
        s = study.spec
        self.terms = [TERMS.get(t.type).build(t, study, term_name(t, i)) for i, t in enumerate(s.terms)]
        #: several objectives: (name, +1 minimised / -1 maximised, their terms' names); one: empty
        self.groups = []
        if s.multi_objective:
            start = 0
            for o in s.objectives:
                names = [t.name for t in self.terms[start : start + len(o.terms)]]
                self.groups.append((o.name, 1.0 if o.goal == "min" else -1.0, names))
                start += len(o.terms)
        self.scalar_responses = [n for n, k in study.response_kinds.items() if k == "scalar"]
        self.names = list(s.parameters)
        self.inputs = study.inputs
        self.composites = {}  # name -> Expression, in the order they are computed
        if s.composites:
            from ..expressions import compiled, expression_order

            exprs = {n: compiled(t) for n, t in s.composites.items()}
            self.composites = {n: exprs[n] for n in expression_order(exprs)}
        self.constraints = []
        for c in s.constraints:
            base = c.name or f"{c.response}"
            if c.upper is not None:
                self.constraints.append(ConstraintBound(f"{base}_upper", c.response, c.upper, "upper", c.probability))
            if c.lower is not None:
                self.constraints.append(ConstraintBound(f"{base}_lower", c.response, c.lower, "lower", c.probability))
        # histories rated (CORA and ISO/TS 18571) for every run
        self.ratings = [
            (
                r.response,
                *study.target_curve(r.target),
                {"t_min": getattr(r, "t_min", None), "t_max": getattr(r, "t_max", None)},
            )
            for r in rating_pairs(s)
        ]

    def rate_run(self, histories: dict) -> dict:
        """``{"cora:<response>": .., "iso18571:<response>": .., "cora:mean": .., "iso18571:mean": ..}``."""
        out = {}
        for kind in ("cora", "iso18571"):
            vals = []
            for resp, tt, yy, opts in self.ratings:
                t, y = histories[resp]
                try:
                    v = rate_curve(kind, tt, yy, resample(t, y, tt), opts)
                except ValueError:
                    v = float("nan")
                out[f"{kind}:{resp}"] = v
                vals.append(v)
            if vals:
                out[f"{kind}:mean"] = float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")
        return out

    @property
    def curve_terms(self) -> list[CurveTerm]:
        return [t for t in self.terms if isinstance(t, CurveTerm)]

    @property
    def term_names(self) -> list[str]:
        return [t.name for t in self.terms]

    @property
    def objective_names(self) -> list[str]:
        return [g[0] for g in self.groups]

    def objectives(self, values: dict) -> list[float]:
        """Each objective's value, minimised (a maximised one negated), from term values."""
        weight = {t.name: t.weight for t in self.terms}
        return [sign * float(sum(weight[n] * values[n] for n in names)) for _, sign, names in self.groups]

    # -------------------------------------------------------------- from simulated runs
    def evaluate_run(self, scalars: dict, histories: dict) -> tuple[dict, float, float]:
        """``(term values, objective, max constraint violation)`` of one simulated run; with several
        objectives the values hold each objective under its name (as it is: a maximised one not
        negated), and the objective is the first one's minimised value."""
        values = {t.name: t.from_run(histories, scalars) for t in self.terms}
        viol = max([0.0] + [c.g(scalars[c.response]) for c in self.constraints])
        if self.groups:
            objs = self.objectives(values)
            values.update({name: sign * v for (name, sign, _), v in zip(self.groups, objs)})
            return values, objs[0], viol
        # a standard-deviation term is the metamodel's: one run has no spread
        obj = float(sum(t.weight * values[t.name] for t in self.terms if not t.scatter_term))
        return values, obj, viol

    @property
    def needs_scatter(self) -> bool:
        """A probabilistic constraint or a standard-deviation term: the optimum's quality is the
        metamodel's to tell, not a run's (reliability-based or robust design)."""
        return any(c.probability is not None for c in self.constraints) or any(t.scatter_term for t in self.terms)

    def curve_samples(self, histories: dict) -> dict:
        """Each curve term's response sampled at its target times (what history surfaces fit)."""
        out = {}
        for t in self.curve_terms:
            tt, yy = histories[t.response]
            out[t.name] = resample(tt, yy, t.t)
        return out

    def surface_data(self, records, n: int):
        """``(X, scalars, curves)`` of the successful ``records``: what the surfaces are fitted to
        (:func:`neckopt.surrogate.fit_surfaces`) — every scalar response, and every curve term's
        response at the target times."""
        ok = [r for r in records if r.ok]
        X = np.array([r.x for r in ok], float).reshape(len(ok), n)
        scalars = {name: np.array([r.scalars[name] for r in ok]) for name in self.scalar_responses}
        samples = [self.curve_samples(r.histories) for r in ok]
        curves = {t.name: np.array([s[t.name] for s in samples]) for t in self.curve_terms}
        return X, scalars, curves

    # -------------------------------------------------------------- on surfaces
    def surrogate(self, scalars: dict, curves: dict) -> "SurrogateObjective":
        """The composite on fitted surfaces (:class:`~neckopt.surrogate.Surfaces`' order)."""
        return SurrogateObjective(self, scalars, curves)


class _MSEForm(NamedTuple):
    """The curve-MSE terms in QR form (:meth:`SurrogateObjective._mse_form`)."""

    R: np.ndarray  # weighted, stacked R̃ of every curve-MSE term
    q: np.ndarray
    const: float
    per: dict  # term name -> (R̃, q̃, ẽ), unweighted
    rest: list  # the other objective terms, evaluated from predictions


class SurrogateObjective:
    """The composite objective and constraints on fitted surfaces.

    All surfaces of an iteration share the region and term set, so their coefficients are
    stacked and one model row gives every predicted curve sample and scalar (one product per
    evaluation: the metamodel optimiser calls this thousands of times)."""

    def __init__(self, composite: Composite, scalars: dict, curves: dict):
        self.terms, self.cons = composite.terms, composite.constraints
        self.composites = getattr(composite, "composites", {})
        self._names, self._inputs = getattr(composite, "names", []), getattr(composite, "inputs", None)
        self.surfaces = {**curves, **scalars}
        self.scalar_names, self.term_names = list(scalars), [t.name for t in self.terms]
        self._deadline, self._limited = None, ("", 0.0)
        self._last_jacobian = None
        first = next(iter(self.surfaces.values()))
        self.region = first.region
        polynomials = [s for s in self.surfaces.values() if isinstance(s, PolynomialSurface)]
        self._stacked = len(polynomials) == len(self.surfaces) and all(
            np.array_equal(s.E, first.E) for s in polynomials
        )
        if self._stacked:  # polynomials of one term set: one model row for everything
            self.E = first.E
            self._slices, cols, start = {}, [], 0
            for name, srf in self.surfaces.items():
                m = srf.coef.shape[1]
                self._slices[name] = slice(start, start + m)
                cols.append(srf.coef)
                start += m
            self._C = np.hstack(cols)
            self._mse = self._mse_form()

    def _mse_form(self):
        """The curve-MSE terms as least-squares residuals on the model row φ (stacked case).

        A term's MSE is ‖Cᵀφ − y‖² / (P s²) with C the p x P coefficients of its history surface.
        With Cᵀ = QR (reduced QR) it equals (‖Rφ − Qᵀy‖² + ‖y − QQᵀy‖²) / (P s²): exact, both
        parts non-negative (no cancellation), and O(p²) per evaluation instead of O(pP) — the
        optimiser calls it tens of thousands of times per iteration.  Per term ``(R̃, q̃, ẽ)`` with
        the 1/(√P s) folded in, the weighted stack of all of them, and the other terms."""
        per = {}
        for t in self.terms:
            if not (isinstance(t, CurveTerm) and t.kind == "curve_mse"):
                continue
            Q, R = np.linalg.qr(self._C[:, self._slices[t.name]].T)
            f = 1.0 / (np.sqrt(len(t.y)) * t.scale)
            qy = Q.T @ t.y
            per[t.name] = (f * R, f * qy, f * f * max(float(t.y @ t.y - qy @ qy), 0.0))
        if not per:
            return None
        w = {t.name: np.sqrt(t.weight) for t in self.terms if t.name in per}
        R = np.vstack([w[n] * per[n][0] for n in per])
        q = np.concatenate([w[n] * per[n][1] for n in per])
        const = sum(w[n] ** 2 * per[n][2] for n in per)
        return _MSEForm(R, q, const, per, [t for t in self.terms if t.name not in per])

    @contextlib.contextmanager
    def time_limit(self, seconds: float, what: str):
        """Within the block, a call past ``seconds`` raises :class:`StudyFailed` naming ``what``."""
        self._deadline, self._limited = time.monotonic() + seconds, (what, seconds)
        try:
            yield self
        finally:
            self._deadline = None

    def _tick(self):
        if self._deadline is not None and time.monotonic() > self._deadline:
            what, seconds = self._limited
            self._deadline = None
            raise StudyFailed(
                f"{what} ran past its time limit ({seconds:g} s) and the study stopped; a "
                "composite that is slow to compute, or optimiser limits too large "
                "(strategy.asa.limit_generated)?"
            )

    def predict(self, x) -> dict:
        self._tick()
        if not self._stacked:
            pred = {k: np.atleast_1d(s.predict(np.asarray(x, float))) for k, s in self.surfaces.items()}
        else:
            row = model_matrix(self.region.to_unit(x)[None, :], self.E)[0] @ self._C
            pred = {k: row[s] for k, s in self._slices.items()}
        return self._with_composites(pred, x) if self.composites else pred

    def _with_composites(self, pred: dict, x) -> dict:
        """The composites computed from the predicted scalar responses at ``x`` (LS-OPT computes
        composites from the response surfaces, never fits one to a composite)."""
        from ..expressions import ExpressionError

        name = None
        try:
            env = {
                **self._inputs(dict(zip(self._names, map(float, x)))),
                **{k: float(v[0]) for k, v in pred.items() if k in self.scalar_names},
            }
            for name, expr in self.composites.items():
                env[name] = expr.evaluate(env)
                pred[name] = np.atleast_1d(env[name])
        except ExpressionError as exc:
            point = ", ".join(f"{n} = {float(v):.6g}" for n, v in zip(self._names, x))
            raise StudyFailed(
                f"{'' if name is None else f'composite {name!r}: '}{exc}, on the metamodel at "
                f"{point}: a composite is computed from the predicted responses wherever the "
                "optimiser looks, so it must be defined over the whole region; the study "
                "stopped"
            ) from None
        return pred

    def predict_outputs(self, X, names) -> dict:
        """Predictions of the named outputs only at many points (the history surfaces are the big ones)."""
        self._tick()
        if set(names) & set(self.composites):  # composites: point by point from the predictions
            rows = [self.predict(x) for x in np.atleast_2d(X)]
            return {k: np.array([r[k] for r in rows]).reshape(len(rows), -1) for k in names}
        if not self._stacked:
            return {k: np.asarray(self.surfaces[k].predict(X)).reshape(len(X), -1) for k in names}
        Phi = model_matrix(self.region.to_unit(X), self.E)
        return {k: Phi @ self._C[:, self._slices[k]] for k in names}

    def predict_many(self, X) -> dict:
        """Predictions at many points at once: ``{name: (M x m)}``."""
        self._tick()
        X = np.atleast_2d(np.asarray(X, float))
        if not self._stacked:
            return {k: np.asarray(s.predict(X)).reshape(len(X), -1) for k, s in self.surfaces.items()}
        P = model_matrix(self.region.to_unit(X), self.E) @ self._C
        return {k: P[:, s] for k, s in self._slices.items()}

    def term_values_many(self, X) -> dict:
        """Objective-term values at many points (the MSE vectorised, ratings one by one)."""
        self._tick()
        X = np.atleast_2d(np.asarray(X, float))
        out, shortcut = {}, self._mse.per if self._stacked and self._mse is not None else {}
        if shortcut:
            Phi = model_matrix(self.region.to_unit(X), self.E)
            for name, (R, q, e) in shortcut.items():
                r = Phi @ R.T - q
                out[name] = np.einsum("ij,ij->i", r, r) + e
        rest = [t for t in self.terms if t.name not in shortcut]
        need = {t.output for t in rest}
        pred = self.predict_outputs(X, need) if need else {}
        for t in rest:
            if isinstance(t, CurveTerm) and t.kind == "curve_mse":
                out[t.name] = np.mean(((pred[t.name] - t.y) / t.scale) ** 2, axis=1)
            elif isinstance(t, CurveTerm):
                out[t.name] = np.array([t.value(row) for row in pred[t.name]])
            elif isinstance(t, ScalarTerm) and t.scatter_term:  # point by point, from the gradients
                out[t.name] = np.array([t.from_prediction(None, self.jacobian(x))[0] for x in X])
            elif isinstance(t, ScalarTerm):
                out[t.name] = t.sign * pred[t.response][:, 0]
            else:  # a plug-in term: one point at a time
                out[t.name] = np.array([t.from_prediction({t.output: row})[0] for row in pred[t.output]])
        return out

    def objectives_many(self, X, groups) -> np.ndarray:
        """The minimised objectives ``groups`` (a composite's ``(name, sign, term names)``) at many
        points: (points x objectives)."""
        values = self.term_values_many(X)
        weight = {t.name: t.weight for t in self.terms}
        return np.column_stack([sign * sum(weight[n] * values[n] for n in names) for _, sign, names in groups])

    def constraints_many(self, X) -> np.ndarray:
        """The scaled constraints ``g <= 0`` at many points: (points x constraints)."""
        X = np.atleast_2d(np.asarray(X, float))
        if not self.cons:
            return np.zeros((len(X), 0))
        pred = self.predict_outputs(X, list(dict.fromkeys(c.response for c in self.cons)))
        return np.column_stack([[c.g(float(v)) for v in pred[c.response][:, 0]] for c in self.cons])

    def jacobian(self, x) -> dict:
        """The predictions' derivatives at ``x`` (the last point's kept: an optimiser asks for the
        objective's and the constraints' at one point, and a composite's are 2n predictions)."""
        key = np.asarray(x, float).tobytes()
        if self._last_jacobian is not None and self._last_jacobian[0] == key:
            return self._last_jacobian[1]
        if not self._stacked:
            jac = {k: np.atleast_2d(s.gradient(np.asarray(x, float))) for k, s in self.surfaces.items()}
        else:
            G = model_gradient(self.region.to_unit(x), self.E) * (2.0 / self.region.width)[None, :]
            J = self._C.T @ G
            jac = {k: J[s] for k, s in self._slices.items()}
        if self.composites:  # central differences of the composites
            h = 1e-6 * self.region.width
            cols = {name: [] for name in self.composites}
            for k in range(len(x)):
                e = np.zeros(len(x))
                e[k] = h[k]
                up, down = self.predict(x + e), self.predict(x - e)
                for name in self.composites:
                    cols[name].append((up[name][0] - down[name][0]) / (2 * h[k]))
            jac.update({name: np.array(c)[None, :] for name, c in cols.items()})
        self._last_jacobian = (key, jac)
        return jac

    def fun(self, x) -> float:
        self._tick()
        if self._stacked and self._mse is not None:
            m = self._mse
            phi = model_matrix(self.region.to_unit(x)[None, :], self.E)[0]
            r = m.R @ phi - m.q
            pred = self.predict(x) if m.rest else {}
            return float(r @ r + m.const + sum(t.weight * self._value(t, x, pred) for t in m.rest))
        pred = self.predict(x)
        return float(sum(t.weight * self._value(t, x, pred) for t in self.terms))

    def _value(self, t, x, pred) -> float:
        """A term's value at ``x`` (a standard-deviation term from the Jacobian there)."""
        if t.scatter_term:
            return t.from_prediction(pred, self.jacobian(x))[0]
        return t.from_prediction(pred)[0]

    @property
    def smooth(self) -> bool:
        """All terms have analytic gradients (rating terms do not: the optimiser differences them)."""
        return all(getattr(t, "smooth", True) for t in self.terms)

    def grad(self, x) -> np.ndarray:
        self._tick()
        g = np.zeros(len(x))
        terms = self.terms
        if self._stacked and self._mse is not None:
            m = self._mse
            z = self.region.to_unit(x)
            phi = model_matrix(z[None, :], self.E)[0]
            G = model_gradient(z, self.E) * (2.0 / self.region.width)[None, :]  # (p x n)
            g += 2.0 * ((m.R @ phi - m.q) @ m.R) @ G
            terms = m.rest
            if not terms:
                return g
        pred, jac = self.predict(x), self.jacobian(x)
        for t in terms:
            g += t.weight * t.from_prediction(pred, jac)[1]
        return g

    def term_values(self, x) -> dict:
        pred = self.predict(x)
        return {t.name: self._value(t, x, pred) for t in self.terms}

    def constraints(self, x) -> np.ndarray:
        self._tick()
        pred = self.predict(x)
        return np.array([c.g(float(pred[c.response][0])) for c in self.cons])

    def constraints_jac(self, x) -> np.ndarray:
        self._tick()
        jac = self.jacobian(x)
        return np.array([c.dg(jac[c.response][0]) for c in self.cons]).reshape(len(self.cons), len(x))

    def problem(self):
        """The :class:`~neckopt.optimize.Problem` of minimising this inside the region."""
        from ..optimize import Problem

        cons = bool(self.cons)
        return Problem(
            self.fun,
            self.region.lower,
            self.region.upper,
            grad=self.grad if self.smooth else None,
            constraints=self.constraints if cons else None,
            constraints_jac=self.constraints_jac if cons else None,
            smooth=self.smooth,
        )
