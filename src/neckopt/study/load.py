"""Load a study file: strict YAML, schema validation, cross-references, target data.

Every problem becomes ``FILE:LINE: dotted.key: message`` (a :class:`StudyError`).
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

import pydantic

from ..errors import NeckoptError, StudyError
from ..expressions import Expression, ExpressionError, compiled, expression_order
from ..fileio import digest, hash_json
from ..objectives import TERMS, term_name
from ..placeholders import PLACEHOLDER
from .spec import study_spec_model
from .yamlload import dotted, load_yaml


@dataclass
class Study:
    """A validated study: the spec, where it came from and the target curves it refers to."""

    spec: object            # the StudySpec model (neckopt.study.spec.study_spec_model())
    path: Path
    text: str
    lines: dict = field(repr=False, default_factory=dict)
    targets: dict = field(repr=False, default_factory=dict)   # name -> pandas.DataFrame
    cases: list = field(repr=False, default_factory=list)     # the load cases (one, named "", without 'cases')

    @property
    def responses(self) -> dict:
        """Every case's responses by their study names (``case.response``; plain names for a study
        without cases)."""
        return {c.qualify(n): r for c in self.cases for n, r in c.responses.items()}

    @property
    def multi_case(self) -> bool:
        return bool(self.spec.cases)

    @property
    def base_dir(self) -> Path:
        return self.path.parent

    @property
    def parameter_names(self) -> list[str]:
        return list(self.spec.parameters)

    def term_names(self) -> list[str]:
        names = [term_name(t, i) for i, t in enumerate(self.spec.terms)]
        return names + [o.name for o in self.spec.objectives or []]

    def inputs(self, params: dict) -> dict:
        """What a run's expressions and evaluator see besides its responses: the constants, the
        parameters and the dependent variables computed from them (in their order);
        ``ExpressionError`` naming the dependent variable that cannot be computed."""
        values = {**self.spec.constants, **params}
        if self.spec.dependent:
            deps = {n: compiled(t) for n, t in self.spec.dependent.items()}
            for n in expression_order(deps):
                try:
                    values[n] = deps[n].evaluate(values)
                except ExpressionError as exc:
                    raise ExpressionError(f"dependent variable {n!r}: {exc}") from None
        return values

    def line_of(self, path: tuple) -> int | None:
        """The line of ``path`` (or of its nearest parent) in the study file."""
        return _line_of(self.lines, tuple(path))

    def with_execution(self, **changes) -> "Study":
        """The study with ``execution`` keys replaced (``--jobs``, ``--backend``; ``None`` keeps
        the study's), validated like the study file: a bad value is a ``NeckoptError`` naming the
        option."""
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        from .spec import Execution

        def changed(execution):
            try:
                return Execution.model_validate({**execution.model_dump(), **changes})
            except pydantic.ValidationError as exc:
                raise NeckoptError("; ".join(f"--{'.'.join(map(str, e['loc'])) or 'execution'}: {e['msg']}"
                                             for e in exc.errors())) from None
        out = dataclasses.replace(self, spec=self.spec.model_copy(update={"execution": changed(self.spec.execution)}))
        out.cases = [dataclasses.replace(c, execution=changed(c.execution)) for c in self.cases]
        return out

    def with_spec(self, **updates) -> "Study":
        """The study with top-level keys of its spec replaced (bench's variants: another seed,
        strategy, responses or objective; the evaluators stay as they are)."""
        spec = self.spec.model_copy(update=updates)
        out = dataclasses.replace(self, spec=spec)
        out.cases = [dataclasses.replace(c, responses={**spec.responses,
                                                       **(spec.cases[c.name].responses if c.name else {})})
                     for c in self.cases]
        return out

    def target_curve(self, ref: str):
        """``'name.column'`` -> (t, y) arrays of the reference curve (NaN rows dropped)."""
        tname, col = ref.split(".", 1)
        df = self.targets[tname]
        tcol = self.spec.targets[tname].time
        sub = df[[tcol, col]].dropna()
        return sub[tcol].to_numpy(float), sub[col].to_numpy(float)

    def evaluation_hash(self) -> str:
        """Hash of what determines a run's result (parameters, constants, evaluator, responses)."""
        s = self.spec
        payload = {
            "parameters": sorted(s.parameters),
            "constants": s.constants,
            "evaluator": s.evaluator.model_dump(mode="json"),
            "responses": {k: v.model_dump(mode="json", by_alias=True) for k, v in s.responses.items()},
        }
        return hash_json(payload)

    def fingerprint(self) -> dict[str, str]:
        """``{section: hash}`` of everything a resumed study must share with the stored one: what
        decides a run's result and what decides which points the strategy evaluates and how it
        judges them.  Free to change on resume: ``name``, ``description``, ``strategy.iterations``,
        ``strategy.budget``, ``strategy.tolerance`` (the replay is the same up to the stop),
        ``execution``, ``analysis``, ``benchmark``.  The evaluator's input files and code are added
        by the backend (``evaluators.input_digests``)."""
        s = self.spec
        def dump(model):     # keys left at their defaults are left out: a new optional key changes no hash
            return model.model_dump(mode="json", by_alias=True, exclude_defaults=True)
        strategy = {k: v for k, v in dump(s.strategy).items() if k not in _FREE_STRATEGY_KEYS}
        if s.strategy.points_file is not None:
            strategy["points_file"] = digest(self.base_dir / s.strategy.points_file)
        targets = {n: {**dump(t), "file": digest(self.base_dir / t.file)} for n, t in s.targets.items()}
        sections = {
            "the seed": s.seed,
            "the parameters (names, bounds, starts, types)": {k: dump(v) for k, v in s.parameters.items()},
            "the constants": s.constants,
            "the evaluator settings": dump(s.evaluator) if not self.multi_case else
            {c.name: dump(c.evaluator) for c in self.cases},
            "the responses": {k: dump(v) for k, v in self.responses.items()},
            "the targets (settings or file contents)": targets,
            "the objective": dump(s.objective) if s.objective else [dump(o) for o in s.objectives],
            "the constraints": [dump(c) for c in s.constraints],
            "the ratings": None if s.ratings is None else [dump(r) for r in s.ratings],
            "the strategy (other than iterations, budget, tolerance)": strategy,
        }
        if self.multi_case:
            sections["the cases"] = list(s.cases)
        if s.dependent:
            sections["the dependent variables"] = s.dependent
        if s.composites:
            sections["the composites"] = s.composites
        return {k: hash_json(v) for k, v in sections.items()}


_FREE_STRATEGY_KEYS = ("iterations", "budget", "tolerance")



#: the name a study given as a mapping has in error messages and in ``study.path``
MAPPING_NAME = "<study mapping>"


def load_study(source, *, check_evaluator: bool = True, base_dir=None) -> Study:
    """Read and validate a study: a file's path, a mapping with the file's keys (as a notebook
    builds it; relative file names resolve against ``base_dir``, default the working folder), or
    a :class:`Study` (returned as it is).  ``check_evaluator`` also asks the backend to check its
    settings (for ``python``: import the function)."""
    if isinstance(source, Study):
        return source
    if isinstance(source, dict):
        import yaml
        try:
            text = yaml.safe_dump(source, sort_keys=False, allow_unicode=True)
        except yaml.YAMLError as exc:
            raise StudyError([(MAPPING_NAME, None, "", f"not a plain mapping of YAML values: {exc}")]) from None
        path = Path(base_dir if base_dir is not None else Path.cwd()).resolve() / MAPPING_NAME
        try:
            return _from_text(text, MAPPING_NAME, path, check_evaluator)
        except StudyError as exc:          # the lines are those of a dump the user never saw
            raise StudyError([(f, None, key, msg) for f, _, key, msg in exc.problems]) from None
    path = Path(source)
    fname = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise StudyError([(fname, None, "", "no such study file")]) from None
    except OSError as exc:
        raise StudyError([(fname, None, "", f"cannot read the study file: {exc.strerror or exc}")]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise StudyError([(fname, line, "", f"not UTF-8 text: byte 0x{raw[exc.start]:02x} cannot be read; "
                                            "save the file as UTF-8")]) from None
    return _from_text(text, fname, path.resolve(), check_evaluator)


def _from_text(text: str, fname: str, path: Path, check_evaluator: bool) -> Study:
    data, lines = load_yaml(text, fname)
    if not isinstance(data, dict):
        raise StudyError([(fname, 1, "", "a study file is a mapping of keys (name, parameters, evaluator, ...)")])
    infinite = [(fname, _line_of(lines, p), dotted(p), f"{v!r} is not a finite number; every number in a study "
                 "file is finite") for p, v in _leaves(data, (), float) if not math.isfinite(v)]
    if infinite:
        raise StudyError(infinite)
    try:
        spec = study_spec_model().model_validate(data)
    except pydantic.ValidationError as exc:
        errors = exc.errors()
        problems = [_problem(fname, lines, data, err) for err in errors]
        problems += _beyond_the_schema(data, errors, text, fname, path, lines, check_evaluator)
        raise StudyError(sorted(problems, key=lambda p: math.inf if p[1] is None else p[1])) from None
    study = Study(spec=spec, path=path, text=text, lines=lines)
    study.cases = _load_cases(spec, data, fname, lines)
    problems = _cross_check(study, fname, check_evaluator)
    if problems:
        raise StudyError(problems)
    return study


@dataclass
class LoadCase:
    """One load case as the study runs it: its evaluator (the base one with the case's changes),
    its responses (the base ones and its own) and its execution settings."""

    name: str                       # "" for a study without cases
    evaluator: object
    responses: dict
    execution: object
    where: tuple = ("evaluator",)   # the key path of its evaluator settings in the file

    def qualify(self, response: str) -> str:
        return f"{self.name}.{response}" if self.name else response

    def responses_where(self, response):
        """The key path of one of its responses (``None``: of them all) in the file."""
        base = ("responses",) if not self.name else ("cases", self.name, "responses")
        return base if response is None else base + (response,)


def _merged(base: dict, changes: dict) -> dict:
    """``base`` with ``changes`` merged key by key (mappings into mappings)."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _load_cases(spec, data, fname, lines) -> list:
    if not spec.cases:
        return [LoadCase("", spec.evaluator, dict(spec.responses), spec.execution)]
    from .spec import EvaluatorSpec, Execution
    adapter = pydantic.TypeAdapter(EvaluatorSpec)
    base_eval, base_exec = data.get("evaluator", {}), data.get("execution", {})
    cases, problems = [], []
    for name, case in spec.cases.items():
        changes = data["cases"][name].get("evaluator", {}) or {}
        whole = "type" in changes and changes["type"] != base_eval.get("type")
        raw = changes if whole else _merged(base_eval, changes)
        prefix = ("cases", name, "evaluator")
        made = []
        for where, validate, value in ((prefix, adapter.validate_python, raw),
                                       (("cases", name, "execution"), Execution.model_validate,
                                        _merged(base_exec, data["cases"][name].get("execution", {}) or {}))):
            try:
                made.append(validate(value))
            except pydantic.ValidationError as exc:
                for err in exc.errors():
                    loc = tuple(el for el in err["loc"] if el not in ("python", "command", "headneck"))
                    path = where + loc
                    problems.append((fname, _line_of(lines, path), dotted(path), _message(err, list(path))))
        if len(made) < 2:
            continue
        evaluator, execution = made
        cases.append(LoadCase(name, evaluator, {**spec.responses, **case.responses}, execution,
                              where=prefix if changes else ("evaluator",)))
    if problems:
        raise StudyError(problems)
    return cases


def _beyond_the_schema(data, errors, text, fname, path, lines, check_evaluator) -> list:
    """The problems the later checks (cross-references, files, the evaluator) find in a file that
    fails the schema, so that ``check`` reports them in the same pass: the keys the schema
    rejected are left out (unknown keys dropped, bad values back to their defaults) and the rest
    is checked; nothing is reported under a key that was left out.  Empty when leaving them out
    is not enough or would mislead (a required key missing or bad, a whole block wrong)."""
    import copy
    repaired, dropped = copy.deepcopy(data), []
    for _ in range(3):
        for err in errors:
            keys = _data_path(repaired, err)
            parent = _node(repaired, keys[:-1])
            if err["type"] == "missing" or not keys or not isinstance(parent, dict) or keys[-1] not in parent:
                return []
            if err["type"] != "extra_forbidden" and isinstance(parent[keys[-1]], (dict, list)):
                return []           # a whole block is wrong (e.g. a parameter's bounds): its absence would mislead
            del parent[keys[-1]]
            dropped.append(tuple(keys))
        try:
            spec = study_spec_model().model_validate(repaired)
            break
        except pydantic.ValidationError as exc:
            errors = exc.errors()
    else:
        return []
    study = Study(spec=spec, path=path, text=text, lines=lines)
    try:
        study.cases = _load_cases(spec, repaired, fname, lines)
        more = _cross_check(study, fname, check_evaluator)
    except StudyError as exc:
        more = exc.problems
    return [p for p in more if not any(p[2] == dotted(d) or p[2].startswith(dotted(d) + ".") for d in dropped)]


def _node(data, keys):
    for k in keys:
        data = data[k]
    return data


# ---------------------------------------------------------------- pydantic errors -> lines
def _problem(fname, lines, data, err):
    path = _data_path(data, err)
    line = _line_of(lines, tuple(path))
    return (fname, line, dotted(path), _message(err, path))


def _data_path(data, err) -> list:
    """The keys in the file's data that a pydantic error's location points at."""
    loc = list(err["loc"])
    path, node = [], data
    for i, el in enumerate(loc):
        if isinstance(node, dict) and i + 1 < len(loc) and el in (node.get("type"), node.get("reader")):
            continue          # the tag of a union (the evaluator type 'command' is a key there too)
        if isinstance(node, dict) and el in node:
            path.append(el)
            node = node[el]
        elif isinstance(node, list) and isinstance(el, int) and el < len(node):
            path.append(el)
            node = node[el]
        elif i == len(loc) - 1 and err["type"] in ("missing", "extra_forbidden"):
            path.append(el)
        # otherwise a union tag (e.g. 'python', 'int') that is not a key: skip it
    if err["type"] == "union_tag_invalid" and isinstance(node, dict):
        path += [k for k in ("type", "reader") if k in node][:1]
    return path


def _line_of(lines, path):
    while path not in lines and path:
        path = path[:-1]
    return lines.get(path)


def _message(err, path):
    t, msg = err["type"], err["msg"]
    if t == "missing":
        return "required key is missing"
    if t == "extra_forbidden":
        allowed = _allowed_keys(path[:-1])
        return "unknown key" + (f"; allowed here: {', '.join(allowed)}" if allowed else "")
    if t == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return f"unknown type {ctx.get('tag')!r}; allowed: {ctx.get('expected_tags')}"
    if t == "union_tag_not_found":
        return "needs a 'type' key"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if t in ("float_parsing", "float_type", "int_parsing", "int_type", "string_type", "bool_type", "dict_type",
             "list_type"):
        msg += f" (got {err.get('input')!r})"
    return msg


def _allowed_keys(path) -> list[str]:
    """Walk the spec models along a data path and list the keys allowed there."""
    ann: object = study_spec_model()
    for el in path:
        ann = _descend(ann, el)
        if ann is None:
            return []
    models = [m for m in _members(ann) if isinstance(m, type) and issubclass(m, pydantic.BaseModel)]
    keys: list[str] = []
    for m in models:
        for name, f in m.model_fields.items():
            k = f.alias or name
            if k not in keys:
                keys.append(k)
    return keys


def _members(ann):
    origin = typing.get_origin(ann)
    if origin is typing.Annotated:
        return _members(typing.get_args(ann)[0])
    if origin in (typing.Union, types.UnionType):
        out = []
        for a in typing.get_args(ann):
            out += _members(a)
        return out
    return [ann]


def _descend(ann, el):
    for m in _members(ann):
        if isinstance(m, type) and issubclass(m, pydantic.BaseModel):
            for name, f in m.model_fields.items():
                if el in (name, f.alias):
                    return f.annotation
        origin = typing.get_origin(m)
        if origin is dict and isinstance(el, str):
            return typing.get_args(m)[1]
        if origin is list and isinstance(el, int):
            return typing.get_args(m)[0]
    return None


# ---------------------------------------------------------------- cross-references
def _cross_check(study: Study, fname: str, check_evaluator: bool = True) -> list:
    s, lines = study.spec, study.lines
    problems: list = []

    def add(path, message):
        problems.append((fname, _line_of(lines, tuple(path)), dotted(path), message))

    _names_unique(study, add)

    # dependent variables: expressions of parameters, constants and each other (no cycle)
    inputs = set(s.parameters) | set(s.constants) | set(s.dependent)
    deps = _expressions(s.dependent, inputs, ("dependent",), add)
    try:
        expression_order(deps)
    except ValueError as exc:
        add(("dependent",), str(exc))

    # per case: placeholders in its evaluator settings, responses by expression (they read the
    # case's other responses and the inputs; their kind follows), 'from' of a history
    if not study.responses:
        add(("responses",), "the study reads no response: give 'responses' (or each case its own)")
    kinds: dict = {}
    for case in study.cases:
        raw_eval = case.evaluator.model_dump(mode="python")
        for path, value in _leaves(raw_eval, case.where, str):
            if "{" in value or "}" in value:
                m = PLACEHOLDER.match(value)
                if not m:
                    add(path, f"bad placeholder {value!r}: a placeholder is the whole value, written \"{{NAME}}\"")
                elif m.group(1) not in inputs:
                    add(path, f"placeholder {value!r} names no parameter or constant; "
                              f"known: {', '.join(sorted(inputs))}")
        where = case.responses_where
        derived = _expressions({n: r.expression for n, r in case.responses.items() if r.expression is not None},
                               set(case.responses) | inputs, where(None), add, key="expression")
        local = {n: r.kind for n, r in case.responses.items()}
        try:
            for n in expression_order(derived):
                try:
                    local[n] = derived[n].kind(local)
                    case.responses[n]._kind = local[n]
                except ExpressionError as exc:
                    add(where(n) + ("expression",), str(exc))
        except ValueError as exc:
            add(where(None), str(exc))
        for rname, r in case.responses.items():
            if r.from_ is not None and local.get(r.from_) != "history":
                hist = [k for k, v in local.items() if v == "history"]
                add(where(rname) + ("from",),
                    f"'from' must name a history response; histories: {', '.join(hist) or 'none'}")
        kinds.update({case.qualify(n): k for n, k in local.items()})
    # composites: scalars of the responses (of any case), the inputs and each other
    comps = _expressions(s.composites, set(kinds) | inputs | set(s.composites), ("composites",), add)
    try:
        for n in expression_order(comps):
            if comps[n].kind(kinds) != "scalar":
                add(("composites", n), f"a composite is a scalar; {s.composites[n]!r} gives a history")
    except (ValueError, ExpressionError) as exc:
        add(("composites",), str(exc))
    kinds.update({n: "scalar" for n in s.composites})

    # targets: file exists, time column, numeric
    import pandas as pd
    for tname, t in s.targets.items():
        tpath = study.base_dir / t.file
        try:
            df = pd.read_csv(tpath)
        except FileNotFoundError:
            add(("targets", tname, "file"), f"target file not found: {t.file} (relative to the study file's folder)")
            continue
        except Exception as exc:  # malformed CSV
            add(("targets", tname, "file"), f"cannot read target CSV {t.file}: {exc}")
            continue
        if t.time not in df.columns:
            add(("targets", tname, "time"),
                f"time column {t.time!r} not in {t.file}; columns: {', '.join(map(str, df.columns))}")
            continue
        bad = [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])]
        if bad:
            add(("targets", tname, "file"), f"non-numeric columns in {t.file}: {', '.join(map(str, bad))}")
            continue
        tt = df[t.time].to_numpy(float)
        if len(tt) < 2 or (t.monotonic and not (tt[1:] > tt[:-1]).all()):
            add(("targets", tname, "time"),
                f"time column {t.time!r} of {t.file} must be strictly increasing with at least 2 rows")
            continue
        for col in (t.noise if isinstance(t.noise, dict) else {}):
            if col not in df.columns or col == t.time:
                add(("targets", tname, "noise", col), f"column {col!r} not in {t.file}; columns: "
                    f"{', '.join(str(c) for c in df.columns if c != t.time)}")
        study.targets[tname] = df

    # objective terms: the response exists and is of the kind the term reads; its target exists
    names_seen: dict = {}
    for i, term in enumerate(s.terms):
        base = _term_path(s, i)
        kind = kinds.get(term.response)
        needs = TERMS.get(term.type).needs
        if kind is None:
            add(base + ("response",), f"unknown response {term.response!r}; responses: {', '.join(kinds)}")
        elif kind != needs:
            add(base + ("response",), f"a {term.type!r} term needs a {needs} response; {term.response!r} is a {kind}")
        if getattr(term, "target", None) is not None:
            _check_target(study, term.target, base + ("target",), add)
            tname = term.target.split(".", 1)[0]
            if tname in s.targets and not s.targets[tname].monotonic:
                if term.type not in ("curve_mapping", "frechet", "dtw"):
                    add(base + ("target",), f"target {tname!r} is a loop (monotonic: false): only curve_mapping, "
                                            f"frechet and dtw terms compare such curves, not {term.type}")
                elif s.strategy.type not in ("direct",):
                    add(base + ("target",), f"target {tname!r} is a loop (monotonic: false): surfaces cannot be "
                                            "fitted along it; use strategy direct")
        n = term_name(term, i)
        if n in names_seen:
            add(base, f"two objective terms are called {n!r}; give them distinct 'name's")
        names_seen[n] = i
    for k, o in enumerate(s.objectives or []):
        if o.name in names_seen or o.name in kinds or o.name in inputs:
            add(("objectives", k, "name"), f"the objective {o.name!r} has the name of a term, response or parameter")
        names_seen[o.name] = k

    for i, rt in enumerate(s.ratings or []):
        if kinds.get(rt.response) != "history":
            add(("ratings", i, "response"), f"ratings need a history response; histories: "
                f"{', '.join(k for k, v in kinds.items() if v == 'history') or 'none'}")
        _check_target(study, rt.target, ("ratings", i, "target"), add)

    for i, c in enumerate(s.constraints):
        kind = kinds.get(c.response)
        if kind is None:
            add(("constraints", i, "response"), f"unknown response {c.response!r}; responses: {', '.join(kinds)}")
        elif kind != "scalar":
            add(("constraints", i, "response"), f"constraints apply to scalar responses; {c.response!r} is a history")

    from ..strategy.base import STRATEGIES
    strategy = STRATEGIES.get(s.strategy.type)
    for path, message in strategy.check(s):
        add(tuple(path), message)
    _expressions_read_numbers(study, add)
    _history_composites_on_metamodels(study, strategy, add)
    _distributions_meet_bounds(study, add)
    _units_can_be_drawn(study, add)
    probabilistic = [i for i, c in enumerate(s.constraints) if c.probability is not None]
    spread = [i for i, t in enumerate(s.terms) if getattr(t, "statistic", "value") == "std"]
    if spread and not strategy.reliability_based:
        for i in spread:
            add(("objective", "terms", i, "statistic"), f"strategy {s.strategy.type!r} cannot minimise a standard "
                "deviation; use srsm, single_stage or sequential (robust design on the metamodels)")
    if spread and not any(p.distribution is not None for p in s.parameters.values()):
        for i in spread:
            add(("objective", "terms", i, "statistic"), "a standard deviation needs variables with a 'distribution'")
    if not strategy.stochastic and not ((probabilistic or spread) and strategy.reliability_based):
        for n, p in s.parameters.items():
            if p.noise or p.distribution is not None:
                add(("parameters", n, "noise" if p.noise else "distribution"),
                    f"strategy {s.strategy.type!r} does not use distributions here: "
                    + ("a noise variable" if p.noise else "a distribution") + " needs strategy monte_carlo, or a "
                    "constraint with 'probability' or a term with 'statistic: std' and strategy srsm, single_stage "
                    "or sequential (reliability-based or robust design)")
        for i in probabilistic:
            add(("constraints", i, "probability"),
                f"strategy {s.strategy.type!r} cannot keep a probabilistic constraint"
                + ("" if strategy.reliability_based else "; use srsm, single_stage or sequential (reliability-based "
                   "design on the metamodels) or monte_carlo (the probability checked)"))
    if probabilistic and not any(p.distribution is not None for p in s.parameters.values()):
        for i in probabilistic:
            add(("constraints", i, "probability"), "a probabilistic constraint needs variables with a 'distribution'")

    if s.strategy.points_file is not None and not (study.base_dir / s.strategy.points_file).is_file():
        add(("strategy", "points_file"), f"points file not found: {s.strategy.points_file}")

    if s.strategy.type == "direct" and s.strategy.sampler == "cmaes":
        import importlib.util
        if importlib.util.find_spec("cmaes") is None:
            add(("strategy", "sampler"), "the cmaes sampler needs the cmaes package: pip install 'neckopt[bench]'")

    for name in (s.benchmark.truth if s.benchmark else {}):
        if name not in s.parameters:
            add(("benchmark", "truth", name), f"unknown parameter {name!r}; parameters: {', '.join(s.parameters)}")

    if check_evaluator:
        problems += _check_evaluator(study, fname)
        from ..evaluators.command import unread_parameters
        for path, message in unread_parameters(study):
            add(path, message)
    return problems


def _term_path(spec, i: int) -> tuple:
    """The key path of the ``i``-th term of :attr:`StudySpec.terms` in the file."""
    if spec.objective is not None:
        return ("objective", "terms", i)
    for k, o in enumerate(spec.objectives):
        if i < len(o.terms):
            return ("objectives", k, "terms", i)
        i -= len(o.terms)
    raise IndexError(i)


def _expressions(texts: dict, known: set, where: tuple, add, key=None) -> dict:
    """``{name: Expression}`` of the texts that parse and name only ``known`` names (the rest are
    problems at their lines)."""
    out = {}
    for name, text in texts.items():
        try:
            out[name] = Expression(text, known - {name})
        except ExpressionError as exc:
            add(where + (name,) + ((key,) if key else ()), str(exc))
    return out


#: the columns of runs.csv besides the study's own names
RUN_COLUMNS = ("run", "iteration", "role", "round", "status", "objective", "violation", "wall_time",
               "attempts", "message")


def _names_unique(study, add):
    """One name, one thing: parameters, constants, dependent variables, responses (a case's own
    beside the base ones), composites and objective terms share the names of expressions and of
    runs.csv's columns (a response named like a parameter took its column and its place in the
    expressions)."""
    s = study.spec
    places = [(n, ("parameters", n), "parameter") for n in s.parameters]
    places += [(n, ("constants", n), "constant") for n in s.constants]
    places += [(n, ("dependent", n), "dependent variable") for n in s.dependent]
    places += [(n, ("responses", n), "response") for n in s.responses]
    places += [(n, ("cases", c, "responses", n), "response")
               for c, case in s.cases.items() for n in case.responses]
    places += [(n, ("composites", n), "composite") for n in s.composites]
    places += [(t.name, _term_path(s, i) + ("name",), "objective term")
               for i, t in enumerate(s.terms) if t.name]
    first: dict = {}
    for name, path, kind in places:
        if name in RUN_COLUMNS and kind not in ("constant", "dependent variable"):
            add(path, f"{name!r} is a column of runs.csv already ({', '.join(RUN_COLUMNS)}); give the {kind} "
                      "another name")
        if name not in first:
            first[name] = (path, kind)
            continue
        path0, kind0 = first[name]
        if kind == kind0 == "response":          # a case's response beside (or instead of) a base one
            continue
        line0 = _line_of(study.lines, path0)
        add(path, f"{name!r} is both {_a(kind)} and {_a(kind0)} ({dotted(path0)}"
                  + (f", line {line0}" if line0 is not None else "") + "): parameters, constants, dependent "
                  "variables, responses, composites and objective terms share one set of names")


def _a(noun: str) -> str:
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def _expression_sites(study):
    """``(key path, Expression)`` of every expression of the study that can be read (the others
    are problems already)."""
    s = study.spec
    texts = [(("dependent", n), t) for n, t in s.dependent.items()]
    texts += [(("responses", n, "expression"), r.expression) for n, r in s.responses.items() if r.expression]
    texts += [(("cases", c, "responses", n, "expression"), r.expression) for c, case in s.cases.items()
              for n, r in case.responses.items() if r.expression]
    texts += [(("composites", n), t) for n, t in s.composites.items()]
    for path, text in texts:
        try:
            yield path, compiled(text)
        except ExpressionError:
            continue


def _expressions_read_numbers(study, add):
    """An expression computes with numbers: one that reads a text constant or a categorical
    parameter (whose values are names) would fail at every run."""
    s = study.spec
    text = {n: f"the constant {n!r} is text ({v!r})" for n, v in s.constants.items() if isinstance(v, str)}
    text.update({n: f"{n!r} is a categorical parameter (its values are the names {p.choices})"
                 for n, p in s.parameters.items() if p.type == "categorical"})
    for path, expr in _expression_sites(study):
        for name in sorted(expr.names & set(text)):
            add(path, f"{expr.text!r} reads {name!r}, but {text[name]}: expressions compute with numbers")


def _history_composites_on_metamodels(study, strategy, add):
    """A composite is computed on the metamodels from the predicted scalar responses; no
    history is predicted there (a history response has surfaces only through the objective's
    curve terms), so a composite that reads one is refused for the strategies that fit
    metamodels.  A scalar response by expression (``responses: NAME: {expression: ...}``) reads
    histories in every run and gets its own surface."""
    if not strategy.fits_metamodels:
        return
    histories = {n for n, r in study.responses.items() if r.kind == "history"}
    for n, text in study.spec.composites.items():
        try:
            read = sorted(compiled(text).names & histories)
        except ExpressionError:
            continue
        if read:
            which = f"histor{'ies' if len(read) > 1 else 'y'} {', '.join(read)}"
            add(("composites", n), f"{text!r} reads the {which}, which strategy {study.spec.strategy.type!r} "
                "cannot predict on its metamodels (composites are computed there from the predicted scalar "
                f"responses); make {n!r} a response (responses: {n}: {{expression: {text!r}}}), which has a "
                "surface of its own")


def _distributions_meet_bounds(study, add):
    """A design variable's distribution exists wherever the variable may be (its mean anywhere
    from lower to upper: a lognormal or Weibull of given mean and std needs means above its
    location); a noise variable's bounds hold some of its probability."""
    from ..probabilistic import marginal
    for n, p in study.spec.parameters.items():
        if p.distribution is None:
            continue
        d = p.distribution.model_dump(exclude_none=True)
        path = ("parameters", n, "distribution")
        if p.noise:
            try:
                m = marginal(d)
            except Exception as exc:           # OpenTURNS refuses the parameters
                add(path, f"a {d['type']} distribution with these parameters cannot be made: "
                          f"{_ot_message(exc)}")
                continue
            held = float(m.computeCDF(p.upper)) - float(m.computeCDF(p.lower))
            if not held > 0:
                rng = m.getRange()
                add(path, f"the bounds {p.lower:g} to {p.upper:g} hold none of its probability (the "
                          f"{d['type']} distribution lies from {rng.getLowerBound()[0]:g} to "
                          f"{rng.getUpperBound()[0]:g})")
            continue
        for where, value in (("lower", p.lower), ("start", p.start_value), ("upper", p.upper)):
            try:
                marginal(d, mean=value)
            except Exception as exc:
                add(path, f"a {d['type']} distribution cannot have its mean at the {where} value {value:g} "
                          f"(a design variable's distribution is centred on its value, anywhere from "
                          f"{p.lower:g} to {p.upper:g}): {_ot_message(exc)}")
                break


