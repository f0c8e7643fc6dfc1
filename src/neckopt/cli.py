"""The ``neckopt`` command line: parses arguments and calls the API; nothing else."""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys

from . import __version__

EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE, EXIT_TERMINATED = 0, 1, 2, 130, 141, 143


class Terminated(KeyboardInterrupt):
    """SIGTERM (Slurm's scancel and wall-time limit): handled as Ctrl-C is — stop submitting,
    record what finished, ``state: interrupted`` — and exit 143."""


def _on_sigterm(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: the shutdown itself is not interrupted
    raise Terminated()


def _parser():
    p = argparse.ArgumentParser(
        prog="neckopt",
        description="Optimisation and design of experiments for "
        "calibrating human-body models (SRSM, D-optimal, response surfaces).",
    )
    p.add_argument("--version", action="version", version=f"neckopt {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    _add_study_commands(sub)
    _add_tool_commands(sub)
    return p


def _add_study_commands(sub):
    """run, check, report, rate, sensitivity, bench: the commands on a study or its output."""
    r = sub.add_parser("run", help="run a study")
    r.add_argument("study", help="the study file (YAML)")
    r.add_argument("--output", "-o", help="output folder (default results/<name>/)")
    r.add_argument("--resume", action="store_true", help="continue a study in its output folder, reusing finished runs")
    r.add_argument(
        "--retry-failed",
        action="store_true",
        help="with --resume: run the stored failed and timed-out runs again (e.g. after raising "
        "execution.timeout); the study may take another path from the first that succeeds",
    )
    r.add_argument("--jobs", "-j", type=int, help="concurrent runs (overrides execution.jobs)")
    r.add_argument(
        "--backend", choices=["local", "dask", "slurm"], help="where runs execute (overrides execution.backend)"
    )
    r.add_argument(
        "--dry-run", action="store_true", help="show the first design (and the Slurm job script); run nothing"
    )
    r.add_argument("--quiet", "-q", action="store_true", help="print only the result")
    r.add_argument(
        "--verbose", "-v", action="store_true", help="a line per finished run (id, status, seconds, objective)"
    )
    r.add_argument(
        "--serve",
        nargs="?",
        type=int,
        const=8765,
        metavar="PORT",
        help="a live view of the study on http://127.0.0.1:PORT/ while it runs, up to its full "
        "report (default port 8765; 0: any free one)",
    )
    c = sub.add_parser("check", help="validate a study file without running it (no code of the study runs)")
    c.add_argument("study")
    c.add_argument(
        "--trial",
        action="store_true",
        help="then run the start point and a point with every variable moved in a scratch "
        "folder, show the responses or why a run failed, and name the variables that changed no "
        "response",
    )
    rep = sub.add_parser("report", help="rebuild the report of an output folder")
    rep.add_argument("folder")
    rep.add_argument(
        "--screenshot",
        action="store_true",
        help="check it in headless Chromium (images, sections, no network) and write "
        "report.png, the whole page (a report that is current is not rebuilt first)",
    )
    rt = sub.add_parser("rate", help="CORA and ISO/TS 18571 ratings of output folders (one row per configuration)")
    rt.add_argument("folders", nargs="+")
    rt.add_argument("--all-runs", action="store_true", help="every successful run, not only each folder's best")
    rt.add_argument("--output", "-o", help="CSV to write (default FOLDER/ratings.csv, or ./ratings.csv for several)")
    se = sub.add_parser("sensitivity", help="Sobol indices on the final metamodels of an output folder")
    se.add_argument("folder")
    b = sub.add_parser("bench", help="the study's strategy against optuna, scipy and bayes_opt on the same budget")
    b.add_argument("study")
    b.add_argument(
        "--budget",
        type=int,
        help="evaluations per method and seed (default: what the study's strategy would use at its iteration limit)",
    )
    b.add_argument("--seeds", type=int, default=10, help="seeds per method (default 10)")
    b.add_argument(
        "--against",
        help="comma-separated peers: optuna-tpe, optuna-cmaes, random, qmc, "
        "scipy-dual-annealing, bayes-opt-sdr (default: all but qmc); with several objectives "
        "optuna-nsga2, pymoo-nsga2, optuna-tpe (MOTPE), random, qmc (default: all but qmc)",
    )
    b.add_argument("--noise", type=float, default=0.0, help="SD of the noise added to the objective the methods see")
    b.add_argument(
        "--batch", type=int, help="trials per round of the optuna peers (default: SRSM's runs per iteration)"
    )
    b.add_argument("--output", "-o", help="output folder (default results/<name>-bench/)")


def _add_tool_commands(sub):
    """init, schema, channels, serve, export, validate: starting, inspecting and sharing."""
    ini = sub.add_parser("init", help="write a commented starter study (and the files it reads) to begin from")
    ini.add_argument(
        "--evaluator",
        "-e",
        required=True,
        choices=["command", "python", "headneck"],
        help="command: an external solver (an LS-DYNA-style deck and a stand-in solver); python: "
        "your function; headneck: the built-in head-neck simulator",
    )
    ini.add_argument(
        "file",
        nargs="?",
        default="study.yaml",
        help="the study file to write (default study.yaml); its files go beside it",
    )
    sub.add_parser("schema", help="print the JSON Schema of study files")
    ch = sub.add_parser("channels", help="list an evaluator's channels and scalars with units")
    ch.add_argument("evaluator", choices=["headneck"])
    ch.add_argument("--model", default="female50", choices=["female50", "male50"])
    sv = sub.add_parser("serve", help="a live view of a study's output folder on 127.0.0.1 (while it runs, or after)")
    sv.add_argument("folder")
    sv.add_argument("--port", type=int, default=8765, help="port on 127.0.0.1 (default 8765; 0: any free one)")
    sv.add_argument(
        "--screenshot",
        metavar="PNG",
        help="open the live view once in headless Chromium, check it "
        "(sections, images, no external request) and write this screenshot, then stop",
    )
    ex = sub.add_parser("export", help="write an output folder's runs for other tools (optuna)")
    ex.add_argument("folder")
    ex.add_argument(
        "--optuna",
        required=True,
        metavar="URL",
        help="an optuna storage URL, e.g. sqlite:///study.db (optuna-dashboard sqlite:///study.db shows it)",
    )
    ex.add_argument("--study-name", help="the optuna study's name (default: the study's)")
    v = sub.add_parser(
        "validate",
        help="the head-neck model's validation protocol: calibration and "
        "validation cases, scores per channel (docs/validation.md)",
    )
    v.add_argument("--output", "-o", help="also write the rows as CSV")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    from .errors import NeckoptError, StudyError

    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        code = _COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except StudyError as exc:  # each line already reads FILE:LINE: key: message
        print(exc, file=sys.stderr)
        return exc.exit_code
    except NeckoptError as exc:
        print(f"neckopt: {exc}", file=sys.stderr)
        return exc.exit_code
    except Terminated:
        print("neckopt: terminated (SIGTERM); finished runs are stored, continue with --resume", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("neckopt: interrupted; finished runs are stored, continue with --resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `neckopt run … | head`: the reader left; the results are written
        _discard(sys.stdout)
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # the environment: a full disk, a read-only folder, a vanished file
        where = f"{exc.filename}: " if exc.filename else ""
        print(
            f"neckopt: {where}{exc.strerror or exc}; what was recorded before is kept (--resume continues)",
            file=sys.stderr,
        )
        return EXIT_INPUT
    finally:
        signal.signal(signal.SIGTERM, previous)


def _discard(stream):
    """Send what is still written to ``stream`` to the null device, so that closing it at exit
    does not raise again (Python docs, signal module, "Note on SIGPIPE")."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())


def _run(args) -> int:
    from .api import run_study

    if args.dry_run:
        from .api import dry_run

        print(dry_run(args.study, jobs=args.jobs, backend=args.backend, output=args.output))
        return EXIT_OK
    show = _Progress(enabled=not args.quiet, verbose=args.verbose)
    live = _serve_while_running(args) if args.serve is not None else None
    try:
        res = run_study(
            args.study,
            output=args.output,
            resume=args.resume,
            jobs=args.jobs,
            progress=show,
            backend=args.backend,
            retry_failed=args.retry_failed,
        )
    finally:
        show.close()
        if live is not None:
            live()
    s = res.summary
    print(f"{res.stop_reason}")
    if args.resume:
        from .progress import resumed_line

        print(resumed_line(res.reused, res.new_runs))
    if args.retry_failed:
        ok = int((res.runs["run"].isin(res.retried) & (res.runs["status"] == "ok")).sum())
        print(f"retried {len(res.retried)} failed runs: {ok} ok now")
    print(
        f"evaluations: {s['evaluations']} ({s['failed']} failed), iterations: {s['iterations']}"
        + (f", rounds: {s['rounds']}" if s.get("rounds") else "")
    )
    probabilities = res.output / "monte_carlo_probabilities.csv"
    if res.study is not None and res.study.spec.strategy.type == "monte_carlo":
        for line in _probability_lines(probabilities):
            print(line)
    elif (s.get("pareto") or {}).get("extremes"):
        for line in _front_lines(s["pareto"]):
            print(line)
    elif res.best is not None:
        params = ", ".join(f"{k} = {v:.6g}" for k, v in res.best.parameters.items())
        print(f"best: run {res.best.run}, objective {res.best.objective:.6g}: {params}")
    print(f"results: {res.output}")
    if args.quiet:  # said as the first iteration ended, unless quiet
        for w in s.get("warnings", []):
            print(f"neckopt: warning: {w}", file=sys.stderr)
    if (
        res.best is not None
        and not res.best.feasible
        and s.get("state") == "finished"
        and res.study is not None
        and res.study.spec.strategy.type not in ("monte_carlo", "doe")
    ):
        why = res.best.infeasible or "it violates a constraint"
        print(f"neckopt: the best design is not feasible: {why}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_FAILED if res.failed or res.best is None else EXIT_OK


def _front_lines(front: dict) -> list[str]:
    """Several objectives: the Pareto front, its extremes and its knee (not one best run)."""
    hv = front.get("hypervolume")
    out = [
        f"Pareto front: {front['count']} non-dominated runs"
        + (f", hypervolume {hv:.6g}" if hv is not None else "")
        + " (every one in pareto.csv)"
    ]

    def point(p):
        objectives = ", ".join(f"{k} {v:.6g}" for k, v in p["objectives"].items())
        params = ", ".join(
            f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in p["parameters"].items()
        )
        return f"run {p['run']}: {objectives}; {params}"

    out += [f"  best {name}: {point(p)}" for name, p in front["extremes"].items()]
    out.append(f"  knee: {point(front['knee'])}")
    return out


def _serve_while_running(args):
    """``run --serve``: the live view of the study's output folder in a thread, started before the
    folder exists; returns the function that stops it — once a watching browser has had the full
    report (``linger``)."""
    import threading
    from pathlib import Path

    from .api import default_output
    from .report.live import linger, server
    from .study import load_study

    folder = Path(args.output) if args.output else default_output(load_study(args.study, check_evaluator=False))
    httpd = server(folder, args.serve)
    threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.2}, daemon=True).start()
    print(f"live view of {folder}: http://127.0.0.1:{httpd.server_address[1]}/", file=sys.stderr, flush=True)

    def stop():
        linger(httpd)
        httpd.shutdown()
        httpd.server_close()

    return stop


def _probability_lines(path) -> list[str]:
    """One line per constraint bound of a monte_carlo study: Monte Carlo, FORM, importance sampling."""
    import pandas as pd

    if not path.exists():
        return []
    out = []
    try:
        rows = pd.read_csv(path).to_dict("records")
    except pd.errors.EmptyDataError:  # a study without constraint bounds: no row, no column
        return []
    for r in rows:
        line = (
            f"P({r['response']} {'>' if r['side'] == 'upper' else '<'} {r['threshold']:g}): Monte Carlo "
            f"{r['mc_probability']:.3g} [{r['mc_ci_low']:.3g}, {r['mc_ci_high']:.3g}]"
        )
        if pd.notna(r.get("beta")):
            line += (
                f"; FORM beta {r['beta']:.4g}, {r['form_probability']:.3g}; importance sampling "
                f"{r['is_probability']:.3g} [{r['is_ci_low']:.3g}, {r['is_ci_high']:.3g}]"
            )
        elif isinstance(r.get("error"), str):
            line += f"; {r['error']}"
        out.append(line)
    return out


def _check(args) -> int:
    from .study import load_study

    study = load_study(args.study)
    s = study.spec
    cases = f"{len(study.cases)} load cases, " if study.multi_case else ""
    print(
        f"{args.study}: ok — {len(s.parameters)} parameters, {cases}{len(study.responses)} responses, "
        f"{len(s.terms)} objective terms, {len(s.constraints)} constraints, "
        f"evaluator {s.evaluator.type}, strategy {s.strategy.type}"
    )
    if not args.trial:
        return EXIT_OK
    from .api import trial

    rec, moved, warnings, folder = trial(args.study)
    point = ", ".join(f"{n} = {v:.6g}" for n, v in zip(s.parameters, rec.x))
    if not rec.ok:
        print(
            f"trial run at the start point ({point}): {rec.status}: {rec.message}\nits files: {folder}", file=sys.stderr
        )
        return EXIT_FAILED
    print(f"trial run at the start point ({point}): ok")
    for name, v in rec.scalars.items():
        print(f"  {name} = {v:.6g}")
    for name, (t, y) in rec.histories.items():
        print(f"  {name}: history of {len(t)} samples, t {t[0]:.4g} to {t[-1]:.4g}, {y.min():.4g} to {y.max():.4g}")
    print(f"  objective = {rec.objective:.6g}" + (f", violation = {rec.violation:.3g}" if rec.violation else ""))
    other = ", ".join(f"{n} = {v:.6g}" for n, v in zip(s.parameters, moved.x))
    if not moved.ok:
        print(
            f"trial run with every variable moved ({other}): {moved.status}: {moved.message}\nits files: {folder}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    print(f"trial run with every variable moved ({other}): ok, objective = {moved.objective:.6g}")
    for w in warnings:
        print(f"neckopt: {w}", file=sys.stderr)
    return EXIT_FAILED if warnings else EXIT_OK


def _report(args) -> int:
    from pathlib import Path

    from .api import rebuild_report
    from .report import is_current

    if args.screenshot and (Path(args.folder) / "study.yaml").exists() and is_current(args.folder):
        path = Path(args.folder) / "report.html"
        print(f"{path} (current: not rebuilt)")
    else:
        path = rebuild_report(args.folder)
        print(path)
    if args.screenshot:
        from .report.browser import inspect

        shot = path.parent / "report.png"
        r = inspect(path, screenshot=shot)
        ok, total = r["images"]
        print(
            f"rendered: {r['sections']} sections, {ok}/{total} images, {r['resources']} external requests; "
            f"{shot} ({r['height']} px high)"
        )
        if ok != total or r["resources"]:
            return EXIT_FAILED
    return EXIT_OK


def _rate(args) -> int:
    from .api import rate

    table, path = rate(args.folders, all_runs=args.all_runs, output=args.output)
    if table.empty:
        print(
            "neckopt: no rated histories in these folders (a study rates the histories of its curve terms "
            "or its 'ratings:')",
            file=sys.stderr,
        )
        return EXIT_INPUT
    with __import__("pandas").option_context("display.width", 200, "display.max_columns", 50):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"written: {path}")
    return EXIT_OK


def _sensitivity(args) -> int:
    from .api import sensitivity

    table, path = sensitivity(args.folder)
    with __import__("pandas").option_context("display.width", 200):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"written: {path}")
    return EXIT_OK


def _bench(args) -> int:
    from .bench import bench

    if (args.budget is not None and args.budget < 2) or args.seeds < 1 or args.noise < 0 or (args.batch or 1) < 1:
        print(
            "neckopt: --budget must be at least 2, --seeds and --batch at least 1, --noise not negative",
            file=sys.stderr,
        )
        return EXIT_INPUT
    against = [m.strip() for m in args.against.split(",") if m.strip()] if args.against else None
    res = bench(
        args.study,
        budget=args.budget,
        seeds=args.seeds,
        against=against,
        noise=args.noise,
        batch=args.batch,
        output=args.output,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    with __import__("pandas").option_context("display.width", 250, "display.max_columns", 30):
        print(res.summary.to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    ref = "unknown" if res.reference is None else f"{res.reference:.6g}"
    print(f"reference optimum: {ref}; results: {res.output}")
    return EXIT_OK


def _init(args) -> int:
    from shlex import quote

    from .starters import write

    written = write(args.evaluator, args.file)
    print(f"wrote {', '.join(str(p) for p in written)}")
    print(f"next: neckopt check {quote(str(written[0]))}, then neckopt run {quote(str(written[0]))}")
    return EXIT_OK


def _schema(args) -> int:
    from .study import json_schema

    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


def _channels(args) -> int:
    from .headneck.channels import table

    rows = table(args.model)
    width = max(len(r[1]) for r in rows)
    for kind, name, unit, desc in rows:
        print(f"{kind:8s} {name:{width}s}  [{unit}]  {desc}")
    return EXIT_OK


def _serve(args) -> int:
    from .report.live import server

    httpd = server(args.folder, 0 if args.screenshot else args.port)
    url = f"http://127.0.0.1:{httpd.server_address[1]}/"
    if args.screenshot:
        import threading

        from .report.browser import inspect

        threading.Thread(target=httpd.serve_forever, daemon=True).start()
        try:
            r = inspect(url, screenshot=args.screenshot, height=3000)
        finally:
            httpd.shutdown()
            httpd.server_close()
        ok, total = r["images"]
        print(
            f"rendered: {r['sections']} sections, {ok}/{total} images, {r['resources']} external requests; "
            f"{args.screenshot}"
        )
        return EXIT_OK if ok == total and not r["resources"] else EXIT_FAILED
    from pathlib import Path

    waiting = "" if (Path(args.folder) / "study.yaml").exists() else "; waiting for the study to start there"
    print(f"live view of {args.folder}: {url} (Ctrl-C stops it){waiting}", flush=True)
    try:
        httpd.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        httpd.server_close()
    return EXIT_OK


def _export(args) -> int:
    from .export import to_optuna

    study = to_optuna(args.folder, args.optuna, args.study_name)
    print(f"{len(study.trials)} runs written to {args.optuna} as optuna study {study.study_name!r}")
    return EXIT_OK


def _validate(args) -> int:
    from .headneck import protocol

    rows = protocol.run()
    print(protocol.markdown(rows))
    if args.output:
        from .fileio import write_atomic

        write_atomic(args.output, __import__("pandas").DataFrame(rows).to_csv(index=False))
        print(f"written: {args.output}")
    bad = protocol.failures(rows)
    for r in bad:
        print(
            f"neckopt: {r['case']}: {r['channel']}: {r['value']:.0%} inside, below {protocol.PASS_INSIDE:.0%}",
            file=sys.stderr,
        )
    return EXIT_FAILED if bad else EXIT_OK


_COMMANDS = {
    "serve": _serve,
    "export": _export,
    "validate": _validate,
    "channels": _channels,
    "run": _run,
    "check": _check,
    "report": _report,
    "rate": _rate,
    "sensitivity": _sensitivity,
    "schema": _schema,
    "bench": _bench,
    "init": _init,
}


class _Progress:
    """On a terminal, a tqdm bar over the iterations (with its total and a time estimate) and the
    line of every finished iteration above it; elsewhere (a batch job) the iteration lines and a
    heartbeat line every few minutes while runs are in flight.  ``verbose``: a line per run."""

    HEARTBEAT_S = 300.0

    def __init__(self, enabled=True, verbose=False):
        from .progress import Tally

        self.enabled, self.verbose = enabled, verbose
        self.tty = sys.stderr.isatty()
        self.bar = None
        self.tally = Tally()
        self.heartbeat = None
        if enabled and not self.tty:
            from .progress import Heartbeat

            self.heartbeat = Heartbeat(self.tally, self._print, self.HEARTBEAT_S)

    def __call__(self, ev):
        if not self.enabled:
            return
        try:
            self._show(ev)
        except BrokenPipeError:  # `neckopt run … 2>&1 | head`: stop showing, keep running
            self.enabled, self.bar = False, None
            self.close()
            _discard(sys.stderr)

    def _print(self, line):
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)
        if self.heartbeat is not None:
            self.heartbeat.touched()

    def _show(self, ev):
        from .progress import lines_of

        self.tally.update(ev)
        kind = ev.get("event")
        if kind == "iteration" and self.tty:
            from tqdm import tqdm

            if self.bar is None:
                self.bar = tqdm(total=ev["of"], desc="iterations", unit="it", file=sys.stderr, dynamic_ncols=True)
            self.bar.total = ev["of"]
            self.bar.set_description(f"iteration {ev['iteration']}/{ev['of']}")
        for line in lines_of(ev, self.tally, runs=self.verbose):
            self._print(line)
        if self.bar is not None:
            if kind == "iteration_done":
                self.bar.update(1)
            if kind in ("run", "reused", "iteration_done"):
                from .progress import postfix

                self.bar.set_postfix_str(postfix(self.tally))

    def close(self):
        if self.bar is not None:
            self.bar.close()
        if self.heartbeat is not None:
            self.heartbeat.stop()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
