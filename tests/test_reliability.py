"""Nothing silently wrong: stale run folders, evaluator exits, two drivers, a store deleted or
replaced while it is written, damaged stores and folders, SIGTERM, a cluster without workers,
check running no code, readable failure reasons, fuzzed study files."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import neckopt
from conftest import QUICK_ASA, STUDIES, logged_points, run_and_kill_after, run_cli, variant
from neckopt.evaluators import RunResult
from neckopt.execution.base import Job, read_result, write_result


def _h3(tmp_path, name="h3-rel", **changes):
    changes = {**QUICK_ASA, "strategy__surface": "linear", "strategy__iterations": 3, **changes}
    return variant(STUDIES / "hartmann3.yaml", tmp_path, name=name, **changes)


def _start(study, out, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(log, n, proc, cap_s=120.0):
    deadline = time.monotonic() + cap_s
    while proc.poll() is None and len(logged_points(log)) < n and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, proc.communicate()


def _reference(tmp_path, name, **changes):
    """The uninterrupted study's summary, in a folder of its own."""
    (tmp_path / "ref").mkdir(exist_ok=True)
    study = _h3(tmp_path / "ref", name=name, **changes)
    neckopt.run_study(study, output=tmp_path / "ref" / "out")
    return json.loads((tmp_path / "ref" / "out" / "summary.json").read_text())


# ---------------------------------------------------------------------------- 1. stale run folders
def test_a_result_file_is_taken_only_for_its_own_study_run_and_point(tmp_path):
    job = Job({"x": 1.0}, tmp_path / "runs" / "1", {"study": "s1", "run": 1, "point": "p"})
    write_result(job, RunResult("ok", "", {"y": 2.0}))
    assert read_result(job).scalars == {"y": 2.0}
    for other in (
        {"study": "s0", "run": 1, "point": "p"},
        {"study": "s1", "run": 1, "point": "q"},
        {"study": "s1", "run": 2, "point": "p"},
    ):
        assert read_result(Job({"x": 1.0}, job.run_dir, other)) is None
    for junk in ("{}", "[]", '{"identity": {"study": "s1", "run": 1, "point": "p"}}', "not json", ""):
        (job.run_dir / "neckopt-result.json").write_text(junk)
        assert read_result(job) is None, junk


