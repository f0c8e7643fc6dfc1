"""The run store: one SQLite file per output folder, every write in a transaction.

Tables: ``runs`` (one row per distinct parameter point: status, message, parameters, responses,
objective terms, wall time), ``histories`` (float64 arrays per run and channel), ``members``
(which runs belong to which iteration in which role), ``iterations`` (region, optimum, predicted
and computed objective, changes), ``meta``.  A run is keyed by its exact parameter values, so
``--resume`` replays the seeded strategy and finds every finished run instead of running it
again; rows left ``running`` by a killed study are evaluated again.  CSV views and
``summary.json`` are written to a temporary file and renamed.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import sqlite3
import time
from pathlib import Path

import numpy as np

from .errors import NeckoptError, OutputInUseError

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY, key TEXT UNIQUE NOT NULL, iteration INTEGER NOT NULL, role TEXT NOT NULL,
    status TEXT NOT NULL, message TEXT NOT NULL DEFAULT '', params TEXT NOT NULL,
    raw_scalars TEXT NOT NULL DEFAULT '{}', responses TEXT NOT NULL DEFAULT '{}',
    terms TEXT NOT NULL DEFAULT '{}', ratings TEXT NOT NULL DEFAULT '{}', objective REAL, violation REAL,
    wall_time REAL, attempts INTEGER NOT NULL DEFAULT 0, created REAL, finished REAL);
CREATE TABLE IF NOT EXISTS histories (run INTEGER NOT NULL, name TEXT NOT NULL, t BLOB NOT NULL,
    y BLOB NOT NULL, PRIMARY KEY (run, name));
CREATE TABLE IF NOT EXISTS members (iteration INTEGER NOT NULL, run INTEGER NOT NULL, role TEXT NOT NULL,
    PRIMARY KEY (iteration, run, role));
CREATE TABLE IF NOT EXISTS iterations (k INTEGER PRIMARY KEY, data TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS rounds (round INTEGER NOT NULL, run INTEGER NOT NULL, PRIMARY KEY (round, run));
CREATE TABLE IF NOT EXISTS case_runs (run INTEGER NOT NULL, "case" TEXT NOT NULL, status TEXT NOT NULL,
    message TEXT NOT NULL DEFAULT '', raw_scalars TEXT NOT NULL DEFAULT '{}', wall_time REAL,
    attempts INTEGER NOT NULL DEFAULT 0, finished REAL, PRIMARY KEY (run, "case"));
"""


def _json(obj) -> str:
    return json.dumps(obj, allow_nan=True)


class StoreError(NeckoptError):
    """The store cannot be used: damaged, emptied, deleted or replaced, or its disk refuses writes."""


