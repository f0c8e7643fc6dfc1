"""The study-file contract (DESIGN.md §3) as pydantic v2 models.

Unknown keys are errors everywhere (``extra="forbid"``).  Cross-references between sections
(responses named by terms, target columns, placeholders) are checked in :mod:`neckopt.study.load`
so that each problem can point at its own line.
"""
from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

NAME = r"^[A-Za-z_][A-Za-z0-9_]*$"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Parameter(_Strict):
    """A continuous design variable."""

    lower: float
    upper: float
    start: float | None = Field(None, description="start point; defaults to the centre of the bounds")
    range: float | None = Field(None, gt=0, description="initial subregion width; defaults to upper - lower")
    unit: str | None = Field(None, description="unit shown in the report's axis labels, e.g. 1/rad, s")

    @model_validator(mode="after")
    def _check(self):
        if not self.upper > self.lower:
            raise ValueError(f"upper ({self.upper}) must be greater than lower ({self.lower})")
        if self.start is not None and not self.lower <= self.start <= self.upper:
            raise ValueError(f"start ({self.start}) must lie within [lower, upper] = [{self.lower}, {self.upper}]")
        if self.range is not None and self.range > self.upper - self.lower:
            raise ValueError(f"range ({self.range}) must not exceed upper - lower ({self.upper - self.lower})")
        return self

    @property
    def start_value(self) -> float:
        return 0.5 * (self.lower + self.upper) if self.start is None else self.start

    @property
    def range_value(self) -> float:
        return self.upper - self.lower if self.range is None else self.range


class PythonEvaluator(_Strict):
    """``module:function(params, **options) -> {"scalars": {...}, "histories": {name: (t, y)}}``."""

    type: Literal["python"]
    function: str = Field(pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$",
                          description="'package.module:function'; the study file's folder is searched first")
    batch: bool = Field(False, description="the function takes a list of parameter dicts and returns a list")
    options: dict[str, object] = Field(default_factory=dict, description="keyword arguments passed to the function")


class Success(_Strict):
    """How a run of an external solver is judged (all must hold)."""

    preset: Literal["none", "calculix", "lsdyna"] = Field(
        "none", description="calculix: forbid '*ERROR'; lsdyna: require 'N o r m a l    t e r m i n a t i o n', "
                            "forbid 'E r r o r    t e r m i n a t i o n'")
    exit_codes: list[int] = [0]
    files: list[str] = Field(default_factory=list, description="files that must exist (and not be empty) afterwards")
    require: list[str] = Field(default_factory=list, description="texts that must appear in the searched files")
    forbid: list[str] = Field(default_factory=list, description="texts that must not appear")
    search: list[str] = Field(["stdout.txt", "stderr.txt"], description="files searched for require/forbid")


class _Extract(_Strict):
    file: str
    value: Literal["history", "final", "max", "min", "absmax"] = Field(
        "history", description="the history itself, or a scalar taken from it")


class CSVExtract(_Extract):
    reader: Literal["csv"]
    time: str = "time"
    column: str


class LSOPTHistoryExtract(_Extract):
    reader: Literal["lsopt_history"]


class StdoutFloatExtract(_Strict):
    reader: Literal["stdout_float"]
    file: str = Field("stdout.txt", description="the last number printed in this file")


class NodoutExtract(_Extract):
    reader: Literal["lsdyna_nodout"]
    file: str = "nodout"
    node: int
    component: str = Field(description="a column of nodout, e.g. x_disp, z_vel, y_rot, x_accl")


class RcforcExtract(_Extract):
    reader: Literal["lsdyna_rcforc"]
    file: str = "rcforc"
    id: int
    side: Literal["master", "slave"] = "master"
    component: Literal["x", "y", "z", "mass", "resultant"] = "resultant"


class GlstatExtract(_Extract):
    reader: Literal["lsdyna_glstat"]
    file: str = "glstat"
    quantity: str = Field(description="e.g. 'kinetic energy', 'internal energy', 'total energy'")


