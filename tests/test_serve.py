"""neckopt serve: the live view answers only to its own address, only GET and HEAD, and sends only
regular files of the output folder.  Each test starts the server on a free port in a thread and
talks to it on 127.0.0.1."""

import contextlib
import http.client
import threading

import pytest

from conftest import STUDIES
from neckopt.cli import main
from neckopt.report.live import server
from neckopt.store import Store
from test_export import stored_study


@pytest.fixture
def out(tmp_path):
    stored_study(STUDIES / "twin-oscillator.yaml", tmp_path / "out")
    (tmp_path / "out" / "neckopt.log").write_text("2026-01-01T00:00:00Z run 1 ok\n")
    return tmp_path / "out"


@contextlib.contextmanager
def serving(folder):
    """The live view of ``folder`` on a free port (the port), stopped on leaving."""
    httpd = server(folder, 0)
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        yield httpd.server_address[1]
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


def ask(port, path, method="GET", host=None):
    """``(status, headers, body)`` of one request; ``host``: the Host header (default the server's
    own address; ``""``: none)."""
    con = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        con.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        host = f"127.0.0.1:{port}" if host is None else host
        if host:
            con.putheader("Host", host)
        con.endheaders()
        r = con.getresponse()
        return r.status, dict(r.getheaders()), r.read()
    finally:
        con.close()


@pytest.mark.parametrize("port", ["99999", "65536", "-1"])
def test_serve_refuses_a_port_outside_0_to_65535_with_a_message(out, port, capsys):
    assert main(["serve", str(out), "--port", port]) == 2
    err = capsys.readouterr().err
    assert "0 to 65535" in err and "Traceback" not in err


def test_serve_answers_head_with_the_headers_of_get_and_no_body(out):
    with serving(out) as port:
        for path in ("/neckopt.log", "/"):
            got = ask(port, path)
            head = ask(port, path, "HEAD")
            assert head[0] == got[0] == 200 and head[2] == b"" and got[2], path
            assert head[1]["Content-Type"] == got[1]["Content-Type"]
        assert int(head[1]["Content-Length"]) > 1000  # the page's length, as GET sends it
        assert ask(port, "/nothing", "HEAD")[0] == 404


def test_serve_refuses_requests_addressed_to_another_host_against_dns_rebinding(out):
    with serving(out) as port:
        for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"LOCALHOST:{port}", f"[::1]:{port}"):
            status, _, body = ask(port, "/neckopt.log", host=host)
            assert status == 200 and b"run 1 ok" in body, host
        for host in (
            f"attacker.example:{port}",
            f"127.0.0.1.attacker.example:{port}",
            f"localhost:{port + 1}",
            "localhost",
            "127.0.0.1",
            "",
        ):
            for path in ("/neckopt.log", "/"):
                status, _, body = ask(port, path, host=host)
                assert status == 403 and b"run 1 ok" not in body and b"<html" not in body, (host, path)
        assert ask(port, "/", "POST", host=f"attacker.example:{port}")[0] == 403


