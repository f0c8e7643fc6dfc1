"""The Python API (docs/architecture.md): ``run_study``, ``load_study``, ``open_results``, ``rebuild_report``;
the names in ``__all__`` are those ``import neckopt`` offers."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

from . import evaluators, strategy
from .analysis import analyze
from .errors import NeckoptError, StudyFailed
from .fileio import write_atomic
from .progress import StudyLog, resumed_line
from .report import write_report
from .results import Best, Results, open_results, write_views
from .store import Store, StoreError
from .strategy import Context
from .strategy.context import close_workers, workers
from .study import Study, load_study


@dataclass
class StudyResult:
    output: Path
    best: Best | None
    runs: pd.DataFrame
    iterations: pd.DataFrame
    summary: dict
    failed: bool = False
    retried: tuple[int, ...] = ()  # stored failed runs run again (``retry_failed``)
    reused: int = 0  # stored runs this session took from the store (``resume``)
    new_runs: int = 0  # runs this session evaluated
    study: Study | None = field(default=None, repr=False)

    @property
    def stop_reason(self) -> str:
        return self.summary.get("stop_reason", "")

    def _repr_html_(self) -> str:
        """The report's results card, for notebooks."""
        from .report.card import results_card, study_card

        ci, mc = self.output / "confidence.csv", self.output / "monte_carlo_statistics.csv"
        confidence = pd.read_csv(ci) if ci.exists() else None
        if self.study is not None:
            return study_card(self.study, self.summary, confidence, self.runs, pd.read_csv(mc) if mc.exists() else None)
        return results_card(self.summary, confidence=confidence, runs=self.runs)


def default_output(study: Study) -> Path:
    return Path("results") / study.spec.name


def run_study(
    path,
    output=None,
    resume: bool = False,
    jobs: int | None = None,
    progress=None,
    backend: str | None = None,
    retry_failed: bool = False,
) -> StudyResult:
    """Run (or with ``resume`` continue) the study ``path`` — a study file, a mapping with a
    study file's keys (relative file names resolve against the working folder) or a
    :class:`~neckopt.study.Study` from :func:`load_study`; results go to ``output``
    (default ``results/<name>/``); ``jobs`` and ``backend`` override the study's execution.
    ``progress``: a callable receiving the progress events, or ``True`` for a ``tqdm.auto`` bar.
    ``retry_failed`` (with ``resume``) runs the stored failed and timed-out runs again where the
    replay meets them, e.g. after ``execution.timeout`` was raised; from the first that now
    succeeds the study may take another path (the runs of the old one stay in ``runs.csv``)."""
    if retry_failed and not resume:
        raise NeckoptError("retrying failed runs continues a stored study; add --resume")
    if progress is True:  # a tqdm.auto bar: a widget in a notebook
        from .progress import AutoBar

        bar = AutoBar()
        try:
            return run_study(path, output, resume, jobs, bar, backend, retry_failed)
        finally:
            bar.close()
    study = load_study(path).with_execution(jobs=jobs, backend=backend)
    out = Path(output) if output is not None else default_output(study)
    if resume and not (out / Store.FILE).is_file():
        raise NeckoptError(
            f"{out}: no study to resume here (no {Store.FILE}); check the folder's name, "
            "or leave out --resume to start the study"
        )
    store = Store(out)
    try:
        _claim(store, study, out, resume)
    except BaseException:  # refused: the folder's study (finished or not) is left as it was
        store.close()
        raise
    state, reason, log, ctx = "interrupted", "interrupted", None, None
    evs, exs = {}, {}
    try:
        log = StudyLog(out, study, resume=resume)
        if retry_failed:
            store.drop_iterations_after(0)  # the replay may leave the stored path; it writes them again
        write_atomic(out / "study.yaml", study_as_run(study))
        if not study.spec.analysis.report:  # an earlier session's report would not match these runs
            (out / "report.html").unlink(missing_ok=True)
        evs, exs = workers(study, out)
        ctx = Context(
            study,
            store,
            evs,
            exs,
            progress=_with_views(_logged(log, progress), out, store, study),
            retry_failed=retry_failed,
        )
        try:
            outcome = strategy.run(ctx)
        except StudyFailed as exc:  # recorded: the runs so far, the reason; then the message
            store.set_meta(state="failed", stop_reason=str(exc))
            write_views(out, store, study)
            state, reason = "failed", str(exc)
            raise
        store.drop_iterations_after(store.last_iteration)
        state = "failed" if outcome.failed else "finished"
        reason = outcome.stop_reason
        store.set_meta(state=state, stop_reason=outcome.stop_reason)
        _analysis_and_report(ctx, out, write_views(out, store, study), report=study.spec.analysis.report)
    except Exception as exc:  # not Ctrl-C or SIGTERM: neckopt.log says what stopped the study
        if state == "interrupted":
            reason = f"stopped by {type(exc).__name__}: {exc}"
        raise
    finally:
        # a solver still running in a thread would hold up the exit
        close_workers(evs, exs, abort=state == "interrupted")
        if state == "interrupted" and not store.lost:
            store.set_meta(state="interrupted", stop_reason="interrupted")
            write_views(out, store, study)
        store.close()
        if log is not None:
            if resume and ctx is not None:
                log.write(resumed_line(len(ctx.reused), ctx.ran))
            log.close(state, reason)
    if store.lost:  # deleted or replaced after the study's last write
        raise StoreError(store.lost)
    res = open_results(out)
    try:
        return StudyResult(
            out,
            res.best,
            res.runs,
            res.iterations,
            res.summary,
            failed=state == "failed",
            retried=tuple(ctx.retried),
            reused=len(ctx.reused),
            new_runs=ctx.ran,
            study=study,
        )
    finally:
        res.close()