class BinoutExtract(_Extract):
    reader: Literal["binout"]
    file: str = "binout*"
    category: str = Field(description="e.g. nodout, rcforc, glstat")
    variable: str = Field(description="e.g. x_displacement, x_force, kinetic_energy")
    id: int | None = None


class CalculixDatExtract(_Extract):
    reader: Literal["calculix_dat"]
    set: str = Field(description="the node or element set of the *NODE PRINT / *EL PRINT block")
    quantity: str = Field("displacements", description="block name: displacements, forces, total force, stresses, ...")
    node: int | None = Field(None, description="node or element id (default: the first row)")
    component: int = Field(1, ge=1, description="1-based column after the id")


class CalculixFrdExtract(_Extract):
    reader: Literal["calculix_frd"]
    block: str = Field("DISP", description="nodal result block name, e.g. DISP, STRESS")
    node: int
    component: int = Field(1, ge=1)


ExtractSpec = Annotated[Union[CSVExtract, LSOPTHistoryExtract, StdoutFloatExtract, NodoutExtract, RcforcExtract,
                              GlstatExtract, BinoutExtract, CalculixDatExtract, CalculixFrdExtract],
                        Field(discriminator="reader")]


class CommandEvaluator(_Strict):
    """An external solver: templates copied into ``runs/<run>/`` with ``<<NAME>>`` /
    ``<<NAME:FORMAT>>`` replaced, ``command`` run there as an argument list (never a shell)."""

    type: Literal["command"]
    files: list[str] = Field(default_factory=list, description="templates (relative to the study file)")
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)
    copy_: list[str] = Field(default_factory=list, alias="copy", description="files copied unchanged")
    command: list[str] = Field(min_length=1, description="argument list; placeholders allowed")
    pre: list[list[str]] = Field(default_factory=list, description="argument lists run before the command")
    post: list[list[str]] = Field(default_factory=list, description="argument lists run after it")
    env: dict[str, str] = Field(default_factory=dict, description="added to the environment (OMP_NUM_THREADS=1 unless set)")
    timeout: float | None = Field(None, gt=0, description="s per run (default execution.timeout)")
    success: Success = Success()
    extract: dict[Annotated[str, Field(pattern=NAME)], ExtractSpec] = Field(min_length=1)
    bounds: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="sanity bounds per extract: a value outside fails the run")
    parameter_cards: bool = Field(True, description="rewrite LS-DYNA *PARAMETER values whose names match")
    allow_outside: bool = Field(False, description="allow templates outside the study file's folder")


class HeadneckEvaluator(BaseModel):
    """The built-in head-neck simulator; its settings (reference/headneck-simulator.md) are
    validated by the backend (``neckopt.headneck.settings``), which the core does not import."""

    model_config = ConfigDict(extra="allow", frozen=True)
    type: Literal["headneck"]


EvaluatorSpec = Annotated[Union[PythonEvaluator, CommandEvaluator, HeadneckEvaluator], Field(discriminator="type")]


class Response(_Strict):
    """What is read from each run: a history channel, a scalar, or a scalar derived from a history."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)
    history: str | None = None
    scalar: str | None = None
    from_: str | None = Field(None, alias="from")
    op: Literal["max", "min", "at", "integral", "final"] | None = None
    at: float | None = Field(None, description="time in s for op: at")
    t_min: float | None = Field(None, description="op over the history from this time on, s")
    t_max: float | None = Field(None, description="op over the history up to this time, s (e.g. NIC max in the first 0.1 s)")

    @model_validator(mode="after")
    def _check(self):
        given = [k for k in ("history", "scalar", "from_") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'history', 'scalar' or 'from'")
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
    def kind(self) -> str:
        return "history" if self.history is not None else "scalar"


class Target(_Strict):
    """Reference curves: a CSV file with a time column and one column per curve."""

    file: str
    time: str = "time"


class CurveMSETerm(_Strict):
    """LS-OPT's MSE: mean over target points of ((model - target)/scale)²."""

    type: Literal["curve_mse"]
    response: str
    target: str = Field(description="'target_name.column'")
    weight: float = Field(1.0, ge=0)
    scale: float | None = Field(None, gt=0, description="defaults to max |target|")
    name: str | None = Field(None, pattern=NAME)


