"""What every strategy uses: the study, the store, the evaluator and executor, and ``evaluate``."""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass, field

import numpy as np

from .. import unread
from ..evaluators import RunResult
from ..evaluators.base import UNSUCCESSFUL
from ..execution import Job
from ..execution.base import CaseEvaluators, side_by_side
from ..expressions import ExpressionError
from ..fileio import hash_json, point_key
from ..objectives import Composite, better, feasible, penalty
from ..responses import extract
from ..space import Space

#: a number in a run's message (an expression's message shows the values it read)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@dataclass
class Record:
    """A finished run as the strategy sees it (responses derived from the stored raw results)."""

    id: int
    iteration: int
    role: str
    x: np.ndarray
    status: str
    message: str = ""
    scalars: dict = field(default_factory=dict)  # scalar responses
    histories: dict = field(default_factory=dict)  # history responses
    terms: dict = field(default_factory=dict)
    ratings: dict = field(default_factory=dict)  # CORA / ISO 18571 per rated history
    objective: float = float("nan")
    violation: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def penalty(self) -> float:
        """The constraint violation, 0 when feasible or unconstrained."""
        return penalty(self.violation)

    @property
    def feasible(self) -> bool:
        return feasible(self.violation)

    def better_than(self, other: "Record") -> bool:
        """Both successful: by :func:`neckopt.objectives.rank` (feasible first)."""
        return better(self, other)


#: the roles of runs at points drawn from the variables' distributions (not clipped to the bounds)
DRAWN = ("sample", "form", "importance")


def response_values(records, response: str) -> np.ndarray:
    """The scalar ``response`` of each record, NaN for a failed run (a limit state through runs)."""
    return np.array([r.scalars.get(response, np.nan) if r.ok else np.nan for r in records], float)