def dry_run(path, jobs: int | None = None, backend: str | None = None, output=None) -> str:
    """What ``run`` would do first, without running: the first batch of points the strategy
    evaluates (made as the study makes it) and, for Slurm, the job script of its array as it
    would be submitted from ``output`` (default ``results/<name>/``)."""
    from .strategy import STRATEGIES

    study = load_study(path).with_execution(jobs=jobs, backend=backend)
    s = study.spec
    ctx = Context(study, None, None, None)
    lines = [
        f"study {s.name}: {s.strategy.type}, backend {s.execution.backend}; points as ({', '.join(ctx.space.names)})"
    ]
    for what, X in STRATEGIES.get(s.strategy.type)(ctx).first_design():
        lines += [f"{what}:"] + ["  " + ", ".join(f"{v:.6g}" for v in row) for row in X]
    if s.execution.backend == "slurm":
        from .execution.slurm import job_script

        folder = (Path(output) if output is not None else default_output(study)).resolve() / "slurm"
        lines += [
            "",
            f"# job script of the first array ({len(X)} runs), submitted from {folder}:",
            job_script(s.execution, folder, len(X)),
        ]
    return "\n".join(lines)


def trial(path) -> tuple:
    """``neckopt check --trial``: the start point and a second point with every variable moved
    (:func:`moved_point`) run in one round in a scratch folder, through the study's evaluator,
    responses and objective.  Returns ``(start record, moved record, warnings, folder)``; the
    warnings name the variables that changed no result (when nothing moved between the two
    points, every one).  The folder (the run folders, the solver's files) is removed when both
    runs succeeded and kept for a look when not."""
    import shutil
    import tempfile

    import numpy as np

    study = load_study(path).with_execution(backend="local", jobs=1)
    folder = Path(tempfile.mkdtemp(prefix=f"neckopt-trial-{study.spec.name}-"))
    store = Store(folder)
    evs, exs = workers(study, folder)
    try:
        ctx = Context(study, store, evs, exs)
        x0 = np.array([study.spec.parameters[n].start_value for n in ctx.space.names])
        rec, moved = ctx.evaluate(np.vstack([x0, moved_point(ctx.space, x0)]), 0, "trial")
        warnings = ctx.unread_warnings() if rec.ok and moved.ok else []
    finally:
        close_workers(evs, exs)
        store.close()
    if rec.ok and moved.ok:
        shutil.rmtree(folder, ignore_errors=True)
    return rec, moved, warnings, folder


#: how far :func:`moved_point` moves a continuous variable, as a share of its range
TRIAL_STEP = 0.1


def moved_point(space, x0):
    """``x0`` with every variable moved: a continuous one by ``TRIAL_STEP`` of its range towards
    the farther bound, one with listed values (integer, discrete, categorical) to the next."""
    import numpy as np

    x = np.array(x0, float)
    for k in range(space.n):
        lv = space.levels[k] if space.levels else None
        if lv is not None:
            i = int(np.argmin(np.abs(lv - x[k])))
            x[k] = lv[i + 1] if i + 1 < len(lv) else lv[i - 1]
        else:
            step = TRIAL_STEP * (space.upper[k] - space.lower[k])
            x[k] = x[k] + step if space.upper[k] - x[k] >= x[k] - space.lower[k] else x[k] - step
    return x