class ResponseTerm(_Strict):
    """A scalar response, minimised (goal: min) or maximised (goal: max)."""

    type: Literal["response"]
    response: str
    goal: Literal["min", "max"] = "min"
    weight: float = Field(1.0, ge=0)
    name: str | None = Field(None, pattern=NAME)


class CORAOptions(_Strict):
    """CORAplus 4.0.5 defaults (rating-and-injury-metrics.md §2.2)."""

    a_0: float = Field(0.05, gt=0)
    b_0: float = Field(0.5, gt=0)
    k: float = Field(2, gt=0)
    d_min: float = Field(0.01, ge=0)
    d_max: float = Field(0.12, gt=0)
    int_min: float = Field(0.8, gt=0, le=1)
    k_v: float = Field(10, gt=0)
    k_g: float = Field(1, gt=0)
    k_p: float = Field(1, gt=0)
    g_v: float = Field(0.5, ge=0)
    g_g: float = Field(0.25, ge=0)
    g_p: float = Field(0.25, ge=0)
    g_1: float = Field(0.5, ge=0)
    g_2: float = Field(0.5, ge=0)
    a_thres: float = Field(0.03, ge=0)
    b_thres: float = Field(0.075, ge=0)
    a_eval: float = Field(0.01, ge=0)
    b_delta_end: float = Field(0.2, ge=0)


class ISO18571Options(_Strict):
    """ISO/TS 18571 parameters (rating-and-injury-metrics.md §3.2)."""

    k_z: Literal[1, 2, 3] = 2
    k_p: Literal[1, 2, 3] = 1
    k_m: Literal[1, 2, 3] = 1
    eps_m: float = Field(0.5, gt=0)
    e_s: float = Field(2.0, gt=0)
    init_min: float = Field(0.8, gt=0, lt=1)
    a_0: float = Field(0.05, gt=0)
    b_0: float = Field(0.5, gt=0)
    rate: float = Field(10_000.0, gt=0, description="resampling rate in Hz (the standard asks for 10 kHz)")


class _RatingTerm(_Strict):
    response: str
    target: str = Field(description="'target_name.column'")
    weight: float = Field(1.0, ge=0)
    name: str | None = Field(None, pattern=NAME)
    t_min: float | None = Field(None, description="start of the interval of evaluation, s")
    t_max: float | None = Field(None, description="end of the interval of evaluation, s")


class CORATerm(_RatingTerm):
    """1 - CORA rating of a history against a target curve (minimised)."""

    type: Literal["cora"]
    interval: Literal["explicit", "auto"] = Field(
        "explicit", description="auto: the reconstructed automatic interval of CORA [L]")
    options: CORAOptions = CORAOptions()


class ISO18571Term(_RatingTerm):
    """1 - ISO/TS 18571 rating of a history against a target curve (minimised)."""

    type: Literal["iso18571"]
    options: ISO18571Options = ISO18571Options()


TermSpec = Annotated[Union[CurveMSETerm, ResponseTerm, CORATerm, ISO18571Term], Field(discriminator="type")]


class Rating(_Strict):
    """A history rated against a target for every run (CORA and ISO/TS 18571)."""

    response: str
    target: str
    t_min: float | None = None
    t_max: float | None = None


class Objective(_Strict):
    terms: list[TermSpec] = Field(min_length=1)


