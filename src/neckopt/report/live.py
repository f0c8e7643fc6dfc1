"""``neckopt serve FOLDER``: the report of a study while it runs, on 127.0.0.1.

Each request reads the output folder's store read-only (SQLite, as a second reader beside the
running study) and renders the partial report in memory: the results card, the latest runs, the
optimisation history, the iterations, the failures with their reasons.  While the study runs the
page reloads itself; once it is finished, the folder's full ``report.html`` is served.  GET only;
nothing is written into the folder.
"""
from __future__ import annotations

import html
import tempfile
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from ..errors import NeckoptError

REFRESH_S = 5


def page(folder) -> str:
    """The live view's HTML for the output folder ``folder``, as it is now."""
    from ..results import iterations_frame, pareto_runs, study_runs, summary
    from ..store import Store
    from ..study import load_study
    from . import plots, render
    folder = Path(folder)
    study = load_study(folder / "study.yaml", check_evaluator=False)
    store = Store(folder, readonly=True)
    try:
        runs, its = study_runs(store, study), iterations_frame(store)
        summ = summary(store, runs, its, list(study.spec.parameters), study.spec.seed)
    finally:
        store.db.close()
    report = folder / "report.html"
    if summ.get("state") == "finished" and report.exists():
        text = report.read_text(encoding="utf-8")
        if "class='partial'" not in text:    # the final report (not the partial one before it)
            return text
    if study.spec.multi_objective and len(runs):
        summ["pareto"] = {"runs": [int(r) for r in pareto_runs(runs, study.spec)["run"]]}
    with tempfile.TemporaryDirectory(prefix="neckopt-live-") as tmp:
        def plot_file(name):
            return plots.PlotFile(Path(tmp) / name, ())
        return render(plot_file, study, {}, summ, its, runs, light=True,
                      live={"refresh_s": REFRESH_S, "source": str(folder)})


class _Handler(BaseHTTPRequestHandler):
    folder: Path = Path(".")
    lock = threading.Lock()           # one render at a time (matplotlib is not thread-safe)

    def do_GET(self):                 # noqa: N802 (http.server's name)
        path = self.path.split("?", 1)[0]
        if path in ("/", "/index.html"):
            try:
                with self.lock:
                    body = page(self.folder).encode("utf-8")
            except Exception as exc:  # a folder being written: say so on the page, keep serving
                body = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><meta http-equiv='refresh' content="
                        f"'{REFRESH_S}'></head><body><p>{html.escape(type(exc).__name__)}: {html.escape(str(exc))}"
                        "</p></body></html>").encode("utf-8")
            return self._send(HTTPStatus.OK, "text/html; charset=utf-8", body)
        if path == "/neckopt.log" and (self.folder / "neckopt.log").exists():
            return self._send(HTTPStatus.OK, "text/plain; charset=utf-8", (self.folder / "neckopt.log").read_bytes())
        return self._send(HTTPStatus.NOT_FOUND, "text/plain; charset=utf-8", b"not found\n")

    def _refuse(self):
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


def server(folder, port: int = 0, host: str = "127.0.0.1") -> ThreadingHTTPServer:
    """An HTTP server for the live view of ``folder`` (not yet serving; ``port`` 0: any free one)."""
    folder = Path(folder)
    if not (folder / "study.yaml").exists():
        raise NeckoptError(f"{folder}: no study.yaml here; is this a neckopt output folder (a study that has started)?")
    handler = type("LiveHandler", (_Handler,), {"folder": folder})
    try:
        return ThreadingHTTPServer((host, port), handler)
    except OSError as exc:
        raise NeckoptError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
