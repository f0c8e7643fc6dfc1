"""A study's probabilistic problem, as the ``monte_carlo`` strategy and its analysis share it:
the variables' distributions in parameter order, the constraint bounds as events, and a FORM
result as a flat record.  ``spec`` is a study's spec (duck-typed: ``parameters``, ``constraints``)."""

from __future__ import annotations

from .distributions import marginal

#: samples drawn by default: on the metamodel (cheap), through the evaluator
DEFAULT_SAMPLES = {"metamodel": 100_000, "direct": 1000}
#: importance samples around each FORM design point
DEFAULT_IMPORTANCE_SAMPLES = {"metamodel": 20_000, "direct": 200}


def marginals(spec, at=None) -> list:
    """Each parameter's distribution in order: a design variable's around its start value (or its
    value in the point ``at``; one without a distribution: a point mass there, as a normal of
    zero spread is not one, ``None``), a noise variable's as declared."""
    out = []
    for i, p in enumerate(spec.parameters.values()):
        mean = p.start_value if at is None else float(at[i])
        if p.distribution is None:
            out.append(None)
            continue
        d = p.distribution.model_dump(exclude_none=True)
        out.append(marginal(d) if p.noise else marginal(d, mean=mean))
    return out


def sample_at(spec, at, n: int, rng, method: str = "random"):
    """``n`` points: the scattering variables drawn around the point ``at`` (noise variables by
    their own distributions), the others at their value in ``at``."""
    import numpy as np

    from .distributions import sample

    ms = marginals(spec, at)
    idx = [i for i, m in enumerate(ms) if m is not None]
    X = np.tile(np.asarray(at, float), (n, 1))
    X[:, idx] = sample([ms[i] for i in idx], n, rng, method)
    return X


def limit_bounds(spec) -> list[tuple[str, str, float, str, float | None]]:
    """``(constraint name, response, threshold, side, target probability or None)`` of every
    constraint bound: the event is the response above ``upper`` (side upper) or below ``lower``."""
    out = []
    for c in spec.constraints:
        name = c.name or c.response
        if c.upper is not None:
            out.append((name, c.response, float(c.upper), "upper", c.probability))
        if c.lower is not None:
            out.append((name, c.response, float(c.lower), "lower", c.probability))
    return out


def reliability_row(r, s: dict, names) -> dict:
    """A :func:`~neckopt.probabilistic.form` result ``r`` and its importance sampling ``s`` as a flat record."""
    return {
        "beta": r.beta,
        "form_probability": r.probability,
        "converged": r.converged,
        "evaluations": r.evaluations,
        "design_point": dict(zip(names, map(float, r.design_point))),
        "importance": dict(zip(names, map(float, r.importance))),
        "is_probability": s["probability"],
        "is_ci_low": s["ci"][0],
        "is_ci_high": s["ci"][1],
        "is_cov": s["cov"],
        "is_samples": s["samples"],
    }
