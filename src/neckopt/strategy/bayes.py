"""``bayes``: the posterior of the parameters given the target curves, sampled with emcee's
ensemble sampler, and posterior predictive bands of every curve (also of load cases left out of
the likelihood, ``predict``).  The numbers are :mod:`neckopt.probabilistic.posterior`'s.

A strategy, not an ``analysis:`` block after a surface study: the posterior decides which runs
are made (``direct``: every proposal of the sampler is a run; ``metamodel``: the design is
refined where the posterior lives) and when the study ends (R-hat, ESS, the posterior's moments),
which an analysis of finished runs cannot do.

* ``mode: direct`` — MCMC through the evaluator, for cheap models.  Iteration k is a block of
  ``steps`` ensemble steps; each half-step of the walkers is one round of runs.  A failed run or
  a point outside the bounds has zero posterior (the proposal is refused; nothing is run outside).
* ``mode: metamodel`` — Kriging history surfaces (the emulator) over a space-filling design of
  ``initial_points``; each iteration samples the posterior on them, with the emulator's
  predictive covariance (along its basis curves) added to the noise's, then runs
  ``refine_points`` new points: the emulator's best fit (its mean curves' highest posterior, or
  with their variance when a run is there), and where posterior mass × emulator variance is
  largest (the posterior draws with the largest variance, greedily, each pick lowering the
  variance of the others by the GP's conditional covariance).  The study ends when two
  successive samplings have converged, the emulator's error at the posterior is small against
  the noise (its χ², ``_emulator_share``, ≤ 1) and the posterior's mean and sd of every
  parameter moved by less than ``moments`` sd between them.

The likelihood is built from the objective's curve terms (their response against their target at
the target's times; a rating term's residuals, not its rating), per curve with the target's
``noise`` or the noise marginalised.  Residual correlation (``correlation: auto``): each curve's
effective sample count from the lag-1 autocorrelation of its residuals at the best run so far
(highest likelihood), fixed after the first block (direct) or per iteration (metamodel); the
first block is burn-in in any case.  Every random choice derives from the study seed, so a resumed
study replays the same chain and its stored runs are reused.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..fileio import write_atomic
from ..probabilistic.posterior import (
    CurveLikelihood,
    EnsembleChain,
    Prior,
    converged,
    diagnostics,
    effective_count,
    likelihood_terms,
    predicted,
    summary,
)
from ..surrogate import one_blas_thread
from .base import IterationRecord, Outcome, Strategy, conclude_iteration
from .monte_carlo import SamplingMode

#: at most this many blocks of ``steps`` per posterior sampling on the metamodel
MAX_BLOCKS = 10
# R-hat's default is 1.05, not the 1.01 Vehtari et al. (2021) advise for 4 long chains: an ensemble's W
# walkers are W short chains, and with ~30 effective draws each R-hat itself scatters by a few
# hundredths (measured: 1.03 on an exact 2-D Gaussian after 2000 steps of 16 walkers, bulk ESS 470).
#: a walker this far (log posterior) below the median one is moved between iterations (metamodel)
STUCK_NATS = 10.0
#: the emulator's χ² at the posterior below which its error no longer shapes it (``_emulator_share``)
EMULATOR_SHARE = 1.0
#: posterior draws the refinement's acquisition is evaluated at
CANDIDATES = 300
#: starts of the search for the emulator's best fit (the best posterior draws, and the best run)
OPTIMUM_STARTS = 3
#: a new point closer than this fraction of every range to a run is that run
SAME_POINT = 1e-3


class BayesOptions(SamplingMode):
    """The ``strategy`` keys of ``bayes``."""

    walkers: Annotated[int, Field(ge=4, le=10_000)] | None = Field(
        None, description="bayes: walkers of the ensemble sampler (default max(16, 4 × parameters), even)"
    )
    steps: int = Field(
        500,
        ge=10,
        le=10_000_000,
        description="bayes: ensemble steps per block (direct: an iteration; metamodel: a block of a sampling)",
    )
    rhat: float = Field(
        1.05,
        gt=1,
        le=2,
        description="bayes: the largest rank-normalised split R-hat accepted, each walker a chain",
    )
    ess: int = Field(
        400,
        ge=10,
        le=10_000_000,
        description="bayes: the smallest bulk and tail effective sample size accepted",
    )
    initial_points: Annotated[int, Field(ge=3, le=100_000)] | None = Field(
        None,
        description="bayes, metamodel: runs of the first (space-filling) design (default 10 × parameters)",
    )
    refine_points: int = Field(
        4,
        ge=1,
        le=10_000,
        description="bayes, metamodel: new runs per iteration, where posterior mass × emulator variance is largest",
    )
    moments: float = Field(
        0.1,
        gt=0,
        le=10,
        description="bayes, metamodel: the study ends when every mean and sd "
        "moves by less than this many posterior sd (beyond the "
        "Monte Carlo error of the change)",
    )
    correlation: Literal["auto", "none"] = Field(
        "auto",
        description="bayes: auto — each curve counts n(1-ρ)/(1+ρ) independent samples, ρ its residuals' "
        "lag-1 autocorrelation at the best run (AR(1)); none — every sample independent",
    )
    predict: list[str] = Field(
        default_factory=list,
        description="bayes: load cases left out of the likelihood, only predicted (with bands)",
    )
    predictive_runs: int = Field(
        50,
        ge=0,
        le=100_000,
        description="bayes: posterior draws run through the evaluator for the predictive bands (0: none)",
    )


class Bayes(Strategy):
    Options = BayesOptions
    uses = (
        "type",
        "iterations",
        "mode",
        "walkers",
        "steps",
        "rhat",
        "ess",
        "initial_points",
        "refine_points",
        "moments",
        "correlation",
        "predict",
        "predictive_runs",
    )
    multi_objective = False
    stochastic = True  # a parameter's distribution is its prior

    @classmethod
    def check(cls, spec):
        st, out = spec.strategy, []
        if spec.multi_objective:
            return [(("objectives",), "strategy bayes builds its likelihood from one objective's curve terms")]
        for n, p in spec.parameters.items():
            if p.type != "continuous" or p.noise:
                out.append(
                    (
                        ("parameters", n),
                        f"strategy bayes samples continuous parameters; {n!r} is "
                        f"{'a noise variable' if p.noise else p.type}",
                    )
                )
        for i, c in enumerate(st.predict):
            if c not in spec.cases:
                out.append(
                    (
                        ("strategy", "predict", i),
                        f"unknown load case {c!r}; cases: {', '.join(spec.cases) or 'none'}",
                    )
                )
        curves = 0
        for i, t in enumerate(spec.objective.terms):
            if not hasattr(t, "target"):
                out.append(
                    (
                        ("objective", "terms", i),
                        f"strategy bayes builds its likelihood from curve terms (a "
                        f"response against a target); a {t.type} term has none",
                    )
                )
            elif t.response.split(".", 1)[0] not in st.predict or "." not in t.response:
                curves += 1
        if not curves and not out:
            out.append(
                (
                    ("strategy", "predict"),
                    "every curve term is in a predicted case: nothing is left for the likelihood",
                )
            )
        return out

    @classmethod
    def rates_runs(cls, spec) -> bool:
        """Through the evaluator every proposal is a run: ISO/TS 18571 (~0.3 s) would cost more than
        a cheap model; a study's ``ratings`` still ask for it."""
        return spec.strategy.mode != "direct"

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        st = spec.strategy
        if st.mode == "direct":
            return walkers(st, len(spec.parameters)) * st.steps
        return st.refine_points

    # ------------------------------------------------------------------ pieces
    def __init__(self, ctx):
        super().__init__(ctx)
        spec = self.spec
        self.W = walkers(self.st, self.space.n)
        self.prior = Prior(self.space.lower, self.space.upper, _prior_marginals(spec))
        self.terms = likelihood_terms(ctx.composite, self.st.predict)
        self.curves = [CurveLikelihood(t.name, t.y, _noise(spec, t)) for t in self.terms]
        self.best = (-np.inf, None)  # (log likelihood, record) of the best run so far

    def _predicted(self, response: str) -> bool:
        return predicted(response, self.st.predict)

    def _seed(self, *stream) -> int:
        return int(self.ctx.rng(*stream).integers(2**31))

    def first_design(self):
        if self.st.mode == "direct":
            return [
                (
                    f"the {self.W} walkers' start points, drawn from the prior",
                    self.prior.draw(self.W, self.ctx.rng(1, 0)),
                )
            ]
        return [(f"iteration 1: {self._n0()} points of a space-filling design over the bounds", self._design())]

    def _n0(self) -> int:
        return self.st.initial_points or 10 * self.space.n

    def _design(self):
        from ..doe import make_design

        return make_design("space_filling", self.space.full, self._n0(), "linear", self.ctx.rng(1, 0))

    def log_likelihood_runs(self, records) -> np.ndarray:
        """log L of simulated runs (−inf for a failed one).  The best run is remembered by the
        likelihood with every sample counted (a run's log L is linear in each curve's n_eff, so
        this ranking does not change when the effective counts are fixed)."""
        out = np.full(len(records), -np.inf)
        for i, r in enumerate(records):
            if not r.ok:
                continue
            samples = self.ctx.composite.curve_samples(r.histories)
            per = [float(c.log_likelihood(samples[c.name][None, :])[0]) for c in self.curves]
            ll = sum(per)
            out[i] = ll if np.isfinite(ll) else -np.inf
            full = sum(v * len(c.y) / c.n_eff for v, c in zip(per, self.curves))
            if np.isfinite(full) and full > self.best[0]:
                self.best = (full, r)
        return out

    def _fix_effective_counts(self) -> str:
        """With ``correlation: auto``, each curve's n_eff from its residuals at the best run."""
        if self.st.correlation != "auto" or self.best[1] is None:
            return ""
        samples = self.ctx.composite.curve_samples(self.best[1].histories)
        for c in self.curves:
            c.n_eff = effective_count(samples[c.name] - c.y)
        return (
            "effective samples "
            + ", ".join(f"{c.name} {c.n_eff:.0f}/{len(c.y)}" for c in self.curves)
            + f" (residuals of run {self.best[1].id})"
        )

    # ------------------------------------------------------------------ the study
    def run(self) -> Outcome:
        out = self._run_direct() if self.st.mode == "direct" else self._run_metamodel()
        if out.failed or self._chain is None:
            return out
        k = out.iterations + 1
        samples, logp = self._draws
        self._write(samples, logp, self._diag)
        if self.st.predictive_runs:
            self._predictive(samples, k)
        return out

    _chain = None

    def _run_direct(self) -> Outcome:
        ctx, st = self.ctx, self.st
        block = [1]

        def log_post(X):
            X = np.atleast_2d(X)
            lp = self.prior.log_pdf(X)
            inside = np.isfinite(lp)
            if inside.any():
                lp[inside] += self.log_likelihood_runs(ctx.evaluate(X[inside], block[0], "sample"))
            return lp

        chain = self._chain = EnsembleChain(log_post, self.prior.draw(self.W, ctx.rng(1, 0)), self._seed(1, 1))
        K, note, diag, ok, why = st.iterations, "", None, False, ""
        for k in range(1, K + 1):
            block[0] = k
            ctx.progress({"event": "iteration", "iteration": k, "of": K})
            chain.advance(st.steps, restart=k == 2 and bool(note))
            if k == 1:
                note = self._fix_effective_counts()
            if k >= 2:
                diag, ok, why = self._check(chain)
            self._save(
                k,
                chain,
                diag,
                note=(
                    f"{st.steps} ensemble steps of {self.W} walkers through the evaluator"
                    + (f"; {note}" if k == 1 and note else "")
                ),
            )
            if ok:
                return Outcome(f"converged: {self._passed()} after {chain.steps} steps of {self.W} walkers", k)
        if diag is None:
            diag, ok, why = self._check(chain)
        return Outcome(f"reached the iteration limit ({K}) before the chain converged: {why}", K)

    def _burn(self, chain) -> int:
        """The steps discarded: the first block (the effective counts were fixed after it) and at
        least the first half of the chain."""
        return max(self.st.steps, chain.steps // 2) if chain.steps > self.st.steps else chain.steps // 2

    def _check(self, chain):
        samples, logp = chain.draws(self._burn(chain))
        diag = diagnostics(samples)
        self._draws, self._diag = (samples, logp), diag
        ok, why = converged(diag, self.st.rhat, self.st.ess)
        return diag, ok, why

    def _passed(self) -> str:
        return f"R-hat ≤ {self.st.rhat:g} and ESS ≥ {self.st.ess} for every parameter"

    def _save(self, k, chain, diag, note, n_points=None, n_failed=0, extra=None):
        ctx, names = self.ctx, self.space.names
        samples, logp = chain.draws(self._burn(chain))
        flat = samples.reshape(-1, self.space.n)
        x_map = flat[int(np.argmax(logp.ravel()))] if len(flat) else None
        row = {}
        row["posterior"] = (
            {
                n: {"mean": float(m), "sd": float(s)}
                for n, m, s in zip(names, flat.mean(axis=0), flat.std(axis=0, ddof=1))
            }
            if len(flat) > 1
            else {}
        )
        if diag is not None:
            row["diagnostics"] = {
                n: {"rhat": float(r), "ess_bulk": float(b), "ess_tail": float(t)}
                for n, r, b, t in zip(names, diag["rhat"], diag["ess_bulk"], diag["ess_tail"])
            }
        row["acceptance"] = chain.acceptance
        row.update(extra or {})
        n_points = n_points if n_points is not None else self.W * self.st.steps
        record = IterationRecord(
            k,
            self.space.full,
            n_points,
            n_failed,
            note,
            x_opt=x_map,
            analysed=False,
            columns=row,
            event={"samples_note": note},
        )
        conclude_iteration(ctx, record)

    # ------------------------------------------------------------------ metamodel
    def _run_metamodel(self) -> Outcome:
        from ..surrogate import fit_surfaces

        ctx, st, space = self.ctx, self.st, self.space
        K = st.iterations
        ctx.progress({"event": "iteration", "iteration": 1, "of": K})
        records = list(ctx.evaluate(self._design(), 1, "doe"))
        self.log_likelihood_runs(records)
        previous, x0 = None, self.prior.draw(self.W, ctx.rng(1, 0))
        for k in range(1, K + 1):
            if k > 1:
                ctx.progress({"event": "iteration", "iteration": k, "of": K})
                new = ctx.evaluate(self._refine(k, records), k, "refine")
                self.log_likelihood_runs(new)
                records += new
            ok = [r for r in records if r.ok]
            note = self._fix_effective_counts()
            try:
                X, _, curves = ctx.composite.surface_data(ok, space.n)
                surfaces = fit_surfaces(
                    "kriging",
                    X,
                    {},
                    {t.name: curves[t.name] for t in self.terms},
                    space.full,
                    self.spec.seed * 1000 + k,
                ).curves
            except ValueError as exc:
                return Outcome(
                    f"iteration {k}: the emulator cannot be fitted to {len(ok)} successful runs: {exc}",
                    k - 1,
                    failed=True,
                )
            self._surfaces = surfaces
            chain = self._chain = EnsembleChain(self.log_posterior_emulator, x0, self._seed(k, 1))
            with one_blas_thread():  # small matrices: BLAS threads cost more than they share
                # one block while the emulator's error still dominates or the posterior still moves
                # (its draws only choose the next runs); once the emulator is accurate where the
                # posterior is and the moments have settled, or in the last iteration, the chain runs
                # on until R-hat and ESS pass
                chain.advance(st.steps)
                diag, ok_chain, why = self._check(chain)
                moments, moved = self._moments(previous)
                share = self._emulator_share(k)
                accurate = share <= EMULATOR_SHARE
                blocks = 1
                while not ok_chain and blocks < MAX_BLOCKS and ((accurate and moved < st.moments) or k == K):
                    chain.advance(st.steps)
                    blocks += 1
                    diag, ok_chain, why = self._check(chain)
                    moments, moved = self._moments(previous)
            x0 = self._restart(chain, k)
            self._save(
                k,
                chain,
                diag,
                n_points=len(records),
                n_failed=sum(not r.ok for r in records),
                note=(
                    f"emulator of {len(ok)} runs; {chain.steps} steps of {self.W} walkers"
                    + (f"; moments moved {moved:.3g} sd" if previous is not None else "")
                    + f"; emulator χ² {share:.3g}"
                    + (f"; {note}" if note else "")
                    + ("" if ok_chain else f"; not converged: {why}")
                ),
                extra={"moments_moved": moved if np.isfinite(moved) else None, "emulator_chi2": share},
            )
            if ok_chain and accurate and previous is not None and previous[2] and moved < st.moments:
                return Outcome(
                    f"converged: {self._passed()}, the emulator's χ² at the posterior {share:.3g} "
                    f"(≤ {EMULATOR_SHARE:g}), and the posterior's means and sds moved less than "
                    f"{st.moments:g} sd ({moved:.3g}) with {len(records)} runs",
                    k,
                )
            previous = (*moments, ok_chain)
        if not ok_chain:
            reason = why
        elif not accurate:
            reason = f"the emulator's χ² at the posterior is {share:.3g} (> {EMULATOR_SHARE:g})"
        elif moved < st.moments:
            reason = "the sampling before the last had not converged, so the moments' change is not judged"
        else:
            reason = f"the posterior's moments still moved {moved:.3g} sd (> {st.moments:g})"
        return Outcome(f"reached the iteration limit ({K}) with {len(records)} runs: {reason}", K)

    def _emulator_share(self, k) -> float:
        """The emulator's χ² at the posterior: over (up to ``CANDIDATES``) posterior draws the mean
        of Σ_curves (n_eff/n) Σ_k d_k / σ², d_k its variance along the curve's basis — the expected
        share of its error in −2 log L.  Well below 1, the posterior is the simulator's."""
        flat = self._draws[0].reshape(-1, self.space.n)
        rng = self.ctx.rng(k, 5)
        X = flat[rng.choice(len(flat), size=min(CANDIDATES, len(flat)), replace=False)]
        total = np.zeros(len(X))
        for c in self.curves:
            _, var = self._surfaces[c.name].predict_with_score_variance(X)
            s2 = c.sigma**2 if c.sigma is not None else self._noise_estimate(c)
            total += c.n_eff / len(c.y) * np.sum(var, axis=1) / s2
        return float(np.mean(total))

    def _moments(self, previous):
        """The posterior's means and sds now (and their smallest ESS), and how far they moved from
        ``previous`` in sds, less the Monte Carlo error of that difference (2 √(1/ESS + 1/ESS')
        sds: two samplings of one posterior differ by that much).  For an unconverged sampling
        the ESS is small and the allowance wide: the chain is then run on (``_run_metamodel``),
        and the study stops only between two converged ones."""
        flat = self._draws[0].reshape(-1, self.space.n)
        ess = float(np.min(np.minimum(self._diag["ess_bulk"], self._diag["ess_tail"])))
        moments = (np.concatenate([flat.mean(axis=0), flat.std(axis=0, ddof=1)]), max(ess, 1.0))
        if previous is None:
            return moments, float("inf")
        (m, e), (m0, e0, _) = moments, previous
        change = float(np.max(np.abs(m - m0) / np.tile(m[self.space.n :], 2)))
        return moments, max(0.0, change - 2.0 * np.sqrt(1.0 / e + 1.0 / e0))

    def _restart(self, chain, k):
        """The next iteration's walkers: this chain's last positions, a walker stuck more than
        ``STUCK_NATS`` below the median log posterior (a spurious mode of an early emulator) moved
        next to a random other walker (the next chain's first half is burn-in, so where it starts
        is free)."""
        x, lp = chain.state.coords.copy(), np.asarray(chain.state.log_prob, float)
        good = np.flatnonzero(lp >= np.median(lp) - STUCK_NATS)
        bad = np.setdiff1d(np.arange(len(x)), good)
        if len(bad) and len(good):
            rng = self.ctx.rng(k, 4)
            width = self.space.upper - self.space.lower
            x[bad] = x[rng.choice(good, size=len(bad))] + 1e-3 * width * rng.standard_normal((len(bad), len(width)))
            x[bad] = np.clip(x[bad], self.space.lower, self.space.upper)
        return x

    def log_posterior_emulator(self, X, variance: bool = True) -> np.ndarray:
        """log prior + log likelihood of the emulator's curves at ``X`` (M x n), the emulator's
        variance in the covariance (``variance=False``: its mean curves taken as exact)."""
        X = np.atleast_2d(X)
        lp = self.prior.log_pdf(X)
        inside = np.isfinite(lp)
        if inside.any():
            ll = np.zeros(int(inside.sum()))
            for c in self.curves:
                surface = self._surfaces[c.name]
                if variance:
                    mean, var = surface.predict_with_score_variance(X[inside])
                    ll += c.log_likelihood(np.atleast_2d(mean), var, surface.basis.components)
                else:
                    ll += c.log_likelihood(np.atleast_2d(surface.predict(X[inside])))
            lp[inside] += ll
        return lp

    def _refine(self, k, records) -> np.ndarray:
        """``refine_points`` new points: first the emulator's best fit (:meth:`_best_fit`), then
        among posterior draws the ones where the emulator's variance is largest — the draws carry
        the posterior's mass (weighting them by the density as well would count it twice and pile
        every pick onto the mode) — the variance being Σ_curves Σ_t var_t / σ_t² (σ unknown: its
        estimate at the best run); after each pick the others' variance is conditioned on it."""
        samples, _ = self._draws
        flat = samples.reshape(-1, self.space.n)
        rng = self.ctx.rng(k, 2)
        Xc = flat[rng.choice(len(flat), size=min(CANDIDATES, len(flat)), replace=False)]
        best = self._best_fit(Xc, np.array([r.x for r in records], float))
        if best is not None:
            Xc = np.vstack([best, Xc])
        parts = []
        for c in self.curves:
            C, f = self._surfaces[c.name].predictive_covariance(Xc)
            s2 = c.sigma**2 if c.sigma is not None else self._noise_estimate(c)
            parts.append([C, float(np.sum(f) / s2)])
        picks = []
        for _ in range(min(self.st.refine_points, len(Xc))):
            score = sum(w * np.clip(np.diag(C), 0, None) for C, w in parts)
            score[picks] = -np.inf
            j = 0 if best is not None and not picks else int(np.argmax(score))
            picks.append(j)
            for part in parts:
                C = part[0]
                if C[j, j] > 0:
                    part[0] = C - np.outer(C[:, j], C[j, :]) / C[j, j]
        return Xc[picks]

    def _best_fit(self, draws, ran) -> np.ndarray | None:
        """Where a run teaches the emulator most about the posterior's mode: the highest
        posterior with the emulator's mean curves taken as exact (what an SRSM iteration would
        run), or, when a run is there already (the mean interpolates the runs, so its best fit is
        often the best run: a basin narrower than the runs' spacing is invisible to it), the
        highest posterior with the emulator's variance — a point near the good runs where the
        emulator is unsure; ``None`` when that too is a run (points ``ran``).  A point closer
        than ``SAME_POINT`` of every range to a run is that run."""
        width = self.space.upper - self.space.lower
        for variance in (False, True):
            x = self._emulator_optimum(draws, variance)
            if np.min(np.max(np.abs(ran - x) / width, axis=1)) > SAME_POINT:
                return x
        return None

    def _emulator_optimum(self, draws, variance: bool) -> np.ndarray:
        """The highest posterior on the emulator (:meth:`log_posterior_emulator` with or without
        its ``variance``), by L-BFGS-B in the bounds from the best run and the
        ``OPTIMUM_STARTS`` best of ``draws``."""
        from scipy.optimize import minimize

        lo, width = self.space.lower, self.space.upper - self.space.lower
        starts = np.asarray(draws, float)
        starts = starts[np.argsort(-self.log_posterior_emulator(starts, variance))[:OPTIMUM_STARTS]]
        if self.best[1] is not None:
            starts = np.vstack([np.asarray(self.best[1].x, float), starts])

        def f(z):
            value = self.log_posterior_emulator(lo + z * width, variance)[0]
            return -value if np.isfinite(value) else 1e300

        best = None
        for z0 in (starts - lo) / width:
            res = minimize(f, np.clip(z0, 0, 1), method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(lo))
            if best is None or res.fun < best.fun:
                best = res
        return lo + np.clip(best.x, 0, 1) * width

    def _noise_estimate(self, c) -> float:
        """σ² of a curve with unknown noise: its residuals' mean square at the best run."""
        if self.best[1] is None:
            return float(np.mean(c.y**2)) or 1.0
        r = self.ctx.composite.curve_samples(self.best[1].histories)[c.name] - c.y
        return max(float(np.mean(r * r)), 1e-300)

    # ------------------------------------------------------------------ outputs
    def _write(self, samples, logp, diag):
        import pandas as pd

        folder, names = self.ctx.store.folder, self.space.names
        steps, W, n = samples.shape
        table = pd.DataFrame(samples.reshape(-1, n), columns=names)
        table.insert(0, "walker", np.tile(np.arange(W), steps))
        table.insert(0, "step", np.repeat(np.arange(steps), W))
        table["log_posterior"] = logp.ravel()
        write_atomic(folder / "posterior.csv", table.to_csv(index=False))
        s = summary(samples, logp, names, diag)
        if self.best[1] is not None:  # the run of the highest likelihood: what a least-squares fit finds
            s.insert(list(s.columns).index("map") + 1, "best_run", self.best[1].x)
        write_atomic(folder / "posterior_summary.csv", s.to_csv(index=False))
        corr = pd.DataFrame(np.corrcoef(samples.reshape(-1, n).T).reshape(n, n), index=names, columns=names)
        write_atomic(folder / "posterior_correlation.csv", corr.to_csv(index_label="parameter"))

    def _predictive(self, samples, k):
        """``predictive_runs`` posterior draws run through the evaluator (every case), and per curve
        term the 2.5/50/97.5 % band of the model curve and of a new measurement (model plus the
        noise: given, or at each draw its estimate from that run's residuals)."""
        import pandas as pd

        ctx, st = self.ctx, self.st
        ctx.progress({"event": "iteration", "iteration": k, "of": k})
        flat = samples.reshape(-1, self.space.n)
        rng = ctx.rng(k, 3)
        X = flat[rng.choice(len(flat), size=min(st.predictive_runs, len(flat)), replace=False)]
        recs = [r for r in ctx.evaluate(X, k, "predictive") if r.ok]
        rows = []
        for t in ctx.composite.curve_terms:
            if not recs:
                break
            F = np.array([ctx.composite.curve_samples(r.histories)[t.name] for r in recs])
            sigma = _noise(self.spec, t)
            if sigma is None:
                sigma = np.sqrt(np.mean((F - t.y) ** 2, axis=1))[:, None]
            Y = F + rng.standard_normal(F.shape) * sigma
            qf = np.quantile(F, [0.025, 0.5, 0.975], axis=0)
            qy = np.quantile(Y, [0.025, 0.975], axis=0)
            rows.append(
                pd.DataFrame(
                    {
                        "term": t.name,
                        "response": t.response,
                        "in_likelihood": not self._predicted(t.response),
                        "time": t.t,
                        "target": t.y,
                        "model_q2.5": qf[0],
                        "model_q50": qf[1],
                        "model_q97.5": qf[2],
                        "predictive_q2.5": qy[0],
                        "predictive_q97.5": qy[1],
                    }
                )
            )
        if rows:
            write_atomic(ctx.store.folder / "posterior_bands.csv", pd.concat(rows).to_csv(index=False))
        cover = {
            df["term"].iloc[0]: float(
                np.mean((df["target"] >= df["predictive_q2.5"]) & (df["target"] <= df["predictive_q97.5"]))
            )
            for df in rows
        }
        note = f"posterior predictive: {len(recs)} of {len(X)} posterior draws run"
        record = IterationRecord(
            k, self.space.full, len(X), len(X) - len(recs), note, analysed=False, columns={"band_coverage": cover}
        )
        conclude_iteration(ctx, record)


def walkers(st, n: int) -> int:
    """The ensemble's size: ``walkers``, else max(16, 4n) made even."""
    w = st.walkers or max(16, 4 * n)
    return int(w + (w % 2))


def _noise(spec, term):
    """The noise sd of a curve term's target column (``targets.NAME.noise``), or ``None``."""
    from ..objectives import term_name

    ref = next((t.target for i, t in enumerate(spec.terms) if term_name(t, i) == term.name), None)
    if ref is None:
        return None
    tname, col = ref.split(".", 1)
    noise = spec.targets[tname].noise
    return noise.get(col) if isinstance(noise, dict) else noise


def _prior_marginals(spec):
    """Per parameter its distribution around its start value, or ``None`` (uniform on the bounds)."""
    from ..probabilistic.problem import marginals

    return marginals(spec)
