"""Evaluator backends, named by dotted path and imported lazily (the core never imports a backend)."""
from __future__ import annotations

import importlib

from .base import Evaluator, RunResult, substitute

#: ``evaluator.type`` -> "module:Class"
BACKENDS = {
    "python": "neckopt.evaluators.python:PythonEvaluator",
}


def _backend(type_: str):
    module, cls = BACKENDS[type_].split(":")
    return getattr(importlib.import_module(module), cls)


def check_settings(study) -> list[tuple[tuple, str]]:
    settings = study.spec.evaluator
    return _backend(settings.type).check(settings, study.base_dir)


def create(study) -> Evaluator:
    settings = study.spec.evaluator
    return _backend(settings.type)(settings, study.base_dir, constants=study.spec.constants)


__all__ = ["Evaluator", "RunResult", "BACKENDS", "create", "check_settings", "substitute"]