@pytest.mark.slow
def test_a_fresh_store_refuses_the_run_folders_of_an_earlier_study(tmp_path):
    """``rm out/neckopt.db*`` then another study into ``out`` reported 96 evaluations while its
    evaluator never ran: it adopted the earlier study's result files."""
    out = tmp_path / "out"
    a = _h3(tmp_path, name="a", execution={"workers": "processes", "jobs": 2}, strategy__iterations=1)
    neckopt.run_study(a, output=out)
    for f in out.glob("neckopt.db*"):
        f.unlink()
    log = tmp_path / "b.log"
    b = _h3(
        tmp_path,
        name="b",
        parameters__x1={"lower": 0.0, "upper": 0.9},
        evaluator__options={"log": str(log)},
        execution={"workers": "processes", "jobs": 2},
        strategy__iterations=1,
    )
    r = run_cli("run", b, "--output", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "run folders in runs/ but no study in neckopt.db: they belong to an earlier study" in r.stderr
    assert not log.exists()
    shutil.rmtree(out / "runs")
    r = run_cli("run", b, "--output", out)
    assert r.returncode == 0, r.stderr
    assert len(set(logged_points(log))) == json.loads((out / "summary.json").read_text())["evaluations"]


# ---------------------------------------------------------------------------- 2. an evaluator that exits
@pytest.mark.slow
@pytest.mark.parametrize(
    "execution",
    [{}, {"workers": "processes", "jobs": 2}, {"backend": "dask", "jobs": 2}],
    ids=["threads", "processes", "dask"],
)
def test_sys_exit_in_a_python_function_is_a_failed_run_on_every_backend(tmp_path, execution):
    """``sys.exit(0)`` ended the study with exit 0 and ``state: interrupted``."""
    study = _h3(tmp_path, evaluator__options={"fault_rate": 0.3, "faults": ["exit"]}, execution=execution)
    r = run_cli("run", study, "--output", tmp_path / "out")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    runs = neckopt.open_results(tmp_path / "out").runs
    failed = runs[runs["status"] == "failed"]
    assert len(failed) > 2 and failed["message"].str.contains(r"the function called sys.exit\(3\)").all()
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["state"] == "finished"


# ---------------------------------------------------------------------------- 4. two drivers
@pytest.mark.slow
def test_a_second_driver_on_a_running_study_is_refused_by_the_store_itself(tmp_path):
    """Deleting ``.neckopt.lock`` and resuming while the first driver ran gave 158 evaluations
    for 96 points; the lock is now on the database file, which nothing else can take."""
    log = tmp_path / "evals.log"
    study = _h3(tmp_path, evaluator__options={"delay": 0.5, "log": str(log)})  # 20 runs: 10 s
    out = tmp_path / "out"
    first = _start(study, out)
    _wait_for(log, 2, first)
    for stray in out.glob(".neckopt.lock"):
        stray.unlink()
    r = run_cli("run", study, "--output", out, "--resume")
    assert first.poll() is None, "the first driver ended before the second tried: the test proves nothing"
    assert r.returncode == 2 and "in use by another neckopt run" in r.stderr, r.stderr
    assert first.wait(timeout=120) == 0
    lines = logged_points(log)
    assert len(lines) == len(set(lines)) == json.loads((out / "summary.json").read_text())["evaluations"]


# ---------------------------------------------------------------------------- 5. the store deleted or replaced
def _spoil_while_running(tmp_path, study, log, spoil, *extra):
    """Run ``study``, call ``spoil(out)`` once it has made 8 runs, return (exit status, stderr)."""
    out = tmp_path / "out"
    proc = _start(study, out, *extra)
    _wait_for(log, 8, proc)
    spoil(out)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err
    return proc.returncode, err


@pytest.mark.slow
def test_a_store_deleted_while_the_study_runs_stops_it_and_keeps_what_was_recorded(tmp_path):
    """Deleting ``neckopt.db`` was noticed only at the end (exit 2 after all runs)."""
    reference = _reference(tmp_path, "h3-del")
    log = tmp_path / "evals.log"  # 0.1 s a run: the deletion after 8 of ~40 runs lands mid-study on a loaded CI
    study = _h3(tmp_path, name="h3-del", evaluator__options={"delay": 0.1, "log": str(log)})
    out = tmp_path / "out"
    code, err = _spoil_while_running(tmp_path, study, log, lambda out: (out / "neckopt.db").unlink())
    assert code == 2 and "neckopt.db was deleted while the study ran" in err and "move it to neckopt.db" in err, err
    saved = sorted(out.glob("neckopt.recovered-*.db"))
    assert len(saved) == 1 and len(logged_points(log)) < reference["evaluations"]
    for f in out.glob("neckopt.db*"):
        f.unlink()
    saved[0].rename(out / "neckopt.db")
    r = run_cli("run", study, "--output", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text()) == reference


def test_a_store_deleted_after_its_last_write_is_noticed_when_it_closes(tmp_path):
    """Deleted after the study's last write, the store was not noticed: ``run`` then failed to
    reopen it with "no neckopt.db here" and what it held was lost."""
    from neckopt.store import Store

    store = Store(tmp_path)
    store.set_meta(study_hash="h")
    (tmp_path / "neckopt.db").unlink()
    store.close()
    assert "neckopt.db was deleted while the study ran" in store.lost
    saved = sorted(tmp_path.glob("neckopt.recovered-*.db"))
    assert len(saved) == 1
    saved[0].rename(tmp_path / "neckopt.db")
    again = Store(tmp_path)
    assert again.get_meta("study_hash") == "h"
    again.close()
    assert again.lost == ""


def test_a_store_overwritten_in_place_within_one_clock_tick_is_noticed_at_the_next_write(tmp_path):
    """Another program's write over the file's start, of the same size and within the tick of the
    store's last write (its modification time restored here to make the tick certain), left the
    file's stamp as it was: a resume wrote on and exited 0 (test below, once in a CI)."""
    from neckopt.store import Store, StoreError

    store = Store(tmp_path)
    store.set_meta(a=1)
    path = tmp_path / "neckopt.db"
    before = os.stat(path)
    with open(path, "r+b") as f:
        f.write(os.urandom(100))
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert os.stat(path).st_size == before.st_size
    with pytest.raises(StoreError, match="neckopt.db was replaced or changed by another program"):
        store.set_meta(b=2)
    store.close()


def test_a_store_overwritten_in_place_during_a_write_is_noticed_at_the_next(tmp_path):
    """Overwritten between the store's commit and its taking the file's stamp, the overwrite was
    in the stamp the store then expected; the file is no SQLite file any more, which it sees."""
    from neckopt.store import Store, StoreError

    store = Store(tmp_path)
    with store._write():
        store.db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES ('a', '1')")
    with open(tmp_path / "neckopt.db", "r+b") as f:
        f.write(os.urandom(100))
    store._stamp = store._own_stamp()  # as if taken just after the overwrite
    with pytest.raises(StoreError, match="neckopt.db was replaced or changed by another program"):
        store.set_meta(b=2)
    store.close()


@pytest.mark.parametrize("spoil", ["deleted", "replaced"])
def test_a_store_deleted_or_replaced_during_a_write_is_noticed_at_the_next(tmp_path, spoil):
    """Deleted while a write was in progress (a loaded machine widens the moment), the store
    took the path's new state as its own: every later write went to the unlinked file, the study
    ran on, and at its end "no neckopt.db here" was all that was said."""
    from neckopt.store import Store, StoreError

    store = Store(tmp_path)
    with store._write():
        store.db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES ('a', '1')")
        (tmp_path / "neckopt.db").unlink()
        if spoil == "replaced":
            (tmp_path / "neckopt.db").write_bytes(b"another program's file")
    with pytest.raises(StoreError, match=f"neckopt.db was {spoil}"):
        store.set_meta(b=2)
    saved = sorted(tmp_path.glob("neckopt.recovered-*.db"))
    assert len(saved) == 1
    store.close()
    (tmp_path / "neckopt.db").unlink(missing_ok=True)
    saved[0].rename(tmp_path / "neckopt.db")
    again = Store(tmp_path, readonly=True)
    assert again.get_meta("a") == 1
    again.close()


@pytest.mark.slow
def test_a_store_overwritten_in_place_during_a_resume_stops_it_with_a_message(tmp_path):
    """Overwriting it during a resume exited 0 and left it malformed."""
    log = tmp_path / "evals.log"
    study = _h3(tmp_path, evaluator__options={"delay": 0.05, "log": str(log)})

    def overwrite(out):  # the same file, other contents
        with open(out / "neckopt.db", "r+b") as f:
            f.write(os.urandom(8192))

    assert run_and_kill_after(study, tmp_path / "out", log, 4)  # a study to resume
    code, err = _spoil_while_running(tmp_path, study, log, overwrite, "--resume")
    assert code == 2 and "neckopt.db was replaced or changed by another program while the study ran" in err


# ---------------------------------------------------------------------------- 9. damaged stores, folders
@pytest.mark.slow
def test_damaged_empty_and_unwritable_stores_and_folders_are_messages(tmp_path):
    study = _h3(tmp_path)
    cases = {}
    (tmp_path / "garbage").mkdir()
    (tmp_path / "garbage" / "neckopt.db").write_bytes(os.urandom(4096))
    cases["garbage"] = ("garbage", [], "is not a neckopt store")
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "neckopt.db").write_bytes(b"")
    cases["empty"] = ("empty", ["--resume"], "is empty (0 bytes): it holds no study")
    (tmp_path / "afile").write_text("not a folder")
    cases["under a file"] = ("afile/out", [], "cannot create the output folder")
    good = tmp_path / "good"
    neckopt.run_study(_h3(tmp_path, strategy__iterations=1), output=good)
    (tmp_path / "cut").mkdir()
    data = (good / "neckopt.db").read_bytes()
    (tmp_path / "cut" / "neckopt.db").write_bytes(data[: len(data) // 3] + os.urandom(2048))
    cases["truncated"] = ("cut", ["--resume"], "neckopt.db")
    for label, (folder, extra, fragment) in cases.items():
        r = run_cli("run", study, "--output", tmp_path / folder, *extra)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (label, r.stderr)
        assert fragment in r.stderr, (label, r.stderr)


@pytest.mark.slow
def test_a_planted_runs_link_is_refused_and_nothing_behind_it_is_touched(tmp_path):
    """One study deleted files through a ``runs`` symlink."""
    victim = tmp_path / "victim"
    (victim / "1").mkdir(parents=True)
    (victim / "1" / "precious.txt").write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    (out / "runs").symlink_to(victim)
    r = run_cli("run", _h3(tmp_path), "--output", out)
    assert r.returncode == 2 and "is a link or a file, not a folder of the output folder" in r.stderr, r.stderr
    assert (victim / "1" / "precious.txt").read_text() == "keep me"


@pytest.mark.slow
def test_a_full_disk_is_a_message_and_what_was_recorded_stays(tmp_path):
    """The output file system refuses writes beyond 200 kB (RLIMIT_FSIZE, as a full disk does)."""
    import resource

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))

    study = variant(STUDIES / "twin-oscillator.yaml", tmp_path, name="full", **QUICK_ASA)
    r = subprocess.run(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=limit,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "neckopt:" in r.stderr and ("full" in r.stderr or "too large" in r.stderr.lower()), r.stderr
    res = neckopt.open_results(tmp_path / "out")
    assert res._store.db.execute("SELECT COUNT(*) FROM runs WHERE status = 'ok'").fetchone()[0] > 0


# ---------------------------------------------------------------------------- 7. SIGTERM
@pytest.mark.slow
def test_sigterm_stops_like_ctrl_c_with_exit_143_and_resume_continues(tmp_path):
    """SIGTERM (scancel, a wall-time limit) left ``state: running`` and no message."""
    reference = _reference(tmp_path, "h3-term", evaluator__options={"delay": 0.05})
    log = tmp_path / "evals.log"
    study = _h3(tmp_path, name="h3-term", evaluator__options={"delay": 0.05, "log": str(log)})
    out = tmp_path / "out"
    proc = _start(study, out)
    _wait_for(log, 8, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "terminated (SIGTERM)" in err and "Traceback" not in err, err
    assert json.loads((out / "summary.json").read_text())["state"] == "interrupted"
    r = run_cli("run", study, "--output", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text()) == reference


# ---------------------------------------------------------------------------- 6. a cluster without workers
def take_every_worker(cluster):
    """Every worker of a LocalCluster gone for good: scaled to none (no nanny brings one back), and
    any still shutting down killed."""
    pids = [n.process.process.pid for n in cluster.workers.values()]
    cluster.scale(0)
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.slow
def test_a_dask_cluster_whose_workers_all_died_for_good_ends_the_study_within_the_stall_timeout(tmp_path):
    """The study waited for ever in ``submit_windowed`` on a cluster with no live workers (its
    nannies had given up).  Here the test owns the cluster, lets the study start, then takes every
    worker away for good (the cluster scaled to none, so no nanny brings one back)."""
    from distributed import LocalCluster

    log = tmp_path / "evals.log"
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        study = _h3(
            tmp_path,
            evaluator__options={"delay": 0.3, "log": str(log)},
            execution={"backend": "dask", "address": cluster.scheduler_address, "stall_timeout": 5},
        )
        proc = _start(study, tmp_path / "out")
        _wait_for(log, 3, proc)
        take_every_worker(cluster)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=120)
        took = time.monotonic() - t0
    assert proc.returncode == 1 and "Traceback" not in err, err
    assert "no live worker for 5 s (execution.stall_timeout)" in err and "--resume --retry-failed" in err
    assert took < 60, took
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["state"] == "failed" and summary["failed"] >= 1


# ---------------------------------------------------------------------------- 13. check runs no code
@pytest.mark.slow
def test_check_does_not_run_the_study_module_and_run_says_it_does(tmp_path):
    marker = tmp_path / "imported"
    (tmp_path / "sideeffect.py").write_text(
        f"open({str(marker)!r}, 'w').write('ran')\nfrom neckopt.examples.analytic import hartmann3\n"
    )
    study = _h3(tmp_path, evaluator={"type": "python", "function": "sideeffect:hartmann3"}, strategy__iterations=1)
    r = run_cli("check", study)
    assert r.returncode == 0 and not marker.exists(), r.stderr
    assert run_cli("run", study, "--output", tmp_path / "out").returncode == 0 and marker.exists()


@pytest.mark.slow
def test_check_trial_runs_the_start_point_once_and_shows_its_responses_or_why_it_failed(tmp_path):
    r = run_cli("check", "--trial", STUDIES / "twin-oscillator.yaml")
    assert r.returncode == 0 and "trial run at the start point (k = 1750, c = 27.5, k3 = 1e+06): ok" in r.stdout
    assert "disp: history of 301 samples" in r.stdout and "objective = " in r.stdout
    r = run_cli("check", "--trial", _h3(tmp_path, evaluator__options={"fail_rate": 1.0}))
    assert r.returncode == 1 and "failed: InjectedFailure: injected failure (fail_rate 1.0)" in r.stderr, r.stderr
    assert Path(r.stderr.rsplit("its files: ", 1)[1].strip()).is_dir()


# ---------------------------------------------------------------------------- 14. readable reasons
@pytest.mark.slow
def test_a_function_that_crashes_its_process_is_a_failed_run_with_a_readable_reason(tmp_path):
    for fault, reason in (
        ("segv", "the evaluation process was killed by signal 11 (SIGSEGV)"),
        ("os_exit", "the evaluation process exited with status 7"),
    ):
        study = _h3(
            tmp_path,
            name=f"crash-{fault}",
            evaluator__options={"fault_rate": 0.4, "faults": [fault]},
            execution={"timeout": 30},
            strategy__iterations=1,
        )
        res = neckopt.run_study(study, output=tmp_path / fault)
        failed = res.runs[res.runs["status"] == "failed"]
        assert len(failed) and (failed["message"] == reason).all(), set(failed["message"])


# ---------------------------------------------------------------------------- 8. fuzzed study files
SNIPPETS = [
    "&a [*a]",
    "!!python/object/apply:os.system ['true']",
    "<<: *nowhere",
    "\x00",
    ".nan",
    "-.inf",
    "[[[[[[[[",
    "{a: {b: {c:",
    "- - - -",
    "\t",
    "!foo bar",
    "!!float abc",
    "? [a, b]\n: c",
    "\xff",
    "1e400",
    "99999999999999999999999",
    "~",
    "''",
    '"\\u0000"',
    "&x 1\nb: *x",
    "*undefined",
]


def _mutate(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    kind = rng.randrange(7)
    i = rng.randrange(len(lines))
    if kind == 0:
        lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)] + rng.choice(SNIPPETS)
    elif kind == 1:
        del lines[i]
    elif kind == 2:
        lines.insert(i, lines[rng.randrange(len(lines))])
    elif kind == 3:
        return text[: rng.randrange(len(text))]
    elif kind == 4:
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == 5:
        chars = list(text)
        for _ in range(rng.randrange(1, 4)):
            chars[rng.randrange(len(chars))] = chr(rng.randrange(0, 256))
        return "".join(chars)
    else:
        lines[i] = " " * rng.randrange(6) + lines[i].lstrip() + " " + rng.choice(SNIPPETS)
    return "\n".join(lines) + "\n"