def test_serve_sends_no_file_through_a_link_or_outside_the_folder(out, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("the secret outside the folder\n")
    (out / "neckopt.log").unlink()
    (out / "neckopt.log").symlink_to(secret)
    (out / "report.html").symlink_to(secret)
    store = Store(out)
    store.set_meta(state="finished")  # a finished study: its report.html would be sent
    store.close()
    with serving(out) as port:
        assert ask(port, "/neckopt.log")[0] == 404
        status, _, body = ask(port, "/")
        assert status == 200 and b"Live view of" in body  # the live page, not the link's target
        for path in (
            "/../secret.txt",
            "/%2e%2e/secret.txt",
            "/%2E%2E%2Fsecret.txt",
            "/..%2fsecret.txt",
            "/neckopt.log/../../secret.txt",
            "//" + str(secret).lstrip("/"),
        ):
            status, _, body = ask(port, path)
            assert status == 404, path
        for path in ("/", "/neckopt.log") + ("/../secret.txt", "/%2e%2e/secret.txt"):
            assert b"the secret" not in ask(port, path)[2], path


def test_serve_on_a_folder_not_there_yet_waits_for_the_study_and_then_shows_it(tmp_path):
    later = tmp_path / "later"
    with serving(later) as port:
        status, _, body = ask(port, "/")
        assert status == 200 and b"waiting for the study to start" in body and b"http-equiv='refresh'" in body
        assert f"Live view of {later}:".encode() in body  # the folder it waits for, by name
        stored_study(STUDIES / "twin-oscillator.yaml", later)
        status, _, body = ask(port, "/")
        assert status == 200 and b"Live view of" in body and b"<h2>Summary</h2>" in body
        assert b"http-equiv='refresh'" in body  # no full report yet: it keeps reloading


def test_the_waiting_page_names_the_folder_it_waits_for_with_its_text_escaped(tmp_path):
    import html

    from neckopt.report.live import page

    folder = tmp_path / "study <b>&'s"
    text = page(folder)
    assert f"Live view of {html.escape(str(folder))}: waiting for the study to start" in text
    assert "{" not in text and "<b>" not in text  # no template text, no markup from the name


def test_the_live_progress_line_counts_iterations_estimates_the_time_left_and_lists_runs_in_flight(tmp_path):
    from neckopt.report.live import progress_text
    from neckopt.study import load_study

    study = load_study(STUDIES / "twin-oscillator.yaml", check_evaluator=False)  # iterations: 10
    # two iterations of 20 s each from t = 0; runs 7 and 8 of the third in flight since 35 s and 37 s
    times = [
        (1, 1, "ok", 0.0, 10.0),
        (2, 1, "ok", 0.0, 20.0),
        (3, 2, "ok", 20.0, 40.0),
        (7, 3, "running", 35.0, None),
        (8, 3, "running", 37.0, None),
    ]
    line = progress_text(study, {"state": "running"}, 2, times, now=40.0)
    # left: 8 iterations of 20 s after the last one ended at 40 s: 160 s
    assert line == (
        "iteration 3 of 10; about 3 min left at 20 s an iteration (at most; the study may stop "
        "earlier); 2 runs in flight: run 7 (5 s), run 8 (3 s)"
    )
    assert progress_text(study, {"state": "finished"}, 10, times).startswith("finished after 10 iterations")


def test_after_the_end_the_server_lingers_until_a_watching_browser_has_the_report_however_slow_its_page(tmp_path):
    """``run --serve`` stops serving once a browser has had the full report, not after a fixed
    time: a render that takes longer than a reload interval (a busy machine) is waited for, and
    the browser's patience counts from the end of its last answer, not from its request."""
    import time

    from neckopt.report.live import linger

    httpd = server(tmp_path / "later", 0)
    handler = httpd.RequestHandlerClass
    try:
        start = time.monotonic()
        linger(httpd, patience_s=0.3)  # nobody watched: no wait
        assert time.monotonic() - start < 0.2
        handler.pages, handler.asked_at = 1, time.monotonic()  # a request being answered

        def the_slow_render_then_the_report():
            time.sleep(1.0)
            handler.answered_at = time.monotonic()
            handler.final_sent = True

        threading.Thread(target=the_slow_render_then_the_report).start()
        time.sleep(0.05)
        start = time.monotonic()
        linger(httpd, patience_s=0.3)  # the render outlasts the patience: waited for
        assert 0.8 < time.monotonic() - start < 3.0 and handler.final_sent
        # a live page asked for long ago, answered just now (slow to render and send): the
        # browser reloads a refresh interval after the answer, so the wait counts from there
        now = time.monotonic()
        handler.final_sent, handler.asked_at, handler.answered_at = False, now - 5.0, now
        start = time.monotonic()
        linger(httpd, patience_s=0.3)  # then the browser left: it stops after the patience
        assert 0.25 < time.monotonic() - start < 2.0
    finally:
        httpd.server_close()