class Constraint(_Strict):
    response: str
    lower: float | None = None
    upper: float | None = None
    name: str | None = Field(None, pattern=NAME)

    @model_validator(mode="after")
    def _check(self):
        if self.lower is None and self.upper is None:
            raise ValueError("a constraint needs 'lower', 'upper' or both")
        if self.lower is not None and self.upper is not None and not self.upper > self.lower:
            raise ValueError(f"upper ({self.upper}) must be greater than lower ({self.lower})")
        return self


class DomainReduction(_Strict):
    """Stander & Craig (2002) pan/zoom/oscillation parameters (LS-OPT defaults as recalled, [R])."""

    gamma_pan: float = Field(1.0, gt=0, le=1)
    gamma_osc: float = Field(0.6, gt=0, le=1)
    eta: float = Field(0.6, gt=0, le=1)
    min_range: float = Field(0.01, gt=0, le=1, description="fraction of each parameter's full width")
    boundary: Literal["shift", "trim"] = "shift"


class Tolerance(_Strict):
    design: float = Field(0.01, gt=0)
    objective: float = Field(0.01, gt=0)
    combine: Literal["and", "or"] = "and"
    objective_floor: float = Field(
        1e-6, ge=0, description="absolute floor of the objective-change denominator (MSE tends to 0)")


class DOptimalOptions(_Strict):
    levels: int = Field(3, ge=2, le=11, description="levels per variable of the candidate grid")
    max_candidates: int = Field(5000, ge=10, description="above this, a space-filling candidate set is used")
    restarts: int = Field(5, ge=1)


class ASAOptions(_Strict):
    """Ingber's ASA options (defaults of asa_usr.c except the limits, which suit metamodels)."""

    limit_acceptances: int = Field(1000, ge=10)
    limit_generated: int = Field(20000, ge=100)
    temperature_ratio_scale: float = Field(1e-5, gt=0, lt=1)
    temperature_anneal_scale: float = Field(100.0, gt=1)
    cost_parameter_scale_ratio: float = Field(1.0, gt=0)
    number_cost_samples: int = Field(5, ge=1)
    acceptance_frequency_modulus: int = Field(100, ge=1)
    delta_x: float = Field(1e-3, gt=0)
    penalty: float = Field(1e3, gt=0)


class LFOPCOptions(_Strict):
    """Snyman's LFOPC options (LS-OPT names; defaults as recalled, [R])."""

    mu: float = Field(1e2, gt=0)
    mumax: float = Field(1e4, gt=0)
    xtol: float = Field(1e-8, gt=0)
    eg: float = Field(1e-5, gt=0)
    delt: float | None = Field(None, gt=0, description="maximum step in normalised units")
    steps: int = Field(10000, ge=10)


class Strategy(_Strict):
    type: Literal["srsm", "single_stage", "sequential", "direct", "doe"] = "srsm"
    iterations: int = Field(10, ge=1, le=1000)
    sampler: Literal["tpe", "cmaes", "random", "qmc"] = Field(
        "tpe", description="direct: the optuna sampler that proposes the points (no metamodel of ours)")
    budget: int | None = Field(None, ge=1, description="direct: number of evaluations")
    batch: int = Field(1, ge=1, description="direct: points asked per round (one batch of runs); "
                                            "for cmaes also the population size when > 1")
    points: Literal["auto"] | Annotated[int, Field(ge=2)] = "auto"
    design: Literal["d_optimal", "lhs", "space_filling", "full_factorial", "koshal", "user"] = "d_optimal"
    points_file: str | None = Field(None, description="CSV of parameter columns, for design: user")
    surface: Literal["linear", "elliptic", "interaction", "quadratic", "kriging", "rbf", "neural"] = "linear"
    optimizer: Literal["hybrid_sa", "asa", "lfopc"] = "hybrid_sa"
    reuse_points: Literal["optimum", "region", "none"] = Field(
        "optimum", description="earlier points kept in an iteration's design: the last optimum, all inside the region, or none")
    max_extra_rounds: int = Field(3, ge=0, description="rounds of extra points drawn when too many runs fail")
    domain_reduction: DomainReduction = DomainReduction()
    tolerance: Tolerance = Tolerance()
    d_optimal: DOptimalOptions = DOptimalOptions()
    asa: ASAOptions = ASAOptions()
    lfopc: LFOPCOptions = LFOPCOptions()

    @model_validator(mode="after")
    def _check(self):
        if self.design == "user" and self.points_file is None:
            raise ValueError("design 'user' needs 'points_file'")
        if self.type == "direct" and self.budget is None:
            raise ValueError("strategy 'direct' needs 'budget' (the number of evaluations)")
        return self


