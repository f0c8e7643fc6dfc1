"""The study-file contract (docs/keywords.md) as pydantic v2 models, assembled from the plug-in
registries.

Unknown keys are errors everywhere (``extra="forbid"``) and no number is NaN or infinite.  The
blocks that plug-ins extend — objective terms, extracts, the strategy's options (its own, its
designs' and its optimisers'), the execution backends' options — and every choice of a plug-in
name (``surface: kriging``) come from the registries when the schema is built, and the schema is
built again when a plug-in registers (:func:`study_spec_model`).  Cross-references between
sections (responses named by terms, target columns, placeholders) are checked in
:mod:`neckopt.study.load` so that each problem can point at its own line.
"""

from __future__ import annotations

import copy
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from .. import registry
from ..probabilistic.distributions import FAMILIES, parameter_form
from ..registry import NamesOf, Options as _Strict

NAME = r"^[A-Za-z_][A-Za-z0-9_]*$"
MAX_MAGNITUDE = 1e15  # |bound| of a parameter (beyond, float spacing eats the region)
MIN_RANGE_FRACTION = 1e-6  # of upper - lower: the narrowest initial region
MAX_SECONDS = 1e7  # a timeout (115 days)
MAX_LEVELS = 1_000_000  # values of an integer parameter (each a float of every copy of its levels)


class Distribution(_Strict):
    """How a stochastic variable scatters: a family and its parameters, by mean and standard
    deviation or by the family's own (``neckopt.probabilistic.distributions`` lists the forms).  On
    a design variable the mean is the variable's value and is not given."""

    type: Literal[FAMILIES] = Field(description="the family: " + ", ".join(FAMILIES))
    mean: float | None = Field(None, description="mean (normal, lognormal, uniform, weibull, gumbel)")
    std: float | None = Field(None, gt=0, description="standard deviation")
    mu_log: float | None = Field(None, description="lognormal: mean of log(x - location)")
    sigma_log: float | None = Field(None, gt=0, description="lognormal: standard deviation of log(x - location)")
    location: float | None = Field(None, description="lognormal, weibull: shift (default 0); gumbel: the mode")
    lower: float | None = Field(None, description="uniform, truncated_normal: the smallest value")
    upper: float | None = Field(None, description="uniform, truncated_normal: the largest value")
    mu: float | None = Field(None, description="truncated_normal: mean of the parent normal")
    sigma: float | None = Field(None, gt=0, description="truncated_normal: standard deviation of the parent normal")
    scale: float | None = Field(None, gt=0, description="weibull, gumbel: the scale")
    shape: float | None = Field(None, gt=0, description="weibull: the shape")


#: a noise variable without bounds gets the interval holding all but this much of its probability
#: (a metamodel over design and noise variables is fitted over it: ±3.3 standard deviations of a normal)
NOISE_BOX_OUTSIDE = 1e-3