def rebuild_report(folder) -> Path:
    """Rewrite the views, the analysis and ``report.html`` of an output folder (finished or not)."""
    folder = Path(folder)
    if not (folder / "study.yaml").exists():
        raise NeckoptError(f"{folder}: no study.yaml here; is this a neckopt output folder?")
    study = load_study(folder / "study.yaml", check_evaluator=False)
    store = Store(folder)
    try:
        ctx = Context(study, store, None, None)
        _analysis_and_report(ctx, folder, write_views(folder, store, study), report=True)
    finally:
        store.close()
    return folder / "report.html"


def rate(folders, all_runs: bool = False, output=None):
    """The rating table of output folders; written to ``output`` (default ``FOLDER/ratings.csv``
    for one folder, ``ratings.csv`` for several).  Returns ``(table, path)``."""
    from .analysis.ratings import rating_table

    folders = [Path(f) for f in folders]
    for f in folders:
        if not (f / Store.FILE).exists():
            raise NeckoptError(f"{f}: no {Store.FILE} here; is this a neckopt output folder?")
    table = rating_table(folders, all_runs=all_runs)
    path = Path(output) if output else (folders[0] / "ratings.csv" if len(folders) == 1 else Path("ratings.csv"))
    if not table.empty:
        write_atomic(path, table.to_csv(index=False))
    return table, path


def sensitivity(folder):
    """Sobol indices on the final metamodels of an output folder; writes ``sensitivity.csv``."""
    from .analysis import sobol_sensitivity as sobol

    folder = Path(folder)
    if not (folder / "study.yaml").exists():
        raise NeckoptError(f"{folder}: no study.yaml here; is this a neckopt output folder?")
    study = load_study(folder / "study.yaml", check_evaluator=False)
    store = Store(folder, readonly=True)
    try:
        table = sobol(Context(study, store, None, None))
    finally:
        store.db.close()
    if table is None:
        raise NeckoptError(f"{folder}: no finished iteration to fit surfaces to")
    write_atomic(folder / "sensitivity.csv", table.to_csv(index=False))
    return table, folder / "sensitivity.csv"


def _analysis_and_report(ctx, out, views, report: bool):
    """The analysis tables, and with ``report`` the report."""
    tables = analyze(ctx, out, views.runs)
    if report:
        tables.update(_report_tables(ctx, views.runs))
        write_report(out, ctx.study, tables, views.summary, views.iterations, views.runs)


def _report_tables(ctx, runs) -> dict:
    """What the report shows besides the analysis: the surfaces' fit per iteration, the curves."""
    from .analysis import curve_bundles

    fits = {it["iteration"]: it["fit"] for it in ctx.store.iterations() if it.get("fit")}
    return {"fit_history": fits, "curves": curve_bundles(ctx, runs)}


LIGHT_REPORT_INTERVAL_S = 10.0  # at most one partial report per this much wall time, after the first
VIEWS_COST_RATIO = 10.0  # the views rewritten during a study at most a tenth of its wall time


def _light_report(out, study, views):
    """The report written after iterations, so a study killed at any moment still has one,
    marked partial: summary, history, iterations, failures (one plot, PNG only — the region,
    curves, fits and analysis come with the final report).  After the first iteration, then
    after any iteration ending ``LIGHT_REPORT_INTERVAL_S`` or more after the last one written:
    a study of quick runs does not spend a fifth of its time redrawing it."""
    write_report(out, study, {}, views.summary, views.iterations, views.runs, light=True)


def _claim(store: Store, study: Study, out: Path, resume: bool):
    """Take the output folder for ``study``: a new one, or with ``resume`` one holding the same
    study (the same :meth:`Study.fingerprint` and evaluator inputs), named section by section
    when it is not."""
    existing = store.get_meta("study_hash")
    if resume and existing is None:
        raise NeckoptError(
            f"{out}: no study to resume here ({Store.FILE} holds none); leave out --resume to start the study"
        )
    _check_run_folders(out, fresh=existing is None)
    if existing is not None and not resume:
        raise NeckoptError(
            f"{out}: this folder already holds a study's results; add --resume to continue it, or give another --output"
        )
    current = {**study.fingerprint(), **evaluators.input_digests(study)}
    stored = store.get_meta("fingerprint")
    if existing is not None:
        if stored is None:  # a folder written before fingerprints were kept
            changed = ["the parameters, constants, evaluator or responses"] * (existing != study.evaluation_hash()) + [
                "the seed"
            ] * (store.get_meta("seed") != study.spec.seed)
        else:
            changed = [k for k in sorted(set(stored) | set(current)) if stored.get(k) != current.get(k)]
        if changed:
            raise NeckoptError(
                f"{out}: cannot resume, changed since the runs and iterations stored here were made: "
                + "; ".join(changed)
                + ". Restore them, or give another --output"
            )
    store.set_meta(
        study_hash=study.evaluation_hash(),
        fingerprint=current,
        seed=study.spec.seed,
        name=study.spec.name,
        state="running",
        stop_reason="running",
    )