class Store:
    """One study's SQLite store.  A writing store holds an exclusive lock on the database file
    itself (``flock`` on its inode): a second driver is refused whatever else is deleted, and a
    deleted or replaced file is noticed at the next write (:meth:`_write`), which stops the study
    with what was recorded saved beside it."""

    FILE = "neckopt.db"

    def __init__(self, folder, *, readonly: bool = False):
        self.folder = Path(folder)
        self.path = self.folder / self.FILE
        self._fd = None
        self.lost = ""  # why the file stopped being this store's (then nothing is written)
        self.last_iteration = 0  # the highest iteration written since this store was opened
        if readonly:
            if not self.path.exists():
                raise NeckoptError(f"{self.folder}: no {self.FILE} here; is this a neckopt output folder?")
            self.db = self._connect(f"file:{self.path}?mode=ro", uri=True)
        else:
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise NeckoptError(f"{self.folder}: cannot create the output folder: {exc.strerror or exc}") from None
            if self.path.is_file() and self.path.stat().st_size == 0:
                raise StoreError(
                    f"{self.path} is empty (0 bytes): it holds no study, and may have been truncated. "
                    f"Remove it to start over, or restore it from a copy"
                )
            self._lock()
            self.db = self._connect(str(self.path))
            try:
                self.db.execute("PRAGMA journal_mode=WAL")
                self.db.execute("PRAGMA synchronous=NORMAL")
                with self.db:
                    self.db.executescript(_SCHEMA)
            except sqlite3.DatabaseError as exc:
                self.close()
                raise self._problem(exc) from None
            self._stamp = self._own_stamp()
        self.db.row_factory = sqlite3.Row

    def _connect(self, target, uri=False):
        try:
            db = sqlite3.connect(target, uri=uri)
            db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return db
        except sqlite3.DatabaseError as exc:
            self._unlock()
            raise self._problem(exc) from None

    def _problem(self, exc) -> NeckoptError:
        """A readable error for what SQLite said about this store."""
        text = str(exc)
        if "full" in text:
            return StoreError(
                f"{self.folder}: the disk is full ({text}); what was recorded before is kept: "
                "free some space and continue with --resume"
            )
        if "readonly" in text or "read-only" in text or "unable to open" in text:
            return StoreError(
                f"{self.folder}: cannot write the store ({text}): the output folder is read-only; give another --output"
            )
        return StoreError(
            f"{self.path} is not a neckopt store ({text}); move it away to start over, or give another --output"
        )

    # ------------------------------------------------------------------ lock
    def _lock(self):
        try:
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(
                f"{self.folder}: cannot write the store: {exc.strerror or exc}; the output folder "
                "is read-only or full; give another --output"
            ) from None
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            self._fd = None
            raise OutputInUseError(
                f"{self.folder}: the output folder is in use by another neckopt run (its store is locked); "
                "wait for it to finish or choose another --output"
            ) from None

    def _unlock(self):
        if self._fd is not None:  # after SQLite's connection is closed: closing an fd of the
            os.close(self._fd)  # file drops the process's POSIX locks on it
            self._fd = None

    def close(self):
        """Close the connection; a writing store whose file was deleted or replaced since its last
        write (after the study's last write, say) saves what it holds first, as :meth:`_write`
        does, and keeps the reason in :attr:`lost`."""
        if self._fd is not None and not self.lost and self._changed_by_another():
            self._lost()
        self.db.close()
        self._unlock()

    # ------------------------------------------------------------------ guarded writes
    def _file_stamp(self):
        """Device, inode, size and modification time of the file at :attr:`path` now, and the
        header of the file this store holds open (None: no file there)."""
        try:
            st = os.stat(self.path)
        except OSError:
            return None
        return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, self._header()

    def _own_stamp(self):
        """The same of the file this store holds open (its lock's descriptor), whatever the path
        shows now: taken from the path, a file deleted or replaced during a write would have
        left the path's new state (none, or the other file) as the one to expect."""
        st = os.fstat(self._fd)
        return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, self._header()

    def _changed_by_another(self) -> bool:
        """The file at :attr:`path` is not the one this store wrote last: gone, another file, or
        changed since (its stamp), or no SQLite file any more (its magic string: an overwrite
        that landed between this store's last commit and its stamp is in that stamp)."""
        stamp = self._file_stamp()
        return stamp != self._stamp or not stamp[-1].startswith(b"SQLite format 3\x00")

    def _header(self) -> bytes:
        """SQLite's 100-byte file header as the file this store holds open has it now.  A file
        overwritten in place keeps its inode and often its size, and its modification time
        moves only with the kernel's clock tick (some milliseconds): another program's write
        within the tick of this store's last one left the stamp as it was, and the study wrote on
        into a malformed file.  The header (SQLite's magic string, page size, change counter)
        tells that write apart."""
        return os.pread(self._fd, 100, 0)

    @contextlib.contextmanager
    def _write(self):
        """A write transaction, refused when the database file is not the one this store wrote
        last (deleted, renamed over, or overwritten by another program): then what this
        connection still holds is saved to ``neckopt.recovered-<time>.db`` and the study stops."""
        if self.lost:
            raise StoreError(self.lost)
        if self._changed_by_another():
            raise self._lost()
        try:
            with self.db:
                yield
        except sqlite3.DatabaseError as exc:
            raise self._problem(exc) from None
        self._stamp = self._own_stamp()

    def _lost(self) -> StoreError:
        what = "deleted" if not self.path.exists() else "replaced or changed by another program"
        saved = self.folder / f"neckopt.recovered-{time.strftime('%Y%m%d-%H%M%S')}.db"
        try:
            self.db.execute("VACUUM INTO ?", (str(saved),))
            kept = (
                f"the {self.db.execute('SELECT COUNT(*) FROM runs').fetchone()[0]} runs recorded are saved in "
                f"{saved.name}: move it to {self.FILE} and continue with --resume"
            )
        except sqlite3.DatabaseError as exc:
            kept = f"what was recorded could not be saved ({exc}); runs.csv holds the runs up to the last iteration"
        self.db.close()  # its write-ahead log belonged to the lost file: SQLite removes it now
        self.lost = f"{self.path} was {what} while the study ran; the study stopped without writing to it; {kept}"
        return StoreError(self.lost)

    # ------------------------------------------------------------------ meta
    def get_meta(self, key, default=None):
        row = self.db.execute("SELECT value FROM meta WHERE key=?", (key,)).fetchone()
        return json.loads(row["value"]) if row else default

    def set_meta(self, **items):
        with self._write():
            self.db.executemany(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", [(k, _json(v)) for k, v in items.items()]
            )

    def is_empty(self) -> bool:
        return self.db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 0 and self.get_meta("study_hash") is None

    # ------------------------------------------------------------------ runs
    def find(self, key):
        return self.db.execute("SELECT * FROM runs WHERE key=?", (key,)).fetchone()

    def start_run(self, key, iteration, role, params: dict) -> int:
        """Insert (or reset) a run as ``running``; returns its id."""
        return self.start_runs([(key, iteration, role, params)])[0]

    def start_runs(self, items) -> list[int]:
        """Insert (or reset) the runs ``(key, iteration, role, params)`` of a batch as ``running``,
        in one transaction (one per run cost a round's start 1.5 s at 10 000 runs); their ids."""
        ids, items = [], list(items)
        if not items:
            return ids
        with self._write():
            for key, iteration, role, params in items:
                row = self.find(key)
                if row is None:
                    cur = self.db.execute(
                        "INSERT INTO runs (key, iteration, role, status, params, created) "
                        "VALUES (?, ?, ?, 'running', ?, ?)",
                        (key, iteration, role, _json(params), time.time()),
                    )
                    ids.append(int(cur.lastrowid))
                else:
                    self.db.execute("UPDATE runs SET status='running', message='' WHERE id=?", (row["id"],))
                    ids.append(int(row["id"]))
        return ids

    def finish_run(
        self,
        run_id,
        *,
        status,
        message,
        raw_scalars,
        responses,
        terms,
        objective,
        violation,
        wall_time,
        attempts,
        histories: dict | None,
        ratings=None,
    ):
        with self._write():
            self.db.execute(
                "UPDATE runs SET status=?, message=?, raw_scalars=?, responses=?, terms=?, ratings=?, objective=?,"
                " violation=?, wall_time=?, attempts=?, finished=? WHERE id=?",
                (
                    status,
                    message,
                    _json(raw_scalars),
                    _json(responses),
                    _json(terms),
                    _json(ratings or {}),
                    objective,
                    violation,
                    wall_time,
                    attempts,
                    time.time(),
                    run_id,
                ),
            )
            if histories is None:  # a study with load cases stores them case by case
                return
            self.db.execute("DELETE FROM histories WHERE run=?", (run_id,))
            self.db.executemany(
                "INSERT INTO histories (run, name, t, y) VALUES (?, ?, ?, ?)",
                [
                    (run_id, name, np.asarray(t, "<f8").tobytes(), np.asarray(y, "<f8").tobytes())
                    for name, (t, y) in histories.items()
                ],
            )

    def finish_case(self, run_id, case: str, *, status, message, raw_scalars, histories: dict, wall_time, attempts):
        """One case's result of a run (a study with load cases): its status and raw scalars, its
        histories under ``case.channel`` beside the run's other cases'."""
        with self._write():
            self.db.execute(
                'INSERT OR REPLACE INTO case_runs (run, "case", status, message, raw_scalars, wall_time, attempts,'
                " finished) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (run_id, case, status, message, _json(raw_scalars), wall_time, attempts, time.time()),
            )
            self.db.execute(
                "DELETE FROM histories WHERE run=? AND substr(name, 1, ?) = ?", (run_id, len(case) + 1, f"{case}.")
            )
            self.db.executemany(
                "INSERT INTO histories (run, name, t, y) VALUES (?, ?, ?, ?)",
                [
                    (run_id, f"{case}.{name}", np.asarray(t, "<f8").tobytes(), np.asarray(y, "<f8").tobytes())
                    for name, (t, y) in histories.items()
                ],
            )

    def case_runs(self, run_id) -> dict:
        """``{case: row}`` of the cases a run has results of."""
        return {r["case"]: r for r in self.db.execute("SELECT * FROM case_runs WHERE run=?", (run_id,))}

    def add_member(self, iteration, run_id, role):
        self.add_members([(iteration, run_id, role)])

    def add_members(self, rows):
        """``(iteration, run, role)`` rows in one transaction, in their order (the order the
        strategy met the runs, :meth:`member_runs`)."""
        rows = [(int(k), int(r), role) for k, r, role in rows]
        if not rows:
            return
        self.last_iteration = max(self.last_iteration, *(k for k, _, _ in rows))
        with self._write():
            self.db.executemany("INSERT OR IGNORE INTO members (iteration, run, role) VALUES (?, ?, ?)", rows)

    def add_round(self, round_no: int, run_ids):
        """The runs of one batch handed to the executors together (a round of the study)."""
        with self._write():
            self.db.executemany(
                "INSERT OR IGNORE INTO rounds (round, run) VALUES (?, ?)", [(round_no, int(r)) for r in run_ids]
            )

    def run_rounds(self) -> dict:
        """``{run: the first round it was part of}``."""
        return {r[0]: r[1] for r in self.db.execute("SELECT run, MIN(round) FROM rounds GROUP BY run")}

    def find_id(self, run_id):
        return self.db.execute("SELECT * FROM runs WHERE id=?", (run_id,)).fetchone()

    def runs(self) -> list:
        return self.db.execute("SELECT * FROM runs ORDER BY id").fetchall()

    def members(self, iteration=None) -> list:
        if iteration is None:
            return self.db.execute("SELECT * FROM members ORDER BY iteration, run").fetchall()
        return self.db.execute("SELECT * FROM members WHERE iteration=? ORDER BY run", (iteration,)).fetchall()

    def member_runs(self, before: int) -> list:
        """The run rows of the iterations before ``before`` (and the start run), in the order they
        first joined one: the order the strategy met them, the same in a fresh run, a resume and
        a retry (run ids are not, after a retry)."""
        return self.db.execute(
            "SELECT runs.* FROM runs JOIN (SELECT run, MIN(rowid) AS first FROM members "
            "WHERE iteration < ? OR role = 'start' GROUP BY run) AS m ON runs.id = m.run ORDER BY m.first",
            (before,),
        ).fetchall()

    def histories(self, run_id) -> dict:
        rows = self.db.execute("SELECT name, t, y FROM histories WHERE run=?", (run_id,)).fetchall()
        return {r["name"]: (np.frombuffer(r["t"], "<f8"), np.frombuffer(r["y"], "<f8")) for r in rows}

    # ------------------------------------------------------------------ iterations
    def save_iteration(self, k, data: dict):
        self.last_iteration = max(self.last_iteration, k)
        with self._write():
            self.db.execute("INSERT OR REPLACE INTO iterations (k, data) VALUES (?, ?)", (k, _json(data)))

    def drop_iterations_after(self, k: int):
        """Forget iterations after ``k`` (a resume whose replay stopped earlier than the stored
        study, e.g. with fewer iterations allowed); their runs stay, they were run."""
        with self._write():
            self.db.execute("DELETE FROM iterations WHERE k > ?", (k,))
            self.db.execute("DELETE FROM members WHERE iteration > ?", (k,))

    def iterations(self) -> list[dict]:
        return [json.loads(r["data"]) for r in self.db.execute("SELECT data FROM iterations ORDER BY k")]