class Parameter(_Strict):
    """A design variable: continuous (``lower``, ``upper``), ``type: integer`` (integer bounds),
    discrete (``values``: the allowed numbers) or categorical (``choices``: named options, for
    ``direct`` and ``doe`` strategies).  A discrete or categorical parameter's bounds are its
    smallest and largest value (a categorical one's the indices of its choices).

    With a ``distribution`` it scatters around its value; with ``noise: true`` it is a noise
    variable, which no optimiser chooses: it scatters by its distribution alone (its bounds,
    unless given, hold all but 1e-3 of the probability; its start is the mean)."""

    lower: float = Field(description="smallest value the parameter takes")
    upper: float = Field(description="largest value the parameter takes")
    type: Literal["continuous", "integer", "discrete", "categorical"] = Field(
        "continuous", description="continuous, integer, discrete (values) or categorical (choices)"
    )
    values: list[float] | None = Field(None, description="discrete: the allowed values (at least 2)")
    choices: list[str | float] | None = Field(None, description="categorical: the options (at least 2)")
    start: float | str | None = Field(
        None,
        description="start point; defaults to the centre of the bounds (the nearest allowed value, the first choice)",
    )
    range: float | None = Field(None, gt=0, description="initial subregion width; defaults to upper - lower")
    unit: str | None = Field(None, description="unit shown in the report's axis labels, e.g. 1/rad, s")
    distribution: Distribution | None = Field(
        None, description="how the variable scatters (strategy monte_carlo; probabilistic constraints)"
    )
    noise: bool = Field(
        False,
        description="a noise variable: it scatters by its distribution, no optimiser "
        "chooses it; lower and upper default to its distribution's range",
    )

    @model_validator(mode="before")
    @classmethod
    def _bounds_of_a_set(cls, data):
        """``values`` and ``choices`` give the bounds (and the type); they are not given as well.
        A noise variable's distribution gives its bounds and start where they are not given."""
        if not isinstance(data, dict):
            return data
        out = dict(data)
        dist = data.get("distribution")
        if data.get("noise") is True and dist is None:
            raise ValueError("a noise variable needs a 'distribution' (its bounds and start come from it)")
        if data.get("noise") is True and not (isinstance(dist, dict) and dist.get("type") in FAMILIES):
            out.setdefault("lower", 0.0)  # the distribution's own error says what is wrong
            out.setdefault("upper", 1.0)
        if isinstance(dist, dict) and isinstance(dist.get("type"), str) and dist["type"] in FAMILIES:
            try:
                parameter_form(dist, mean_given=not data.get("noise"))
            except ValueError as exc:
                raise ValueError(f"distribution: {exc}") from None
            if data.get("noise") is True and ("lower" not in data or "upper" not in data or "start" not in data):
                from ..probabilistic import box, marginal

                try:
                    d = marginal(dist)
                    lo, hi = box([d], NOISE_BOX_OUTSIDE)
                except Exception as exc:  # OpenTURNS refuses the parameters
                    raise ValueError(f"distribution: {exc}") from None
                out.setdefault("lower", float(lo[0]))
                out.setdefault("upper", float(hi[0]))
                out.setdefault("start", float(d.getMean()[0]))
        for key, kind in (("values", "discrete"), ("choices", "categorical")):
            if data.get(key) is None:
                continue
            if "lower" in data or "upper" in data:
                raise ValueError(f"give '{key}' or 'lower'/'upper', not both: the {key} are the bounds")
            if data.get("type", kind) != kind:
                raise ValueError(f"'{key}' makes a {kind} parameter, not {data['type']!r}")
            items = data[key]
            if not isinstance(items, list) or len(items) < 2 or len(set(map(str, items))) != len(items):
                raise ValueError(f"'{key}' needs at least 2 distinct entries")
            out["type"] = kind
            if kind == "discrete":
                try:
                    nums = sorted(float(v) for v in items)
                except (TypeError, ValueError):
                    raise ValueError("'values' are numbers; named options are 'choices'") from None
                out["values"], out["lower"], out["upper"] = nums, nums[0], nums[-1]
            else:
                out["lower"], out["upper"] = 0.0, float(len(items) - 1)
        return out

    @model_validator(mode="after")
    def _check(self):
        if not self.upper > self.lower:
            raise ValueError(f"upper ({self.upper}) must be greater than lower ({self.lower})")
        if max(abs(self.lower), abs(self.upper)) > MAX_MAGNITUDE:
            raise ValueError(f"bounds beyond ±{MAX_MAGNITUDE:g} leave no room for arithmetic; rescale the parameter")
        if self.upper - self.lower < 1e-12 * max(1.0, abs(self.lower), abs(self.upper)):
            raise ValueError(
                f"upper - lower ({self.upper - self.lower:g}) is too narrow for the bounds' magnitude; "
                "rescale the parameter or make it a constant"
            )
        if self.type == "integer" and (self.lower != int(self.lower) or self.upper != int(self.upper)):
            raise ValueError(f"an integer parameter has integer bounds (got {self.lower:g}, {self.upper:g})")
        if self.type == "integer" and self.upper - self.lower + 1 > MAX_LEVELS:
            n = int(self.upper - self.lower) + 1
            raise ValueError(
                f"an integer parameter from {self.lower:.0f} to {self.upper:.0f} takes {n:,} "
                f"values, and building them would take about {40 * n / 1e9:.3g} GB; at most "
                f"{MAX_LEVELS:,} values: make it continuous (and round it in the evaluator) or "
                "rescale it"
            )
        if (self.values is not None) != (self.type == "discrete") or (self.choices is not None) != (
            self.type == "categorical"
        ):
            raise ValueError(
                f"a {self.type} parameter "
                + (
                    "needs 'values'"
                    if self.type == "discrete"
                    else "needs 'choices'"
                    if self.type == "categorical"
                    else "takes neither 'values' nor 'choices'"
                )
            )
        if self.start is not None:
            if self.type == "categorical":
                if self.start not in self.choices:
                    raise ValueError(f"start ({self.start!r}) must be one of the choices {self.choices}")
            elif isinstance(self.start, str):
                raise ValueError(f"start ({self.start!r}) must be a number")
            elif not self.lower <= self.start <= self.upper:
                raise ValueError(f"start ({self.start}) must lie within [lower, upper] = [{self.lower}, {self.upper}]")
            elif self.type == "discrete" and self.start not in self.values:
                raise ValueError(f"start ({self.start}) must be one of the values {self.values}")
            elif self.type == "integer" and self.start != int(self.start):
                raise ValueError(f"start ({self.start}) of an integer parameter must be an integer")
        if self.noise and self.distribution is None:
            raise ValueError("a noise variable needs a 'distribution'")
        if self.distribution is not None and self.type != "continuous":
            raise ValueError(f"a {self.type} parameter takes no distribution (only continuous ones scatter)")
        if self.range is not None and self.range > self.upper - self.lower:
            raise ValueError(f"range ({self.range}) must not exceed upper - lower ({self.upper - self.lower})")
        if self.range is not None and self.range < MIN_RANGE_FRACTION * (self.upper - self.lower):
            raise ValueError(
                f"range ({self.range:g}) must be at least {MIN_RANGE_FRACTION:g} of upper - lower "
                f"({self.upper - self.lower:g}): a narrower region cannot be fitted"
            )
        return self

    @property
    def levels(self):
        """The allowed numeric values (indices for a categorical parameter), or ``None``."""
        if self.type == "continuous":
            return None
        if self.type == "discrete":
            return list(self.values)
        return [float(v) for v in range(int(self.lower), int(self.upper) + 1)]

    @property
    def start_value(self) -> float:
        """The start point as a number (a categorical parameter: its choice's index)."""
        if self.type == "categorical":
            return float(self.choices.index(self.start)) if self.start is not None else 0.0
        if self.start is not None:
            return float(self.start)
        centre = 0.5 * (self.lower + self.upper)
        levels = self.levels
        return centre if levels is None else min(levels, key=lambda v: (abs(v - centre), v))

    @property
    def scatter(self) -> float:
        """The standard deviation of its distribution (0 without one)."""
        if self.distribution is None:
            return 0.0
        from ..probabilistic import marginal

        return float(
            marginal(
                self.distribution.model_dump(exclude_none=True), mean=None if self.noise else self.start_value
            ).getStandardDeviation()[0]
        )

    @property
    def range_value(self) -> float:
        return self.upper - self.lower if self.range is None else self.range


