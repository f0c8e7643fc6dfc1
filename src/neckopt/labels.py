"""Units and names as labels matplotlib can draw: its mathtext (between ``$`` signs) checked
at ``check`` and, where it does not parse, drawn as plain text."""

from __future__ import annotations

import threading

#: held by whatever draws with matplotlib or parses its mathtext: neither is thread-safe, and the
#: live view (``run --serve``) draws its page in a server thread while the study draws its report
#: (two threads in matplotlib's mathtext parser at once stopped a study with a ParseException)
MATPLOTLIB_LOCK = threading.RLock()


def mathtext_problem(text: str) -> str | None:
    """Why matplotlib cannot draw ``text`` as a label (its mathtext between ``$`` signs does not
    parse), or ``None``."""
    from matplotlib import cbook, mathtext

    if not cbook.is_math_text(text):
        return None
    try:
        with MATPLOTLIB_LOCK:
            mathtext.MathTextParser("path").parse(text)
    except ValueError as exc:
        said = " ".join(str(exc).split())
        return said.split("Exception: ", 1)[-1][:200] or "it does not parse"
    return None


def drawable(text: str) -> str:
    """``text`` as a label matplotlib can draw: itself, or, when its mathtext does not parse, the
    plain text (every ``$`` escaped)."""
    if not text or "$" not in text or mathtext_problem(text) is None:
        return text
    return text.replace("\\$", "$").replace("$", "\\$")
