"""``neckopt serve FOLDER``: the report of a study while it runs, on 127.0.0.1.

Each request reads the output folder's store read-only (SQLite, as a second reader beside the
running study) and renders the partial report in memory: the results card, the latest runs, the
optimisation history, the iterations, the failures with their reasons, the best run's curves
against the targets (its histories alone are read, drawn by the embedded plotly.js), "iteration k
of n" with an estimate of the time left, and the runs in flight.  The page reloads itself until
the folder's full ``report.html`` exists, which is then served (a folder that does not exist yet:
a page that waits for it).  GET and HEAD only; nothing is written into the folder.  Only requests
addressed to the server itself (``Host`` 127.0.0.1, localhost or [::1] with its port) are answered:
a web page that rebinds its own name to 127.0.0.1 (DNS rebinding) cannot read the live view or the
log through the user's browser.  Files are served only when they are regular files in the folder,
never through a link.
"""

from __future__ import annotations

import html
import os
import stat
import tempfile
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote

from ..errors import NeckoptError
from ..labels import MATPLOTLIB_LOCK

REFRESH_S = 5


def page(folder) -> str:
    """The live view's HTML for the output folder ``folder``, as it is now."""
    from ..results import front_summary, iterations_frame, study_runs, summary
    from ..store import Store
    from ..study import load_study
    from . import plots, render

    folder = Path(folder)
    if not (folder / "study.yaml").is_file() or not (folder / Store.FILE).is_file():
        return _waiting(folder)
    study = load_study(folder / "study.yaml", check_evaluator=False)
    store = Store(folder, readonly=True)
    try:
        runs, its = study_runs(store, study), iterations_frame(store)
        summ = summary(store, runs, its, list(study.spec.parameters), study.spec.seed)
        times = store.db.execute("SELECT id, iteration, status, created, finished FROM runs").fetchall()
        report = regular_file(folder, "report.html")
        if summ.get("state") == "finished" and report is not None:
            text = report.decode("utf-8", errors="replace")
            if "class='partial'" not in text:  # the final report (not the partial one before it)
                return text
        tables = {"curves": best_curves(study, store, runs)}
    finally:
        store.db.close()
    if study.spec.multi_objective and len(runs):
        hvs = its["hypervolume"].dropna() if "hypervolume" in its else []
        hv = float(hvs.iloc[-1]) if len(hvs) else None
        summ["pareto"] = front_summary(runs, study.spec, hv)
    with tempfile.TemporaryDirectory(prefix="neckopt-live-") as tmp:

        def plot_file(name):
            return plots.PlotFile(Path(tmp) / name, ())

        return render(
            plot_file,
            study,
            tables,
            summ,
            its,
            runs,
            light=True,
            live={
                "refresh_s": REFRESH_S,
                "source": str(folder),
                "progress": progress_text(study, summ, len(its), times),
            },
        )


def best_curves(study, store, runs) -> dict:
    """The curve terms' bundles of the best run so far (its histories at the target times, the
    targets, CORA's corridors) as the full report draws them, read from ``store`` for that one
    run alone; ``{}`` for a study without curve terms or before a run succeeded."""
    from ..analysis import curve_bundles
    from ..strategy import Context

    if runs.empty or not (runs["status"] == "ok").any():
        return {}
    ctx = Context(study, store, None, None)
    return curve_bundles(ctx, runs, best_only=True) if ctx.composite.curve_terms else {}


def progress_text(study, summ: dict, done: int, times, now: float | None = None) -> str:
    """ "iteration k of n, about … left; runs in flight: …" of a study from its finished iterations
    (``done``) and its runs' ``(id, iteration, status, created, finished)`` (epoch seconds).  The
    time left: the mean time of an iteration so far times the iterations left, less the time
    since the last one ended."""
    import time

    now = time.time() if now is None else now
    of = getattr(study.spec.strategy, "iterations", None)
    state = summ.get("state")
    parts = []
    if state in (None, "running"):
        k = done + 1 if of is None or done < of else done
        parts.append(f"iteration {k}" + (f" of {of}" if of else ""))
        started = [c for _, _, _, c, _ in times if c is not None]
        ended = [f for _, it, st, _, f in times if f is not None and it <= done]
        if of and done and started and ended and done < of:
            per = (max(ended) - min(started)) / done
            left = max(0.0, max(ended) + per * (of - done) - now)
            parts.append(
                f"about {_duration(left)} left at {_duration(per)} an iteration (at most; the study may stop earlier)"
            )
        flying = [(i, c) for i, _, st, c, _ in times if st == "running"]
        if flying:
            shown = ", ".join(f"run {i} ({_duration(now - c)})" if c else f"run {i}" for i, c in flying[:12])
            parts.append(f"{len(flying)} runs in flight: {shown}" + (", …" if len(flying) > 12 else ""))
        else:
            parts.append("no run in flight")
    elif state == "finished":
        parts.append(f"finished after {done} iterations; the full report is being drawn")
    return "; ".join(parts)


def _duration(s: float) -> str:
    s = max(0.0, float(s))
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _waiting(folder) -> str:
    """The page of a folder the study has not written yet: it reloads until it has."""
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<meta http-equiv='refresh' content='{REFRESH_S}'><title>waiting — neckopt</title></head>"
        "<body style='font-family:sans-serif;max-width:1100px;margin:2em auto'>"
        f"<p class='live'>Live view of {html.escape(str(folder))}: waiting for the "
        f"study to start (reloaded every {REFRESH_S} s).</p></body></html>"
    )