def _ot_message(exc) -> str:
    """The gist of an OpenTURNS error (its text without the C++ class names)."""
    text = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
    return text.split(" : ", 1)[-1].strip()[:200]


def _units_can_be_drawn(study, add):
    """A unit with ``$...$`` is matplotlib mathtext: it parses (the report draws it), or the
    study is refused here rather than the report failing after the runs."""
    units = [(("parameters", n, "unit"), p.unit) for n, p in study.spec.parameters.items() if p.unit]
    units += [(("responses", n, "unit"), r.unit) for n, r in study.spec.responses.items() if r.unit]
    units += [(("cases", c, "responses", n, "unit"), r.unit) for c, case in study.spec.cases.items()
              for n, r in case.responses.items() if r.unit]
    for path, unit in units:
        if "$" not in unit:
            continue
        from ..labels import mathtext_problem
        problem = mathtext_problem(unit)
        if problem:
            add(path, f"the unit {unit!r} is not valid mathtext ({problem}); write it as plain text, or fix "
                      r"the TeX between the $ signs (a literal $ is \$)")


def _check_target(study, ref, path, add):
    s = study.spec
    if "." not in ref:
        add(path, f"target must be 'target_name.column', got {ref!r}")
        return
    tname, col = ref.split(".", 1)
    if tname not in s.targets:
        add(path, f"unknown target {tname!r}; targets: {', '.join(s.targets) or 'none'}")
    elif tname in study.targets and col not in study.targets[tname].columns:
        cols = [c for c in study.targets[tname].columns if c != s.targets[tname].time]
        add(path, f"column {col!r} not in target {tname!r}; columns: {', '.join(map(str, cols))}")


def _leaves(obj, path, kind):
    """``(key path, value)`` of every value of type ``kind`` inside ``obj``."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, path + (k,), kind)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _leaves(v, path + (i,), kind)
    elif isinstance(obj, kind):
        yield path, obj


def _check_evaluator(study: Study, fname: str) -> list:
    from ..evaluators import check_settings
    problems = []
    for case in study.cases:
        for key, message in check_settings(study, case):
            path = case.where + tuple(key)
            problems.append((fname, _line_of(study.lines, path), dotted(path), message))
    return problems
