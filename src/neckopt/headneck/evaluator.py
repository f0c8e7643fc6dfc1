"""``type: headneck`` — the built-in simulator behind the evaluator protocol (docs/architecture.md).

The whole batch goes to :func:`neckopt.headneck.simulate` in one call (vectorised); a diverging
design comes back ``failed`` with its reason and never stops the others.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import ValidationError

from ..evaluators.base import Evaluator, RunResult
from ..fileio import digest
from .settings import HeadneckSettings

_PACKAGE = Path(__file__).parent


@lru_cache(maxsize=1)
def model_digest() -> str:
    """Digest of the simulator's code and data (every file of ``neckopt/headneck/`` but caches):
    runs made by another version of the model are not reused."""
    files = sorted(p for p in _PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    return digest(*files)


def _as_dict(settings) -> dict:
    if hasattr(settings, "model_dump"):
        return settings.model_dump(mode="python", exclude_none=True)
    return dict(settings)


class HeadneckEvaluator(Evaluator):
    vectorised = True

    def __init__(self, settings, base_dir, constants=None, timeout=None):
        super().__init__(settings, base_dir, constants, timeout)
        self.raw = _as_dict(settings)

    @classmethod
    def check(cls, settings, base_dir, names=()):
        """Settings, pulse file and channel names (placeholder names are checked by the study loader)."""
        raw = _as_dict(settings)
        problems = []
        try:
            s = HeadneckSettings.model_validate(raw)
        except ValidationError as exc:
            return [(tuple(e["loc"]), e["msg"]) for e in exc.errors()]
        file = getattr(s.pulse, "file", None)
        if file is not None:
            from . import pulses

            p = pulses.file_path(base_dir, file)
            if not p.is_file():
                problems.append((("pulse", "file"), f"pulse file not found: {p}"))
            else:
                try:
                    pulses.read_csv(p, ("sled_ax",), aliases={"sled_ax": ("t1_ax",)})
                except ValueError as exc:
                    problems.append((("pulse", "file"), str(exc)))
        if s.channels is not None:
            from .channels import channel_names

            known = set(channel_names(s.model))
            for i, c in enumerate(s.channels):
                if c not in known:
                    problems.append((("channels", i), f"unknown channel {c!r}; `neckopt channels headneck` lists them"))
        return problems

    @classmethod
    def inputs(cls, settings, base_dir):
        out = {"the head-neck model (neckopt/headneck)": model_digest()}
        file = _as_dict(settings).get("pulse", {}).get("file")
        if file is not None:
            from .pulses import file_path

            out[f"the pulse file {file}"] = digest(file_path(base_dir, file))
        return out

    def evaluate(self, designs, run_dirs=None):
        from .model import simulate

        return [
            RunResult(r.status, r.message, r.scalars, r.histories, r.wall_time)
            for r in simulate(self.raw, designs, constants=self.constants, base_dir=self.base_dir)
        ]
