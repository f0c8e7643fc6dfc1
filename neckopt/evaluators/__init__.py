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


def check_settings(study) -> list[tuple[tuple, str]]:
    settings = study.spec.evaluator
    names = set(study.spec.parameters) | set(study.spec.constants) | set(study.spec.dependent)
    return _backend(settings.type).check(settings, study.base_dir, names=names)


def input_digests(study) -> dict[str, str]:
    """``{what: digest}`` of the files and code the study's evaluator reads besides its settings."""
    return _backend(study.spec.evaluator.type).inputs(study.spec.evaluator, study.base_dir)


def create(study) -> Evaluator:
    """The study's evaluator; settings it cannot be made from are a located study error."""
    s = study.spec
    try:
        return _backend(s.evaluator.type)(s.evaluator, study.base_dir, constants=s.constants, timeout=s.execution.timeout)
    except SettingsError as exc:
        from ..errors import StudyError, dotted
        path = ("evaluator",) + tuple(exc.key)
        raise StudyError([(str(study.path), study.line_of(path), dotted(path), str(exc))]) from None


__all__ = ["Evaluator", "RunResult", "BACKENDS", "create", "check_settings", "input_digests"]