class Context:
    """The study, its store, and per load case its evaluator and executor (``evaluator`` and
    ``executor`` are one each for a study without cases, or ``{case: ...}``)."""

    def __init__(self, study, store, evaluator, executor, progress=None, retry_failed: bool = False):
        self.study = study
        self.spec = study.spec
        self.space = Space.from_study(study.spec)
        self.composite = Composite(study)
        self.store = store
        self.evaluators = evaluator if isinstance(evaluator, dict) else {c.name: evaluator for c in study.cases}
        self.executors = executor if isinstance(executor, dict) else {c.name: executor for c in study.cases}
        self.evaluator = self.evaluators[study.cases[0].name]
        self.executor = self.executors[study.cases[0].name]
        self._progress = progress or (lambda event: None)
        self.retry_failed = retry_failed
        self.retried: list[int] = []  # ids of the stored failed runs run again this session
        self._study_id = None
        self._first: list[tuple[int, str, str]] = []  # (run, status, message) of this session's first runs
        self._fail_fast_n = None  # fail_fast_count(), once known
        self.rounds = 0  # rounds so far, counted as the replay meets them
        self._met: set[int] = set()  # the runs the strategy has met so far
        from .base import STRATEGIES

        self._draws = STRATEGIES.get(study.spec.strategy.type).stochastic
        self._results: dict | None = {}  # run -> (point, its results) until the first iteration is judged
        self.reused: set[int] = set()  # stored runs taken from the store this session (--resume)
        self.ran = 0  # runs evaluated this session

    def progress(self, event: dict):
        """Pass a progress event on; after the first iteration (its first ``iteration_done``),
        the variables that changed no result are recorded (``warnings`` in the summary) and
        announced as ``warning`` events, once per study."""
        if event.get("event") == "iteration_done" and self._results is not None and len(self._results) >= 2:
            warnings = self.unread_warnings()
            if self.store is not None and (warnings or self.store.get_meta("warnings")):
                self.store.set_meta(warnings=warnings)
            self._progress(event)
            for w in warnings:
                self._progress({"event": "warning", "iteration": event.get("iteration"), "message": w})
            return
        self._progress(event)

    def unread_warnings(self) -> list[str]:
        """The :func:`neckopt.unread.message` of each variable that changed no result in the
        successful runs met so far (then no more runs are collected)."""
        items = [self._results[k] for k in sorted(self._results)]
        self._results = None
        X = np.array([x for x, _ in items])
        return [
            unread.message(self.space.names[k])
            for k in unread.unmoved(X, [r for _, r in items], self.space.upper - self.space.lower)
        ]

    def run_dir(self, run_id: int):
        """``<output>/runs/<run>/``: an integer id under the output folder, so it cannot escape it
        (``runs`` itself is checked to be a real folder when the study starts)."""
        return self.store.folder / "runs" / str(int(run_id))

    def rng(self, *stream):
        """A generator derived from the study seed and a stream id (iteration, purpose, round)."""
        return np.random.default_rng([self.spec.seed, *stream])

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, X, iteration: int, role: str) -> list[Record]:
        """Evaluate the points ``X`` (physical units) as one round; finished runs in the store are reused."""
        return self.evaluate_together([(X, iteration, role)])[0]

    def evaluate_together(self, groups) -> list[list[Record]]:
        """Evaluate several groups ``(X, iteration, role)`` in one round (one batch for the
        executors, e.g. an iteration's verification run with the next iteration's design); the
        records per group.  Rounds are numbered in the order the strategy asks, counting those that
        hold a run the study had not met before (so a resumed study, replaying, numbers its
        rounds as the uninterrupted one, and a batch of repeats is no round)."""
        names = self.space.names
        groups = [(self._inside(np.atleast_2d(np.asarray(X, float)), role), it, role) for X, it, role in groups]
        keys = [[point_key(names, x) for x in X] for X, _, _ in groups]
        records: dict[str, Record] = {}
        new: dict[str, tuple[np.ndarray, int, str]] = {}  # the points to run: key -> (x, iteration, role)
        for (X, iteration, role), group_keys in zip(groups, keys):
            for x, key in zip(X, group_keys):
                if key in records or key in new:
                    continue
                row = self.store.find(key)
                if row is not None and row["status"] != "running" and not self._retry(row):
                    records[key] = rec = self.record(row)
                    self._reuse(rec)
                    continue
                new[key] = (x, iteration, role)
        ids = self.store.start_runs([(key, it, role, self.space.as_dict(x)) for key, (x, it, role) in new.items()])
        todo = [(key, x, run_id, it, role) for (key, (x, it, role)), run_id in zip(new.items(), ids)]
        if todo:
            self._run(todo, records)
        out = [[records[key] for key in group_keys] for group_keys in keys]
        self.store.add_members(
            [(iteration, r.id, role) for (_, iteration, role), recs in zip(groups, out) for r in recs]
        )
        met = {r.id for recs in out for r in recs}
        if met - self._met:  # a round runs something the study had not met (a repeat alone is none)
            self.rounds += 1
            self.store.add_round(self.rounds, sorted(met - self._met))
            self.store.set_meta(rounds=self.rounds)
            self._met |= met
        return out

    def _inside(self, X, role: str) -> np.ndarray:
        """The points as the evaluator gets them: clipped to the bounds (an optimiser's or a
        design's rounding puts a point 1 ulp outside), except the draws of the distributions
        (roles :data:`DRAWN`, and every point of a strategy that samples them), whose tails may
        lie beyond the bounds."""
        if role in DRAWN or self._draws:
            return X
        return self.space.clip(X)

    def _reuse(self, rec):
        """A stored run met the first time this session: a ``reused`` event, so that the lines a
        resumed study prints count it (and its objective) as the uninterrupted study did."""
        if rec.id in self.reused or rec.id in self._met:
            return
        self.reused.add(rec.id)
        self.progress(
            {
                "event": "reused",
                "iteration": rec.iteration,
                "role": rec.role,
                "run": rec.id,
                "status": rec.status,
                "objective": rec.objective,
                "violation": rec.violation,
            }
        )

    def _retry(self, row) -> bool:
        """With ``retry_failed``, a stored failed or timed-out run is run again, once per session;
        its old run folder is kept as ``runs/<id>.before-retry``."""
        if not self.retry_failed or row["status"] not in UNSUCCESSFUL or row["id"] in self.retried:
            return False
        self.retried.append(row["id"])
        if not self.study.multi_case:  # a study with cases keeps the folders of its ok cases
            _keep_aside(self.run_dir(row["id"]))
        return True

    def _run(self, todo, records):
        """Run the ``todo`` items ``(key, x, run id, iteration, role)`` as one batch."""
        todo = self._computable(todo, records)
        if not todo:
            return
        if self.study.multi_case:
            return self._run_cases(todo, records)
        jobs = [Job(self.design(x), self.run_dir(run_id), self.identity(run_id, key)) for key, x, run_id, _, _ in todo]
        for i, res, attempts in self.executor.run(self.evaluator, jobs):
            self._accept(todo[i], res, attempts, records)

    def _run_cases(self, todo, records):
        """Each point in every case, all as one batch per executor (the cases sharing an
        ``execution`` through one :class:`CaseEvaluators`, executors of their own side by side);
        a case's result is stored when it arrives (``--resume`` reuses it, ``--retry-failed``
        runs only the cases that failed), and the point's when all its cases have one."""
        results = {item[2]: {} for item in todo}
        for run_id in results:
            stored = self.store.case_runs(run_id)
            histories = self.store.histories(run_id) if stored else {}
            for case, row in stored.items():
                if row["status"] == "ok" or run_id not in self.retried:
                    hist = {n[len(case) + 1 :]: v for n, v in histories.items() if n.startswith(case + ".")}
                    results[run_id][case] = (
                        RunResult(
                            row["status"], row["message"], json.loads(row["raw_scalars"]), hist, row["wall_time"] or 0.0
                        ),
                        row["attempts"],
                    )
                elif run_id in self.retried:
                    _keep_aside(self.run_dir(run_id) / case)
        batches = {}  # id(executor) -> (executor, {case: evaluator}, [(item, case)])
        for item in todo:
            for case in self.study.cases:
                if case.name not in results[item[2]]:
                    ex = self.executors[case.name]
                    batch = batches.setdefault(id(ex), (ex, {}, []))
                    batch[1][case.name] = self.evaluators[case.name]
                    batch[2].append((item, case.name))
            if len(results[item[2]]) == len(self.study.cases):  # every case stored before
                self._accept_cases(item, results[item[2]], records)
        batches = list(batches.values())
        runs = [
            (
                ex,
                CaseEvaluators(evs),
                [
                    Job(self.design(x), self.run_dir(run_id) / case, {**self.identity(run_id, key), "case": case})
                    for (key, x, run_id, _, _), case in need
                ],
            )
            for ex, evs, need in batches
        ]
        for n, i, res, attempts in side_by_side(runs):
            item, case = batches[n][2][i]
            run_id = item[2]
            self.store.finish_case(
                run_id,
                case,
                status=res.status,
                message=res.message,
                raw_scalars=res.scalars,
                histories=res.histories if res.ok else {},
                wall_time=res.wall_time,
                attempts=attempts,
            )
            results[run_id][case] = (res, attempts)
            if len(results[run_id]) == len(self.study.cases):
                self._accept_cases(item, results[run_id], records)

    def _accept_cases(self, item, per_case: dict, records):
        """A point whose every case has its result: merged and accepted."""
        merged = merge_cases([(c.name, per_case[c.name][0]) for c in self.study.cases])
        self._accept(item, merged, max(a for _, a in per_case.values()), records)

    def _computable(self, todo, records) -> list:
        """The items of ``todo`` whose dependent variables can be computed; every other one is a
        failed run at once (its message names the expression and the values), and no evaluator
        sees it (NaN or a crash in a deck)."""
        if not self.spec.dependent:
            return todo
        out = []
        for item in todo:
            try:
                self.design(item[1])
            except ExpressionError as exc:
                self._accept(item, RunResult("failed", str(exc)), 0, records)
            else:
                out.append(item)
        return out

    def design(self, x) -> dict:
        """What the evaluator gets for the point ``x``: the parameters and the dependent variables."""
        params = self.space.as_dict(x)
        if not self.spec.dependent:
            return params
        values = self.study.inputs(params)
        return {**params, **{n: values[n] for n in self.spec.dependent}}

    def identity(self, run_id: int, key: str) -> dict:
        """What a run's result file must say it belongs to: this study, this run, this point."""
        if self._study_id is None:
            self._study_id = hash_json(self.store.get_meta("fingerprint") or self.study.fingerprint())
        return {"study": self._study_id, "run": int(run_id), "point": key}

    def _accept(self, item, res, attempts, records):
        key, x, run_id, iteration, role = item
        rec = self._finish(run_id, iteration, role, x, res, attempts)
        records[key] = rec
        self.ran += 1
        self._fail_fast(rec)
        self.progress(
            {
                "event": "run",
                "iteration": iteration,
                "role": role,
                "run": run_id,
                "status": rec.status,
                "objective": rec.objective,
                "violation": rec.violation,
                "message": rec.message,
                "wall_time": res.wall_time,
                "interval": res.interval,
            }
        )

    def fail_fast_count(self) -> int:
        """How many first runs failing alike stop the study (``execution.fail_fast``; 0: never)."""
        n = self.spec.execution.fail_fast
        if n != "auto":
            return int(n)
        from .base import STRATEGIES

        return max(3, STRATEGIES.get(self.spec.strategy.type).runs_per_iteration(self.spec))

    def _fail_fast(self, rec):
        """Stop the study when this session's first runs all failed with one message (its numbers
        aside: an expression's message shows the point's values): a typo in a deck, a missing
        licence, a dependent variable defined nowhere in the space — not a night of solver runs
        to find out."""
        if self._fail_fast_n is None:  # asked once, not for each of a study's 10 000 runs (0.2 ms each)
            self._fail_fast_n = self.fail_fast_count()
        n = self._fail_fast_n
        if not n or len(self._first) >= n:
            return
        self._first.append((rec.id, rec.status, rec.message))
        if (
            len(self._first) == n
            and all(st != "ok" for _, st, _ in self._first)
            and len({_NUMBER.sub("#", m) for _, _, m in self._first}) == 1
        ):
            from ..errors import StudyFailed

            first = self._first[0][0]
            where = self.run_dir(first)
            alike = (
                "" if len({m for _, _, m in self._first}) == 1 else " (but for its numbers: the values of the points)"
            )
            raise StudyFailed(
                f"the first {n} runs all failed with the same message{alike}, so the study stopped "
                "(execution.fail_fast): "
                f"{rec.message}"
                + (f"; run {first}'s files are in {where}" if where.exists() else "")
                + "; fix the cause and run again (a changed study in a new --output; a fixed solver or licence: "
                "--resume --retry-failed)"
            )

    def _process(self, run_id, iteration, role, x, res: RunResult, ratings=None) -> Record:
        rec = Record(run_id, iteration, role, np.asarray(x, float), res.status, res.message)
        if not res.ok:
            return rec
        if self._results is not None:
            self._results[run_id] = (rec.x, unread.results_of(res))
            if len(self._results) > unread.MAX_RUNS:  # the lowest ids kept, in whatever order they end
                del self._results[max(self._results)]
        try:
            inputs = self.study.inputs(self.space.as_dict(x))
        except ExpressionError as exc:  # a dependent variable (the evaluator ran without it)
            scalars, histories, problem = {}, {}, str(exc)
        else:
            scalars, histories, problem = extract_cases(self.study, res, inputs)
        if problem is None:
            try:
                terms, obj, viol = self.composite.evaluate_run(scalars, histories)
                if not np.isfinite(obj):
                    problem = f"the objective is not finite ({obj})"
            except Exception as exc:  # a term that cannot be computed from this run's data
                problem = f"objective: {type(exc).__name__}: {exc}"
        if problem is not None:
            rec.status, rec.message = "failed", problem
            return rec
        rec.scalars, rec.histories, rec.terms, rec.objective, rec.violation = scalars, histories, terms, obj, viol
        rec.ratings = self.composite.rate_run(histories) if ratings is None else ratings
        return rec

    def _finish(self, run_id, iteration, role, x, res: RunResult, attempts: int) -> Record:
        rec = self._process(run_id, iteration, role, x, res)
        self.store.finish_run(
            run_id,
            status=rec.status,
            message=rec.message,
            raw_scalars=res.scalars,
            responses=rec.scalars,
            terms=rec.terms,
            objective=rec.objective if rec.ok else None,
            violation=rec.violation if rec.ok else None,
            wall_time=res.wall_time,
            attempts=attempts,
            histories=None if self.study.multi_case else res.histories,
            ratings=rec.ratings,
        )
        return rec

    def record(self, row) -> Record:
        """The Record of a finished store row (responses re-derived from the raw results)."""
        params = json.loads(row["params"])
        x = self.space.from_dict(params)
        res = RunResult(
            row["status"],
            row["message"],
            json.loads(row["raw_scalars"]),
            self.store.histories(row["id"]) if row["status"] == "ok" else {},
            row["wall_time"] or 0.0,
        )
        # the stored ratings, not recomputed (ISO 18571 at 10 kHz is the costly part of a record)
        return self._process(row["id"], row["iteration"], row["role"], x, res, ratings=json.loads(row["ratings"]))