@pytest.mark.slow
def test_200_mutated_study_files_give_messages_never_tracebacks_or_hangs(tmp_path, capsys):
    from neckopt.cli import main

    sources = [
        STUDIES / "twin-oscillator.yaml",
        STUDIES / "hartmann3.yaml",
        STUDIES / "headneck" / "twin-apf-3.yaml",
        STUDIES / "calculix" / "beam-design.yaml",
        STUDIES / "thesis" / "paper-d-upright.yaml",
    ]
    rng = random.Random(2026)
    outcomes = {0: 0, 2: 0}
    slowest = 0.0
    for k in range(200):
        src = sources[k % len(sources)]
        p = src.parent / f".fuzz-{os.getpid()}-{k}.yaml"  # beside the original: its files resolve
        text = _mutate(src.read_text(), rng)
        p.write_bytes(text.encode("utf-8", errors="surrogateescape") if k % 7 else text.encode("latin-1", "replace"))
        try:
            t0 = time.perf_counter()
            rc = main(["check", str(p)])
            slowest = max(slowest, time.perf_counter() - t0)
        finally:
            p.unlink()
        out = capsys.readouterr()
        assert rc in outcomes and "Traceback" not in out.err, (k, text, out.err)
        outcomes[rc] += 1
    assert outcomes[2] > 100 and slowest < 10, (outcomes, slowest)


def test_a_study_stopped_by_an_unexpected_error_names_it_in_its_log(tmp_path, monkeypatch):
    """neckopt.log ended ``interrupted: interrupted`` whatever stopped the study: an error that
    is neither Ctrl-C nor SIGTERM (a fault in the driver) is named there, and the state stays
    ``interrupted`` (--resume continues it)."""
    import neckopt.api

    def fault(ctx):
        raise RuntimeError("a fault in the driver")

    monkeypatch.setattr(neckopt.api.strategy, "run", fault)
    study = _h3(tmp_path)
    with pytest.raises(RuntimeError, match="a fault in the driver"):
        neckopt.run_study(study, output=tmp_path / "out")
    last = (tmp_path / "out" / "neckopt.log").read_text().splitlines()[-1]
    assert last.endswith("interrupted: stopped by RuntimeError: a fault in the driver"), last
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["state"] == "interrupted"