def regular_file(folder, name: str) -> bytes | None:
    """The bytes of ``folder/name`` if it is a regular file there (not a symbolic link, which
    could point anywhere, nor a device or a folder); ``None`` otherwise."""
    try:
        fd = os.open(Path(folder) / name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:  # missing, unreadable, or a link (ELOOP)
        return None
    with os.fdopen(fd, "rb") as f:
        return f.read() if stat.S_ISREG(os.fstat(fd).st_mode) else None


def _addressed_to(host_header: str | None, port: int, bound: str) -> bool:
    """Whether a request's ``Host`` names this server: 127.0.0.1, localhost, [::1] or the bound
    address, with the server's port (RFC 9110 §7.2; a browser sends the name it resolved)."""
    if not host_header:
        return False
    name, _, given = host_header.strip().lower().rpartition(":")
    if not name or "]" in given:  # no port given ("localhost", "[::1]")
        name, given = host_header.strip().lower(), ""
    names = {"127.0.0.1", "localhost", "[::1]", bound.lower(), f"[{bound.lower()}]"}
    return name in names and given == str(port)


class _Handler(BaseHTTPRequestHandler):
    folder: Path = Path(".")
    lock = MATPLOTLIB_LOCK  # one page at a time, and not while the study draws (matplotlib is not thread-safe)
    pages = 0  # pages sent (a study run with --serve lingers after its end if any)
    asked_at = None  # time.monotonic() of the last request for the page
    answered_at = None  # and of the end of the last answer to one
    final_sent = False  # the full report (a page without a reload) has been sent

    def _misaddressed(self) -> bool:
        """Refuse (403) a request whose ``Host`` is not this server's address."""
        host, port = self.server.server_address[:2]
        if _addressed_to(self.headers.get("Host"), port, host):
            return False
        self._send(
            HTTPStatus.FORBIDDEN,
            "text/plain; charset=utf-8",
            f"this live view answers only to http://127.0.0.1:{port}/ and http://localhost:{port}/\n".encode("utf-8"),
        )
        return True

    def do_GET(self):  # noqa: N802 (http.server's name)
        if self._misaddressed():
            return None
        path = unquote(self.path.split("?", 1)[0].split("#", 1)[0])
        if path in ("/", "/index.html"):
            type(self).asked_at = time.monotonic()
            try:
                with self.lock:
                    body = page(self.folder).encode("utf-8")
                    type(self).pages += 1
                    type(self).final_sent |= b"http-equiv='refresh'" not in body
            except Exception as exc:  # a folder being written: say so on the page, keep serving
                body = (
                    f"<!DOCTYPE html><html><head><meta charset='utf-8'><meta http-equiv='refresh' content="
                    f"'{REFRESH_S}'></head><body><p>{html.escape(type(exc).__name__)}: {html.escape(str(exc))}"
                    "</p></body></html>"
                ).encode("utf-8")
            try:
                return self._send(HTTPStatus.OK, "text/html; charset=utf-8", body)
            finally:
                type(self).answered_at = time.monotonic()
        log = regular_file(self.folder, "neckopt.log") if path == "/neckopt.log" else None
        if log is not None:
            return self._send(HTTPStatus.OK, "text/plain; charset=utf-8", log)
        return self._send(HTTPStatus.NOT_FOUND, "text/plain; charset=utf-8", b"not found\n")

    do_HEAD = do_GET  # noqa: N815 (the same answer; _send leaves out the body)

    def _refuse(self):
        if not self._misaddressed():
            self._send(HTTPStatus.METHOD_NOT_ALLOWED, "text/plain; charset=utf-8", b"read-only\n")

    do_POST = do_PUT = do_DELETE = do_PATCH = _refuse  # noqa: N815

    def _send(self, status, ctype, body: bytes):
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def log_message(self, format, *args):  # quiet: the terminal belongs to the user
        pass


def linger(httpd: ThreadingHTTPServer, longest_s: float = 120.0, patience_s: float = 2 * REFRESH_S + 1) -> None:
    """After the study's end, keep serving while a browser watches and has not yet been sent the
    full report: until it has, or until no reload came for ``patience_s`` (two refresh intervals:
    it left) after the last answer, or ``longest_s``.  Quiet is counted from the end of the last
    answer, not from its request, and never while a request is being answered: a page slow to
    render on a busy machine is waited for, not cut off."""
    handler, end = httpd.RequestHandlerClass, time.monotonic()
    if handler.asked_at is None:  # nobody asked for the page: nobody watches
        return
    while not handler.final_sent and time.monotonic() - end < longest_s:
        answered = handler.answered_at
        answering = answered is None or handler.asked_at > answered  # a request not yet answered
        if not answering and time.monotonic() - max(end, answered) > patience_s:
            return
        time.sleep(0.1)


def server(folder, port: int = 0, host: str = "127.0.0.1") -> ThreadingHTTPServer:
    """An HTTP server for the live view of ``folder`` (not yet serving; ``port`` 0: any free one)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise NeckoptError(f"{folder}: not a folder; the live view shows a study's output folder")
    names = [p.name for p in folder.iterdir()] if folder.is_dir() else []
    if names and "study.yaml" not in names and not any(n.startswith("neckopt") for n in names):
        raise NeckoptError(f"{folder}: no study.yaml here; is this a neckopt output folder (a study that has started)?")
    if not 0 <= port <= 65535:
        raise NeckoptError(f"--port {port}: a port is a number from 0 to 65535 (0: any free one)")
    handler = type(
        "LiveHandler",
        (_Handler,),
        {"folder": folder.resolve(), "pages": 0, "asked_at": None, "answered_at": None, "final_sent": False},
    )
    try:
        return ThreadingHTTPServer((host, port), handler)
    except OSError as exc:
        raise NeckoptError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
