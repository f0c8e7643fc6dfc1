"""neckopt: SRSM / D-optimal / response-surface optimisation for calibrating human-body models.

The names of the Python API (:mod:`neckopt.api`, whose ``__all__`` lists the same names:
``tests/test_python_api.py`` checks) are imported on first use so that ``import neckopt`` and
``neckopt --help`` stay fast; docs/architecture.md places them in the data flow.
"""

__version__ = "0.1.0"

_API = {
    "run_study",
    "load_study",
    "open_results",
    "rebuild_report",
    "rate",
    "dry_run",
    "sensitivity",
    "StudyResult",
    "Results",
}


def __getattr__(name):
    if name in _API:
        from . import api

        return getattr(api, name)
    if name == "metrics":
        import importlib

        return importlib.import_module(".metrics", __name__)
    raise AttributeError(f"module 'neckopt' has no attribute {name!r}")


__all__ = sorted(_API | {"metrics", "__version__"})


def __dir__():
    return __all__