def _check_run_folders(out: Path, fresh: bool):
    """``runs/`` is a real folder of this output folder (a planted link would send the run folders,
    and their deletion, elsewhere), and a fresh store does not meet an earlier study's run folders
    (their ids start again at 1, for other points)."""
    runs = out / "runs"
    if runs.is_symlink() or (runs.exists() and not runs.is_dir()):
        raise NeckoptError(
            f"{runs} is a link or a file, not a folder of the output folder; run folders never leave "
            "it. Remove it, or give another --output"
        )
    if fresh and runs.is_dir():
        held = [p.name for p in runs.iterdir()]
        if held:
            raise NeckoptError(
                f"{out} holds {len(held)} run folders in runs/ but no study in {Store.FILE}: they "
                f"belong to an earlier study (was {Store.FILE} deleted?). Remove {runs} to start over "
                "here, or give another --output"
            )


def _logged(log, progress):
    """The progress handler that also writes ``neckopt.log``."""

    def handler(event):
        log(event)
        if progress is not None:
            progress(event)

    return handler


def _with_views(progress, out, store, study, clock=time.monotonic):
    """The progress handler that rewrites the views (and the partial report) as iterations end:
    after the first, then after any ending ``VIEWS_COST_RATIO`` times their last writing time or
    more after it ended.  Rewriting every view reads every run, so in a study of many quick
    rounds (2048 runs in 64 rounds) writing them after each round took a fifth of its time; with
    runs of minutes they are written after every iteration.  The store holds every run as it
    ends, and the views are written at the end (or failure, or interruption) of the study."""
    last = None  # monotonic time of the last partial report
    views, due = None, 0.0

    def handler(event):
        nonlocal last, views, due
        if event.get("event") == "iteration_done":
            now = clock()
            if views is None or now >= due:
                views = write_views(out, store, study)
                end = clock()
                due = end + VIEWS_COST_RATIO * (end - now)
                if study.spec.analysis.report and (last is None or end - last >= LIGHT_REPORT_INTERVAL_S):
                    _light_report(out, study, views)
                    last = clock()
            event = {**event, "summary": views.summary}
        if progress is not None:
            progress(event)

    return handler


def _strategy_keys_read(strategy) -> set:
    """The strategy keys the chosen strategy, design and metamodel optimiser read."""
    from .doe import DESIGNS
    from .optimize import OPTIMIZERS
    from .strategy.base import STRATEGIES
    from .surrogate import SURFACES

    keys = set(STRATEGIES.get(strategy.type).uses) | {"type", "iterations", "tolerance"}
    blocks = {p.options_key for axis in (DESIGNS, SURFACES) for _, p in axis.items() if p.options_key} | {
        b for _, p in OPTIMIZERS.items() for b in p.option_blocks()
    }
    chosen = set()
    if getattr(strategy, "design", None) in DESIGNS.names():
        chosen |= {DESIGNS.get(strategy.design).options_key}
    if getattr(strategy, "surface", None) in SURFACES.names():
        chosen |= {SURFACES.get(strategy.surface).options_key}
    if getattr(strategy, "optimizer", None) in OPTIMIZERS.names():
        chosen |= set(OPTIMIZERS.get(strategy.optimizer).option_blocks())
    return {k for k in keys if k not in blocks or k in chosen}


def study_as_run(study: Study) -> str:
    """The study with resolved file paths and its seed, as YAML."""
    data = study.spec.model_dump(mode="json", by_alias=True, exclude_none=True)
    for t in data.get("targets", {}).values():
        t["file"] = str((study.base_dir / t["file"]).resolve())
    st = data.get("strategy", {})
    read = _strategy_keys_read(study.spec.strategy)
    default = type(study.spec.strategy)().model_dump(mode="json", by_alias=True, exclude_none=True)
    data["strategy"] = st = {k: v for k, v in st.items() if k in read or v != default.get(k)}  # what applies
    if "points_file" in st:
        st["points_file"] = str((study.base_dir / st["points_file"]).resolve())
    head = f"# the study as run by neckopt; source: {study.path}\n"
    return head + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


__all__ = [
    "run_study",
    "load_study",
    "open_results",
    "rebuild_report",
    "rate",
    "dry_run",
    "sensitivity",
    "StudyResult",
    "Results",
]