class PythonEvaluator(_Strict):
    """``module:function(params, **options) -> {"scalars": {...}, "histories": {name: (t, y)}}``."""

    type: Literal["python"]
    function: str = Field(
        pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$",
        description="'package.module:function'; the study file's folder is searched first",
    )
    batch: bool = Field(False, description="the function takes a list of parameter dicts and returns a list")
    options: dict[str, object] = Field(default_factory=dict, description="keyword arguments passed to the function")


class Success(_Strict):
    """How a run of an external solver is judged (all must hold)."""

    preset: Literal["none", "calculix", "lsdyna"] = Field(
        "none",
        description="calculix: forbid '*ERROR'; lsdyna: require 'N o r m a l    t e r m i n a t i o n', "
        "forbid 'E r r o r    t e r m i n a t i o n'",
    )
    exit_codes: list[int] = Field([0], description="exit statuses that count as success")
    files: list[str] = Field(default_factory=list, description="files that must exist (and not be empty) afterwards")
    require: list[str] = Field(default_factory=list, description="texts that must appear in the searched files")
    forbid: list[str] = Field(default_factory=list, description="texts that must not appear")
    search: list[str] = Field(["stdout.txt", "stderr.txt"], description="files searched for require/forbid")


class HeadneckEvaluator(BaseModel):
    """The built-in head-neck simulator; its settings (docs/reference/headneck-simulator.md) are
    validated by the backend (``neckopt.headneck.settings``), which the core does not import."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)
    type: Literal["headneck"]


class Response(_Strict):
    """What is read from each run: a history channel, a scalar, a scalar derived from a history,
    or an expression of other responses (a scalar or a history: the loader works out which)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, allow_inf_nan=False)
    history: str | None = Field(None, description="a history channel of the evaluator, read as it is")
    scalar: str | None = Field(None, description="a scalar of the evaluator")
    from_: str | None = Field(None, alias="from", description="a history response a scalar is taken from (with op)")
    op: Literal["max", "min", "at", "integral", "final"] | None = Field(
        None, description="how 'from' becomes a scalar: its max, min, value at 'at', integral or final value"
    )
    at: float | None = Field(None, description="time in s for op: at")
    t_min: float | None = Field(None, description="op over the history from this time on, s")
    t_max: float | None = Field(
        None, description="op over the history up to this time, s (e.g. NIC max in the first 0.1 s)"
    )
    expression: str | None = Field(
        None,
        description="an expression of other responses, parameters and constants, "
        "e.g. 'max(head_rot) - min(head_rot)' or 'derivative(disp)'",
    )
    unit: str | None = Field(None, description="its unit, shown on the report's axes, e.g. 'mm' or 'deg'")

    @model_validator(mode="after")
    def _check(self):
        given = [k for k in ("history", "scalar", "from_", "expression") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'history', 'scalar', 'from' or 'expression'")
        if self.from_ is not None:
            if self.op is None:
                raise ValueError("'from' needs 'op' (max, min, at, integral, final)")
            if self.op == "at" and self.at is None:
                raise ValueError("op 'at' needs 'at' (time in s)")
            if self.t_min is not None and self.t_max is not None and self.t_max <= self.t_min:
                raise ValueError("'t_max' must be after 't_min'")
        elif self.op is not None or self.at is not None or self.t_min is not None or self.t_max is not None:
            raise ValueError("'op', 'at', 't_min' and 't_max' go only with 'from'")
        return self

    @property
    def kind(self) -> str | None:
        """``"history"`` or ``"scalar"``; ``None`` for an expression, whose kind follows from what it
        reads (the loader works it out: ``Study.response_kinds``)."""
        if self.expression is not None:
            return None
        return "history" if self.history is not None else "scalar"


class Case(_Strict):
    """A load case: the base evaluator with this case's changes (a mapping merged key by key, or a
    whole evaluator with its own ``type``), the base responses and its own, and optionally its own
    execution settings (merged into the base ones).  Its responses are addressed ``case.name``."""

    evaluator: dict[str, object] = Field(
        default_factory=dict, description="changes to the base evaluator, or a whole evaluator with 'type'"
    )
    responses: dict[Annotated[str, Field(pattern=NAME)], Response] = Field(
        default_factory=dict, description="this case's own responses, beside the base ones"
    )
    execution: dict[str, object] = Field(default_factory=dict, description="changes to the base execution")
    description: str | None = Field(None, description="free text shown in the report")


class Target(_Strict):
    """Reference curves: a CSV file with a time column and one column per curve."""

    file: str = Field(description="CSV file, relative to the study file")
    time: str = Field("time", description="the column of the abscissa (time, s)")
    monotonic: bool = Field(
        True,
        description="false: the first column is any abscissa that may go back "
        "(a force-displacement loop), for curve_mapping, frechet and dtw terms",
    )
    noise: float | dict[str, Annotated[float, Field(gt=0)]] | None = Field(
        None,
        description="strategy bayes: the standard deviation of the measurement noise of its curves, in their "
        "units — one for every column, or per column; left out: unknown, marginalised (log-uniform "
        "prior on each curve's noise)",
    )

    @model_validator(mode="after")
    def _positive_noise(self):
        if isinstance(self.noise, float) and not self.noise > 0:
            raise ValueError(f"noise must be greater than 0 (got {self.noise})")
        return self


class Rating(_Strict):
    """A history rated against a target for every run (CORA and ISO/TS 18571)."""

    response: str = Field(description="a history response")
    target: str = Field(description="the curve it is rated against, 'target.column'")
    t_min: float | None = Field(None, description="rate from this time on, s")
    t_max: float | None = Field(None, description="rate up to this time, s")


class Constraint(_Strict):
    """``lower <= response <= upper`` on a scalar response."""

    response: str = Field(description="a scalar response")
    lower: float | None = Field(None, description="the response must be at least this")
    upper: float | None = Field(None, description="the response must be at most this")
    name: str | None = Field(
        None, pattern=NAME, description="name in the report and runs.csv (default from the response)"
    )
    probability: float | None = Field(
        None,
        gt=0,
        lt=0.5,
        description="a probabilistic constraint: the chance that the response is beyond the "
        "bound is at most this (reliability-based design; needs variables with a "
        "distribution)",
    )

    @model_validator(mode="after")
    def _check(self):
        if self.lower is None and self.upper is None:
            raise ValueError("a constraint needs 'lower', 'upper' or both")
        if self.probability is not None and self.lower is not None and self.upper is not None:
            raise ValueError(
                "a probabilistic constraint bounds one side: give 'lower' or 'upper' with 'probability' "
                "(two constraints for both sides)"
            )
        if self.lower is not None and self.upper is not None and not self.upper > self.lower:
            raise ValueError(f"upper ({self.upper}) must be greater than lower ({self.lower})")
        return self


class Tolerance(_Strict):
    """When SRSM has converged: the design change and the objective change between iterations."""

    design: float = Field(0.01, gt=0, description="design change, relative to the design space")
    objective: float = Field(0.01, gt=0, description="objective change, relative to the objective")
    combine: Literal["and", "or"] = Field("and", description="both tolerances must hold (and) or either (or)")
    objective_floor: float = Field(
        1e-6, ge=0, description="absolute floor of the objective-change denominator (MSE tends to 0)"
    )


class Benchmark(_Strict):
    """What is known about a study's answer, for ``neckopt bench`` (and the report)."""

    optimum: float | None = Field(None, description="the known minimum of the objective")
    truth: dict[str, float] = Field(
        default_factory=dict, description="twin studies: the parameter values the target was made with"
    )


class ExecutionBase(_Strict):
    """What every execution backend shares; each backend adds its own keys."""

    backend: str = Field("local", description="where runs execute: a registered backend (local, dask, slurm)")
    jobs: int = Field(1, ge=1, le=4096, description="concurrent runs (local), workers (dask)")
    licences: int | None = Field(
        None, ge=1, le=100_000, description="at most this many runs at once, whatever the backend"
    )
    retries: int = Field(0, ge=0, le=10, description="re-runs of a run before it counts as failed")
    retry_on: list[Literal["failed", "timeout"]] = Field(["failed", "timeout"], description="statuses that are retried")
    timeout: float | None = Field(
        None, gt=0, le=MAX_SECONDS, description="s per run; external commands and Python functions are killed at it"
    )
    fail_fast: Literal["auto"] | Annotated[int, Field(ge=0, le=1_000_000)] = Field(
        "auto",
        description="stop when this many first runs all fail with the same message (auto: the first "
        "iteration's runs, at least 3; 0: never)",
    )
    stall_timeout: float = Field(
        300.0,
        gt=0,
        le=MAX_SECONDS,
        description="s a remote backend may have no live worker (or, with a timeout, "
        "a run may go past it) before its unfinished runs fail",
    )


class Analysis(_Strict):
    """What is computed after the runs: correlation matrices, confidence intervals, the report."""

    correlation: list[Literal["pearson", "spearman"]] = Field(
        ["pearson", "spearman"], description="correlation matrices of parameters and responses"
    )
    confidence: float = Field(0.95, gt=0, lt=1, description="level of the parameters' confidence intervals")
    plot_files: list[Literal["pdf", "svg"]] = Field(
        ["pdf"], description="vector files of every plot of the final report, beside the PNG the report embeds"
    )
    report: bool = Field(
        True,
        description="false: no report.html and plots (the CSV tables are still written); "
        "`neckopt report DIR` writes them later",
    )


# ---------------------------------------------------------------------------- assembly
_built: dict = {"version": None}


def study_spec_model() -> type[BaseModel]:
    """The ``StudySpec`` model of the plug-ins registered now (built on first use, rebuilt after
    a registration)."""
    if _built["version"] != registry.VERSION:
        _built.update(_build(), version=registry.VERSION)
    return _built["StudySpec"]


def __getattr__(name):
    """``spec.StudySpec``, ``spec.Strategy``, ... : the models of the current registries."""
    if name in ("StudySpec", "Strategy", "Execution", "Objective", "CommandEvaluator", "EvaluatorSpec"):
        study_spec_model()
        return _built[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _choice(field):
    """A field's annotation with a :class:`NamesOf` marker made a ``Literal`` of its names."""
    marks = [m for m in field.metadata if isinstance(m, NamesOf)]
    if not marks:
        return field.annotation, copy.copy(field)
    names = marks[0].names()
    new = copy.copy(field)
    new.metadata = [m for m in field.metadata if not isinstance(m, NamesOf)]
    return Literal[names], new


def _merge(into: dict, model, owner: str):
    for key, field in model.model_fields.items():
        if key in into and repr(into[key][2]) != repr(field):
            raise TypeError(
                f"{owner} defines the option {key!r}, which another plug-in defines differently "
                "(share one options model)"
            )
        into[key] = (*_choice(field), field)


def _union(models, tag: str):
    models = tuple(models)
    return Annotated[Union[models], Field(discriminator=tag)] if len(models) > 1 else models[0]


def _command_evaluator(readers):
    """The ``command`` evaluator's model, its ``extract`` entries one per registered reader."""
    extract_spec = _union((r.Options for _, r in readers.items()), "reader")

    class CommandEvaluator(_Strict):
        """An external solver: templates copied into ``runs/<run>/`` with ``<<NAME>>`` /
        ``<<NAME:FORMAT>>`` replaced, ``command`` run there as an argument list (never a shell)."""

        type: Literal["command"]
        files: list[str] = Field(default_factory=list, description="templates (relative to the study file)")
        model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, allow_inf_nan=False)
        copy_: list[str] = Field(default_factory=list, alias="copy", description="files copied unchanged")
        command: list[str] = Field(min_length=1, description="argument list; placeholders allowed")
        pre: list[list[str]] = Field(default_factory=list, description="argument lists run before the command")
        post: list[list[str]] = Field(default_factory=list, description="argument lists run after it")
        env: dict[str, str] = Field(
            default_factory=dict, description="added to the environment (OMP_NUM_THREADS=1 unless set)"
        )
        timeout: float | None = Field(None, gt=0, le=MAX_SECONDS, description="s per run (default execution.timeout)")
        success: Success = Field(Success(), description="how a run is judged a success")
        extract: dict[Annotated[str, Field(pattern=NAME)], extract_spec] = Field(
            min_length=1, description="what is read from each run's files, by name (a reader each)"
        )
        bounds: dict[str, tuple[float, float]] = Field(
            default_factory=dict, description="sanity bounds per extract: a value outside fails the run"
        )
        parameter_cards: bool = Field(True, description="rewrite LS-DYNA *PARAMETER values whose names match")
        allow_outside: bool = Field(
            False,
            description="allow templates outside the study file's folder, and "
            "extract and success files outside the run folder",
        )
        max_output_mb: float = Field(
            100.0,
            gt=0,
            le=1e6,
            description="a step's stdout and stderr are cut to their last this many MB (the run says so)",
        )

    return CommandEvaluator


def _strategy_model(plugins, option_axes):
    """The ``strategy`` block: every strategy's options (``plugins``: the registry) merged into one
    model that refuses a key of another strategy, and the options blocks of ``option_axes``' plug-ins."""
    strategies = dict(plugins.items())
    fields = {
        "type": (
            Literal[plugins.names()],
            Field("srsm", description="the strategy: how points are chosen and when the study ends"),
            None,
        ),
        "iterations": (int, Field(10, ge=1, le=1000, description="at most this many iterations"), None),
        "tolerance": (Tolerance, Field(Tolerance(), description="when the study has converged"), None),
    }
    for name, cls in strategies.items():
        if cls.Options is not None:
            _merge(fields, cls.Options, f"strategy {name!r}")
    for axis in option_axes:
        for _, plugin in axis.items():
            if plugin.options_key and plugin.Options is not None:
                fields.setdefault(plugin.options_key, (plugin.Options, Field(plugin.Options()), None))

    def check_strategy(self):
        cls = strategies[self.type]
        # a key of another strategy, set to other than its default, would be ignored without a
        # word (its default is accepted: a study file written out whole carries every key)
        unused = sorted(
            k
            for k in self.model_fields_set
            if k not in cls.uses
            and getattr(self, k) != type(self).model_fields[k].get_default(call_default_factory=True)
        )
        if unused:
            raise ValueError(
                f"strategy {self.type!r} does not use {', '.join(unused)} (it uses: "
                f"{', '.join(k for k in cls.uses if k != 'type')})"
            )
        cls.validate(self)
        return self

    Strategy = create_model(
        "Strategy",
        __base__=_Strict,
        __doc__="How points are chosen and when the study ends.",
        __validators__={"_check": model_validator(mode="after")(check_strategy)},
        **{k: (a, f) for k, (a, f, _) in fields.items()},
    )
    return Strategy


def _execution_model(executors):
    """The ``execution`` block: the shared keys and every backend's options."""
    fields = {}
    for key, field in ExecutionBase.model_fields.items():
        fields[key] = (Literal[executors.names()] if key == "backend" else field.annotation, copy.copy(field), field)
    for name, cls in executors.items():
        if cls.Options is not None:
            _merge(fields, cls.Options, f"execution backend {name!r}")
    Execution = create_model(
        "Execution", __base__=_Strict, __doc__="Where runs execute.", **{k: (a, f) for k, (a, f, _) in fields.items()}
    )
    return Execution


def _build() -> dict:
    from ..doe import DESIGNS
    from ..evaluators.readers import READERS
    from ..execution.base import EXECUTORS
    from ..objectives import TERMS
    from ..optimize import OPTIMIZERS
    from ..strategy.base import STRATEGIES
    from ..surrogate.base import SURFACES

    CommandEvaluator = _command_evaluator(READERS)
    EvaluatorSpec = Annotated[Union[PythonEvaluator, CommandEvaluator, HeadneckEvaluator], Field(discriminator="type")]
    TermSpec = _union((t.Options for _, t in TERMS.items()), "type")

    class Objective(_Strict):
        """The objective minimised: the weighted sum of its terms."""

        terms: list[TermSpec] = Field(min_length=1, description="the terms, each with a 'type' and a weight")

    class NamedObjective(_Strict):
        """One of several objectives (a multi-objective study: a Pareto front, not one optimum)."""

        name: str = Field(pattern=NAME, description="the objective's name in the report and runs.csv")
        goal: Literal["min", "max"] = Field("min", description="minimised or maximised")
        terms: list[TermSpec] = Field(min_length=1, description="the terms summed into this objective")

    Strategy = _strategy_model(STRATEGIES, (DESIGNS, OPTIMIZERS, SURFACES))
    Execution = _execution_model(EXECUTORS)

    class StudySpec(_Strict):
        """A whole study file."""

        name: str = Field(
            pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
            description="the study's name; its default output folder is results/NAME",
        )
        description: str | None = Field(None, description="free text shown in the report")
        seed: int = Field(0, ge=0, description="every random choice of the study derives from it")
        parameters: dict[Annotated[str, Field(pattern=NAME)], Parameter] = Field(
            min_length=1, description="the design variables, by name"
        )
        constants: dict[Annotated[str, Field(pattern=NAME)], float | int | str | bool] = Field(
            default_factory=dict, description="fixed values, usable like parameters in templates and expressions"
        )
        dependent: dict[Annotated[str, Field(pattern=NAME)], str] = Field(
            default_factory=dict,
            description="variables computed from parameters and constants by expression, "
            "usable like parameters in templates and evaluator settings",
        )
        evaluator: EvaluatorSpec
        responses: dict[Annotated[str, Field(pattern=NAME)], Response] = Field(
            default_factory=dict, description="read from every run (every case's run)"
        )
        cases: dict[Annotated[str, Field(pattern=NAME)], Case] = Field(
            default_factory=dict, description="load cases: each design point is evaluated in every case"
        )
        composites: dict[Annotated[str, Field(pattern=NAME)], str] = Field(
            default_factory=dict,
            description="scalars computed by expression from the responses (of any case), "
            "parameters and constants; on the metamodel from the predicted "
            "responses; usable in objective terms and constraints",
        )
        targets: dict[Annotated[str, Field(pattern=NAME)], Target] = Field(
            default_factory=dict, description="reference curves (CSV), addressed as 'target.column'"
        )
        objective: Objective | None = Field(None, description="the objective minimised: a weighted sum of terms")
        objectives: list[NamedObjective] | None = Field(
            None,
            min_length=2,
            description="several objectives, each minimised or maximised: a Pareto front (strategies moo and direct)",
        )
        constraints: list[Constraint] = Field(default_factory=list, description="bounds on scalar responses")
        ratings: list[Rating] | None = Field(
            None, description="histories rated for every run; default: every (response, target) pair of the objective"
        )
        strategy: Strategy = Field(Strategy(), description="how points are chosen and when the study ends")
        execution: Execution = Field(Execution(), description="where and how runs execute")
        analysis: Analysis = Field(Analysis(), description="what is computed after the runs")
        benchmark: Benchmark | None = Field(
            None, description="what is known about the answer (neckopt bench, the report)"
        )

        @model_validator(mode="after")
        def _one_objective(self):
            if (self.objective is None) == (self.objectives is None):
                raise ValueError("give 'objective' (one) or 'objectives' (several), not both and not neither")
            return self

        @property
        def terms(self) -> list:
            """Every objective term of the study, in order (all objectives' for several)."""
            return list(self.objective.terms) if self.objective else [t for o in self.objectives for t in o.terms]

        @property
        def multi_objective(self) -> bool:
            return self.objectives is not None

    return {
        "StudySpec": StudySpec,
        "Strategy": Strategy,
        "Execution": Execution,
        "Objective": Objective,
        "CommandEvaluator": CommandEvaluator,
        "EvaluatorSpec": EvaluatorSpec,
    }