class Benchmark(_Strict):
    """What is known about a study's answer, for ``neckopt bench`` (and the report)."""

    optimum: float | None = Field(None, description="the known minimum of the objective")
    truth: dict[str, float] = Field(default_factory=dict, description="twin studies: the parameter values the target was made with")


class SlurmSettings(_Strict):
    """Slurm job arrays through submitit; ``cluster: local`` runs them without Slurm (tests)."""

    cluster: Literal["auto", "slurm", "local", "debug"] = "auto"
    partition: str | None = None
    time_min: int = Field(60, ge=1, description="wall time per job, minutes")
    mem_gb: float | None = Field(None, gt=0)
    account: str | None = None
    cpus_per_task: int = Field(1, ge=1)
    array_parallelism: int = Field(256, ge=1)
    extra: dict[str, str] = Field(default_factory=dict, description="further #SBATCH options, e.g. {licenses: 'dyna:1'}")


class Execution(_Strict):
    backend: Literal["local", "dask", "slurm"] = "local"
    jobs: int = Field(1, ge=1, le=4096, description="concurrent runs (local), workers (dask)")
    workers: Literal["auto", "threads", "processes"] = Field(
        "auto", description="local backend: threads (external solvers) or processes (Python evaluators)")
    licences: int | None = Field(None, ge=1, description="at most this many runs at once, whatever the backend")
    retries: int = Field(0, ge=0, le=10, description="re-runs of a run before it counts as failed")
    retry_on: list[Literal["failed", "timeout"]] = Field(["failed", "timeout"], description="statuses that are retried")
    timeout: float | None = Field(None, gt=0, description="s per run; killed in worker processes, recorded in threads")
    address: str | None = Field(None, description="dask: a scheduler address; default a LocalCluster on 127.0.0.1")
    slurm: SlurmSettings = SlurmSettings()


class Analysis(_Strict):
    correlation: list[Literal["pearson", "spearman"]] = ["pearson", "spearman"]
    confidence: float = Field(0.95, gt=0, lt=1)
    plot_files: list[Literal["pdf", "svg"]] = Field(
        ["pdf"], description="vector files of every plot of the final report, beside the PNG the report embeds")
    report: bool = Field(True, description="false: no report.html and plots (the CSV tables are still written); "
                                           "`neckopt report DIR` writes them later")


class StudySpec(_Strict):
    """A whole study file."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
    description: str | None = None
    seed: int = Field(0, ge=0)
    parameters: dict[Annotated[str, Field(pattern=NAME)], Parameter] = Field(min_length=1)
    constants: dict[Annotated[str, Field(pattern=NAME)], float | int | str | bool] = Field(default_factory=dict)
    evaluator: EvaluatorSpec
    responses: dict[Annotated[str, Field(pattern=NAME)], Response] = Field(min_length=1)
    targets: dict[Annotated[str, Field(pattern=NAME)], Target] = Field(default_factory=dict)
    objective: Objective
    constraints: list[Constraint] = Field(default_factory=list)
    ratings: list[Rating] | None = Field(
        None, description="histories rated for every run; default: every (response, target) pair of the objective")
    strategy: Strategy = Strategy()
    execution: Execution = Execution()
    analysis: Analysis = Analysis()
    benchmark: Benchmark | None = None