def workers(study, folder) -> tuple[dict, dict]:
    """``({case: evaluator}, {case: executor})`` of a study: an evaluator per load case, and an
    executor per distinct ``execution`` (cases that run alike share one: one Dask cluster)."""
    from .. import evaluators, execution

    evs, exs, made = {}, {}, {}
    for case in study.cases:
        evs[case.name] = evaluators.create(study, case)
        key = json.dumps(case.execution.model_dump(mode="json"), sort_keys=True)
        if key not in made:
            made[key] = execution.create(case.execution, folder)
        exs[case.name] = made[key]
    return evs, exs


def close_workers(evs: dict, exs: dict, abort: bool = False):
    """Stop the evaluators (``abort``: kill what still runs) and release the executors."""
    if abort:
        for ev in evs.values():
            ev.abort()
    for ex in {id(e): e for e in exs.values()}.values():
        ex.close()


def _keep_aside(folder):
    """A run folder about to be run again kept as ``<folder>.before-retry``."""
    if folder.exists():
        kept = folder.with_name(f"{folder.name}.before-retry")
        if kept.exists():
            shutil.rmtree(kept)
        folder.rename(kept)


def merge_cases(results) -> RunResult:
    """One point's result from its cases' ``[(case, RunResult)]``: ok when every case is, its
    scalars and histories under ``case.name``."""
    failed = [(c, r) for c, r in results if not r.ok]
    wall = sum(r.wall_time for _, r in results)
    if failed:
        status = "timeout" if all(r.status == "timeout" for _, r in failed) else "failed"
        return RunResult(status, "; ".join(f"case {c}: {r.message}" for c, r in failed), wall_time=wall)
    return RunResult(
        "ok",
        "; ".join(f"case {c}: {r.message}" for c, r in results if r.message),
        {f"{c}.{k}": v for c, r in results for k, v in r.scalars.items()},
        {f"{c}.{k}": v for c, r in results for k, v in r.histories.items()},
        wall,
    )


def extract_cases(study, res: RunResult, inputs: dict):
    """The responses of a run (of every case of a point, their raw results under ``case.name``),
    then the composites: ``(scalars, histories, problem)``."""
    if not study.multi_case:
        return extract(study.cases[0].responses, res, inputs, study.spec.composites)
    scalars, histories = {}, {}
    for case in study.cases:
        prefix = case.name + "."
        sub = RunResult(
            "ok",
            "",
            {k[len(prefix) :]: v for k, v in res.scalars.items() if k.startswith(prefix)},
            {k[len(prefix) :]: v for k, v in res.histories.items() if k.startswith(prefix)},
        )
        sc, hi, problem = extract(case.responses, sub, inputs)
        if problem is not None:
            return {}, {}, f"case {case.name}: {problem}"
        scalars.update({prefix + k: v for k, v in sc.items()})
        histories.update({prefix + k: v for k, v in hi.items()})
    if study.spec.composites:
        from ..expressions import History

        values = {**inputs, **scalars, **{k: History(t, y) for k, (t, y) in histories.items()}}
        sc, _, problem = extract({}, RunResult("ok"), values, study.spec.composites)
        if problem is not None:
            return {}, {}, problem
        scalars.update(sc)
    return scalars, histories, None
