"""Exceptions that the CLI turns into clear messages instead of tracebacks."""

from __future__ import annotations


def dotted(path) -> str:
    """A key path as a study file's error messages write it: ``objective.terms[0].target``."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out


class NeckoptError(Exception):
    """Base class of errors caused by the user's input or environment (exit status 2)."""

    exit_code = 2


class StudyError(NeckoptError):
    """One or more problems in a study file, each as ``FILE:LINE: key.path: message``."""

    def __init__(self, problems: list[tuple[str, int | None, str, str]]):
        self.problems = problems
        super().__init__("\n".join(self.format_problem(*p) for p in problems))

    @staticmethod
    def format_problem(file: str, line: int | None, key: str, message: str) -> str:
        where = f"{file}:{line}" if line is not None else f"{file}"
        return f"{where}: {key}: {message}" if key else f"{where}: {message}"


class OutputInUseError(NeckoptError):
    """The output folder is locked by another running study."""


class StudyFailed(NeckoptError):
    """The study ran but could not produce a result (exit status 1)."""

    exit_code = 1
