"""Hashes and atomic writes: the one home of how neckopt identifies a point, a file's contents or
a settings block, and how it writes a file so that nobody ever reads it half-written."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path


def point_key(names, x) -> str:
    """Exact identity of a parameter point (the float bits, not a rounded text)."""
    payload = json.dumps([[n, float(v).hex()] for n, v in zip(names, x)])
    return hashlib.sha1(payload.encode()).hexdigest()


def hash_json(obj, digits: int = 16) -> str:
    """SHA-256 (``digits`` hex digits) of ``obj`` as sorted-key JSON (non-JSON values as text)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:digits]


def hash_text(text: str, digits: int = 64) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:digits]


def digest(*paths) -> str:
    """SHA-256 (16 hex digits) of the contents of the files ``paths`` in order; "missing" for a
    file that is not there."""
    h = hashlib.sha256()
    for p in paths:
        try:
            h.update(Path(p).read_bytes())
        except OSError:
            return "missing"
        h.update(b"\0")
    return h.hexdigest()[:16]


def write_atomic(path, text: str, *, sync: bool = True):
    """Write ``text`` to ``path`` through a temporary file beside it and a rename: a reader sees
    the old file or the new one, never half of one.  ``sync`` flushes it to disk first."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            if sync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_json_atomic(path, obj, *, sync: bool = False, **dump_options):
    write_atomic(path, json.dumps(obj, **dump_options), sync=sync)
