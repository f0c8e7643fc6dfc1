"""Evaluator backends, named by dotted path and imported lazily (the core never imports a backend)."""

from __future__ import annotations

import importlib

from .base import Evaluator, RunResult, SettingsError

#: ``evaluator.type`` -> "module:Class"
BACKENDS = {
    "python": "neckopt.evaluators.python:PythonEvaluator",
    "command": "neckopt.evaluators.command:CommandEvaluator",
    "headneck": "neckopt.headneck.evaluator:HeadneckEvaluator",
}


def _backend(type_: str):
    module, cls = BACKENDS[type_].split(":")
    return getattr(importlib.import_module(module), cls)


def check_settings(study, case=None) -> list[tuple[tuple, str]]:
    """Problems of a case's evaluator settings (default: the study's one case)."""
    case = case or study.cases[0]
    names = set(study.spec.parameters) | set(study.spec.constants) | set(study.spec.dependent)
    return _backend(case.evaluator.type).check(case.evaluator, study.base_dir, names=names)


def input_digests(study) -> dict[str, str]:
    """``{what: digest}`` of the files and code the study's evaluators read besides their settings
    (every case's; a file several cases read counts once)."""
    out = {}
    for case in study.cases:
        digests = _backend(case.evaluator.type).inputs(case.evaluator, study.base_dir)
        out.update({k if out.get(k, v) == v else f"{k} (case {case.name})": v for k, v in digests.items()})
    return out


def create(study, case=None) -> Evaluator:
    """A case's evaluator (default: the study's one case); settings it cannot be made from are a
    located study error."""
    case = case or study.cases[0]
    try:
        return _backend(case.evaluator.type)(
            case.evaluator, study.base_dir, constants=study.spec.constants, timeout=case.execution.timeout
        )
    except SettingsError as exc:
        from ..errors import StudyError, dotted

        path = case.where + tuple(exc.key)
        raise StudyError([(str(study.path), study.line_of(path), dotted(path), str(exc))]) from None


__all__ = ["Evaluator", "RunResult", "BACKENDS", "create", "check_settings", "input_digests"]
