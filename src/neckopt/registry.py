"""Plug-in registries: one per axis (surfaces, designs, metamodel optimisers, objective terms,
result readers, executors, strategies, evaluators).

A registry maps a name (what a study file writes: ``surface: kriging``) to a plug-in.  The
built-in plug-ins are listed by dotted path and imported on first use, so that reading a study
file does not import scikit-learn, Dask or the head-neck kernel; a plug-in from outside the
package registers itself::

    from neckopt.surrogate import SURFACES, Surface

    @SURFACES.register("mean")
    class MeanSurface(Surface):
        ...

The study schema is assembled from the registries (``neckopt.study.spec.study_spec_model``), so
a registered plug-in is at once a valid study-file value, in ``neckopt schema`` and in the error
messages.  Every change of any registry bumps :data:`VERSION`, which tells the schema to rebuild.
"""

from __future__ import annotations

import importlib
import itertools

from pydantic import BaseModel, ConfigDict

_versions = itertools.count(1)
VERSION = 0  # bumped by every registration (read by the study schema's cache)


class Registry:
    """The plug-ins of one axis, by name, in registration order (built-ins first)."""

    def __init__(self, axis: str, builtins: dict[str, str]):
        self.axis = axis
        self._paths = dict(builtins)  # name -> "module:attribute", imported on first use
        self._plugins: dict[str, object] = {}

    def register(self, name: str, plugin=None):
        """Register ``plugin`` as ``name`` (also usable as a decorator); a name already taken is
        replaced, which lets a test or a site swap a built-in."""
        if plugin is None:
            return lambda p: self.register(name, p)
        global VERSION
        self._plugins[name] = plugin
        self._paths.setdefault(name, None)
        VERSION = next(_versions)
        return plugin

    def unregister(self, name: str):
        global VERSION
        self._plugins.pop(name, None)
        self._paths.pop(name, None)
        VERSION = next(_versions)

    def names(self) -> tuple[str, ...]:
        return tuple(self._paths)

    def __contains__(self, name) -> bool:
        return name in self._paths

    def get(self, name: str):
        """The plug-in ``name``; a ``ValueError`` listing the names for an unknown one."""
        if name not in self._paths:
            raise ValueError(f"unknown {self.axis} {name!r}; choose from {', '.join(self._paths)}")
        if name not in self._plugins:
            module, attr = self._paths[name].split(":")
            self._plugins[name] = getattr(importlib.import_module(module), attr)
        return self._plugins[name]

    def items(self):
        """``(name, plug-in)`` for every plug-in, importing the built-ins not yet imported."""
        return [(n, self.get(n)) for n in self._paths]

    def __repr__(self):
        return f"Registry({self.axis!r}: {', '.join(self._paths)})"


class Options(BaseModel):
    """Base of every study-file block and of every plug-in's options: unknown keys are errors,
    values are frozen, and no number is NaN or infinite (a ``.nan`` bound would silently
    disable a constraint; an ``-.inf`` bound would hand NaN to an evaluator)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class NamesOf:
    """Field metadata of a plug-in name (``surface: Annotated[str, NamesOf(SURFACES)]``): the study
    schema turns the field into a choice of the registry's names at the time it is built, so a
    plug-in registered later is accepted, listed by ``neckopt schema`` and named in errors."""

    def __init__(self, registry: Registry, *extra: str):
        self.registry, self.extra = registry, extra

    def names(self) -> tuple[str, ...]:
        return self.registry.names() + self.extra
