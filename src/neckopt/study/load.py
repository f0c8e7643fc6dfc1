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

    spec: object  # the StudySpec model (neckopt.study.spec.study_spec_model())
    path: Path
    text: str
    lines: dict = field(repr=False, default_factory=dict)
    targets: dict = field(repr=False, default_factory=dict)  # name -> pandas.DataFrame
    cases: list = field(repr=False, default_factory=list)  # the load cases (one, named "", without 'cases')

    @property
    def responses(self) -> dict:
        """Every case's responses by their study names (``case.response``; plain names for a study
        without cases)."""
        return {c.qualify(n): r for c in self.cases for n, r in c.responses.items()}

    @property
    def response_kinds(self) -> dict:
        """``{study name: "scalar" or "history"}`` of every case's responses (an expression's kind
        follows from what it reads)."""
        return {c.qualify(n): k for c in self.cases for n, k in c.kinds.items()}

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
                raise NeckoptError(
                    "; ".join(f"--{'.'.join(map(str, e['loc'])) or 'execution'}: {e['msg']}" for e in exc.errors())
                ) from None

        out = dataclasses.replace(self, spec=self.spec.model_copy(update={"execution": changed(self.spec.execution)}))
        out.cases = [dataclasses.replace(c, execution=changed(c.execution)) for c in self.cases]
        return out

    def with_spec(self, **updates) -> "Study":
        """The study with top-level keys of its spec replaced (bench's variants: another seed,
        strategy, responses or objective; the evaluators stay as they are)."""
        spec = self.spec.model_copy(update=updates)
        out = dataclasses.replace(self, spec=spec)
        out.cases = []
        for c in self.cases:
            responses = {**spec.responses, **(spec.cases[c.name].responses if c.name else {})}
            kinds = {n: r.kind or c.kinds.get(n, "scalar") for n, r in responses.items()}
            out.cases.append(dataclasses.replace(c, responses=responses, kinds=kinds))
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

        def dump(model):  # keys left at their defaults are left out: a new optional key changes no hash
            return model.model_dump(mode="json", by_alias=True, exclude_defaults=True)

        strategy = {k: v for k, v in dump(s.strategy).items() if k not in _FREE_STRATEGY_KEYS}
        if s.strategy.points_file is not None:
            strategy["points_file"] = digest(self.base_dir / s.strategy.points_file)
        targets = {n: {**dump(t), "file": digest(self.base_dir / t.file)} for n, t in s.targets.items()}
        sections = {
            "the seed": s.seed,
            "the parameters (names, bounds, starts, types)": {k: dump(v) for k, v in s.parameters.items()},
            "the constants": s.constants,
            "the evaluator settings": dump(s.evaluator)
            if not self.multi_case
            else {c.name: dump(c.evaluator) for c in self.cases},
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
        except StudyError as exc:  # the lines are those of a dump the user never saw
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
        line = raw[: exc.start].count(b"\n") + 1
        raise StudyError(
            [(fname, line, "", f"not UTF-8 text: byte 0x{raw[exc.start]:02x} cannot be read; save the file as UTF-8")]
        ) from None
    return _from_text(text, fname, path.resolve(), check_evaluator)


def _from_text(text: str, fname: str, path: Path, check_evaluator: bool) -> Study:
    data, lines = load_yaml(text, fname)
    if not isinstance(data, dict):
        raise StudyError([(fname, 1, "", "a study file is a mapping of keys (name, parameters, evaluator, ...)")])
    infinite = [
        (fname, _line_of(lines, p), dotted(p), f"{v!r} is not a finite number; every number in a study file is finite")
        for p, v in _leaves(data, (), float)
        if not math.isfinite(v)
    ]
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
    study.targets, unread = read_targets(study)
    problems = _cross_check(study, fname, check_evaluator, unread)
    if problems:
        raise StudyError(problems)
    return study


@dataclass
class LoadCase:
    """One load case as the study runs it: its evaluator (the base one with the case's changes),
    its responses (the base ones and its own) and its execution settings."""

    name: str  # "" for a study without cases
    evaluator: object
    responses: dict
    execution: object
    where: tuple = ("evaluator",)  # the key path of its evaluator settings in the file
    #: each response's kind, "scalar" or "history" (an expression's as the checks work it out)
    kinds: dict = field(default_factory=dict)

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
        for where, validate, value in (
            (prefix, adapter.validate_python, raw),
            (
                ("cases", name, "execution"),
                Execution.model_validate,
                _merged(base_exec, data["cases"][name].get("execution", {}) or {}),
            ),
        ):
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
        cases.append(
            LoadCase(
                name,
                evaluator,
                {**spec.responses, **case.responses},
                execution,
                where=prefix if changes else ("evaluator",),
            )
        )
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
                return []  # a whole block is wrong (e.g. a parameter's bounds): its absence would mislead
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
        study.targets, unread = read_targets(study)
        more = _cross_check(study, fname, check_evaluator, unread)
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
            continue  # the tag of a union (the evaluator type 'command' is a key there too)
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
        msg = msg[len("Value error, ") :]
    if t in (
        "float_parsing",
        "float_type",
        "int_parsing",
        "int_type",
        "string_type",
        "bool_type",
        "dict_type",
        "list_type",
    ):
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


# ---------------------------------------------------------------- the target files
def read_targets(study: Study) -> tuple[dict, list]:
    """``({target: DataFrame}, [(key path, message)])``: each target file of the study read, or
    why it cannot be (not found, not a CSV, no such time column, text columns, a time column that
    does not increase, a noise column not in it)."""
    import pandas as pd

    frames, problems = {}, []
    for tname, t in study.spec.targets.items():

        def add(key, message):
            problems.append((("targets", tname) + key, message))

        try:
            df = pd.read_csv(study.base_dir / t.file)
        except FileNotFoundError:
            add(("file",), f"target file not found: {t.file} (relative to the study file's folder)")
            continue
        except Exception as exc:  # malformed CSV
            add(("file",), f"cannot read target CSV {t.file}: {exc}")
            continue
        if t.time not in df.columns:
            add(("time",), f"time column {t.time!r} not in {t.file}; columns: {', '.join(map(str, df.columns))}")
            continue
        bad = [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])]
        if bad:
            add(("file",), f"non-numeric columns in {t.file}: {', '.join(map(str, bad))}")
            continue
        tt = df[t.time].to_numpy(float)
        if len(tt) < 2 or (t.monotonic and not (tt[1:] > tt[:-1]).all()):
            add(("time",), f"time column {t.time!r} of {t.file} must be strictly increasing with at least 2 rows")
            continue
        for col in t.noise if isinstance(t.noise, dict) else {}:
            if col not in df.columns or col == t.time:
                add(
                    ("noise", col),
                    f"column {col!r} not in {t.file}; columns: {', '.join(str(c) for c in df.columns if c != t.time)}",
                )
        frames[tname] = df
    return frames, problems


# ---------------------------------------------------------------- cross-references
@dataclass
class _Pass:
    """One pass of the checks over a study: where its problems go, and what the earlier checks
    worked out for the later ones (the kinds of the responses and composites, the terms' names)."""

    study: Study
    fname: str
    check_evaluator: bool
    unread_targets: list  # (key path, message) from read_targets
    problems: list = field(default_factory=list)
    kinds: dict = field(default_factory=dict)  # response (study name) or composite -> its kind
    term_names: dict = field(default_factory=dict)  # term or objective name -> its index

    @property
    def spec(self):
        return self.study.spec

    @property
    def inputs(self) -> set:
        """What an expression may read besides responses: parameters, constants, dependent variables."""
        s = self.spec
        return set(s.parameters) | set(s.constants) | set(s.dependent)

    @property
    def strategy(self):
        """The strategy plug-in (its class): what it can do is asked of it."""
        return _strategies().get(self.spec.strategy.type)

    def add(self, path, message):
        self.problems.append((self.fname, _line_of(self.study.lines, tuple(path)), dotted(path), message))


def _cross_check(study: Study, fname: str, check_evaluator: bool = True, unread_targets=()) -> list:
    """The problems between the blocks of a study that passed the schema, in the order of
    :data:`CHECKS`: ``[(file, line, dotted key, message)]``."""
    c = _Pass(study, fname, check_evaluator, list(unread_targets))
    for check in CHECKS:
        check(c)
    return c.problems


def _dependent_variables(c):
    """Dependent variables are expressions of parameters, constants and each other, without a cycle."""
    deps = _expressions(c.spec.dependent, c.inputs, ("dependent",), c.add)
    try:
        expression_order(deps)
    except ValueError as exc:
        c.add(("dependent",), str(exc))


def _some_response(c):
    """The study reads at least one response."""
    if not c.study.responses:
        c.add(("responses",), "the study reads no response: give 'responses' (or each case its own)")


def _each_case(c):
    """The checks of :data:`CASE_CHECKS`, case by case."""
    for case in c.study.cases:
        for check in CASE_CHECKS:
            check(c, case)


def _placeholders_name_inputs(c, case):
    """A placeholder in the case's evaluator settings is a whole value ``"{NAME}"`` naming a
    parameter or constant."""
    inputs = c.inputs
    for path, value in _leaves(case.evaluator.model_dump(mode="python"), case.where, str):
        if "{" in value or "}" in value:
            m = PLACEHOLDER.match(value)
            if not m:
                c.add(path, f'bad placeholder {value!r}: a placeholder is the whole value, written "{{NAME}}"')
            elif m.group(1) not in inputs:
                c.add(path, f"placeholder {value!r} names no parameter or constant; known: {', '.join(sorted(inputs))}")


def _response_expressions(c, case):
    """A response by expression reads the case's other responses and the inputs, without a cycle;
    its kind (scalar or history) follows from what it reads and becomes ``case.kinds``."""
    where = case.responses_where
    derived = _expressions(
        {n: r.expression for n, r in case.responses.items() if r.expression is not None},
        set(case.responses) | c.inputs,
        where(None),
        c.add,
        key="expression",
    )
    kinds = {n: r.kind or "scalar" for n, r in case.responses.items()}
    try:
        for n in expression_order(derived):
            try:
                kinds[n] = derived[n].kind(kinds)
            except ExpressionError as exc:
                c.add(where(n) + ("expression",), str(exc))
    except ValueError as exc:
        c.add(where(None), str(exc))
    case.kinds = kinds
    c.kinds.update({case.qualify(n): k for n, k in kinds.items()})


def _from_names_a_history(c, case):
    """``from`` of a derived scalar names a history response of the case."""
    for rname, r in case.responses.items():
        if r.from_ is not None and case.kinds.get(r.from_) != "history":
            hist = [k for k, v in case.kinds.items() if v == "history"]
            c.add(
                case.responses_where(rname) + ("from",),
                f"'from' must name a history response; histories: {', '.join(hist) or 'none'}",
            )


def _composites_are_scalars(c):
    """Composites are scalar expressions of the responses (of any case), the inputs and each other."""
    s = c.spec
    comps = _expressions(s.composites, set(c.kinds) | c.inputs | set(s.composites), ("composites",), c.add)
    try:
        for n in expression_order(comps):
            if comps[n].kind(c.kinds) != "scalar":
                c.add(("composites", n), f"a composite is a scalar; {s.composites[n]!r} gives a history")
    except (ValueError, ExpressionError) as exc:
        c.add(("composites",), str(exc))
    c.kinds.update({n: "scalar" for n in s.composites})


def _targets_read(c):
    """Every target file could be read (:func:`read_targets`, before the checks)."""
    for path, message in c.unread_targets:
        c.add(path, message)


def _each_term(c):
    """The checks of :data:`TERM_CHECKS`, term by term."""
    for i, term in enumerate(c.spec.terms):
        for check in TERM_CHECKS:
            check(c, i, term)


def _term_reads_its_kind(c, i, term):
    """A term reads a known response of the kind it needs (a history or a scalar)."""
    path = _term_path(c.spec, i) + ("response",)
    kind, needs = c.kinds.get(term.response), TERMS.get(term.type).needs
    if kind is None:
        c.add(path, f"unknown response {term.response!r}; responses: {', '.join(c.kinds)}")
    elif kind != needs:
        c.add(path, f"a {term.type!r} term needs a {needs} response; {term.response!r} is a {kind}")


def _term_target(c, i, term):
    """A term's target names a column of a target; a target that goes back (``monotonic:
    false``) is compared only by a term that follows loops, in a strategy that rates them on the runs."""
    if getattr(term, "target", None) is None:
        return
    s, path = c.spec, _term_path(c.spec, i) + ("target",)
    _check_target(c.study, term.target, path, c.add)
    tname = term.target.split(".", 1)[0]
    if tname not in s.targets or s.targets[tname].monotonic:
        return
    if not TERMS.get(term.type).follows_loops:
        terms = _listed(_names_of(TERMS, lambda t: t.follows_loops), "and")
        c.add(
            path,
            f"target {tname!r} is a loop (monotonic: false): only {terms} terms compare such curves, not {term.type}",
        )
    elif not c.strategy.rates_loops:
        strategies = _listed(_names_of(_strategies(), lambda st: st.rates_loops), "or")
        c.add(
            path,
            f"target {tname!r} is a loop (monotonic: false): surfaces cannot be fitted along it; use "
            f"strategy {strategies}",
        )


def _term_name_distinct(c, i, term):
    """Two terms have two names."""
    n = term_name(term, i)
    if n in c.term_names:
        c.add(_term_path(c.spec, i), f"two objective terms are called {n!r}; give them distinct 'name's")
    c.term_names[n] = i


def _objective_names_distinct(c):
    """An objective (of several) is named like no term, response or parameter."""
    for k, o in enumerate(c.spec.objectives or []):
        if o.name in c.term_names or o.name in c.kinds or o.name in c.inputs:
            c.add(("objectives", k, "name"), f"the objective {o.name!r} has the name of a term, response or parameter")
        c.term_names[o.name] = k


def _ratings_rate_histories(c):
    """A rating compares a history response with a target column."""
    for i, rt in enumerate(c.spec.ratings or []):
        if c.kinds.get(rt.response) != "history":
            c.add(
                ("ratings", i, "response"),
                f"ratings need a history response; histories: "
                f"{', '.join(k for k, v in c.kinds.items() if v == 'history') or 'none'}",
            )
        _check_target(c.study, rt.target, ("ratings", i, "target"), c.add)


def _constraints_on_scalars(c):
    """A constraint bounds a known scalar response (or composite)."""
    for i, con in enumerate(c.spec.constraints):
        kind = c.kinds.get(con.response)
        if kind is None:
            c.add(("constraints", i, "response"), f"unknown response {con.response!r}; responses: {', '.join(c.kinds)}")
        elif kind != "scalar":
            c.add(
                ("constraints", i, "response"), f"constraints apply to scalar responses; {con.response!r} is a history"
            )


def _the_strategys_own_checks(c):
    """What the strategy plug-in finds against the rest of the study (``Strategy.check``)."""
    for path, message in c.strategy.check(c.spec):
        c.add(tuple(path), message)


def _spread_terms(c) -> list:
    return [i for i, t in enumerate(c.spec.terms) if getattr(t, "statistic", "value") == "std"]


def _probabilistic_constraints(c) -> list:
    return [i for i, con in enumerate(c.spec.constraints) if con.probability is not None]


def _has_distributions(c) -> bool:
    return any(p.distribution is not None for p in c.spec.parameters.values())


def _spread_needs_robust_design(c):
    """A standard deviation is minimised only by a strategy that designs for scatter on its metamodels."""
    if c.strategy.reliability_based:
        return
    for i in _spread_terms(c):
        c.add(
            ("objective", "terms", i, "statistic"),
            f"strategy {c.spec.strategy.type!r} cannot minimise a standard deviation; "
            f"use {_listed(_designs_for_scatter(), 'or')} (robust design on the metamodels)",
        )


def _spread_needs_distributions(c):
    """A standard deviation needs variables with a distribution."""
    if not _has_distributions(c):
        for i in _spread_terms(c):
            c.add(("objective", "terms", i, "statistic"), "a standard deviation needs variables with a 'distribution'")


def _scatter_unused(c) -> bool:
    """The strategy neither samples the variables' scatter nor designs for it here (no term's
    spread or probabilistic constraint for a reliability-based strategy)."""
    designs = (_probabilistic_constraints(c) or _spread_terms(c)) and c.strategy.reliability_based
    return not c.strategy.stochastic and not designs


def _distributions_are_used(c):
    """A noise variable or a distribution is used: by a strategy that samples them, or by a
    reliability-based one with a probabilistic constraint or a term's spread."""
    if not _scatter_unused(c):
        return
    for n, p in c.spec.parameters.items():
        if p.noise or p.distribution is not None:
            what = "a noise variable" if p.noise else "a distribution"
            c.add(
                ("parameters", n, "noise" if p.noise else "distribution"),
                f"strategy {c.spec.strategy.type!r} does not use distributions here: {what} needs strategy "
                f"{_listed(_samples_scatter(), 'or')}, or a constraint with 'probability' or a term with "
                f"'statistic: std' and strategy {_listed(_designs_for_scatter(), 'or')} "
                "(reliability-based or robust design)",
            )


def _probabilistic_constraints_are_kept(c):
    """A probabilistic constraint is kept by a strategy that samples the scatter or designs for it."""
    if not _scatter_unused(c):
        return
    for i in _probabilistic_constraints(c):
        c.add(
            ("constraints", i, "probability"),
            f"strategy {c.spec.strategy.type!r} cannot keep a probabilistic constraint"
            + (
                ""
                if c.strategy.reliability_based
                else f"; use {_listed(_designs_for_scatter(), 'or')} (reliability-based design on the "
                f"metamodels) or {_listed(_samples_scatter(), 'or')} (the probability checked)"
            ),
        )


def _probabilistic_constraints_need_distributions(c):
    """A probabilistic constraint needs variables with a distribution."""
    if not _has_distributions(c):
        for i in _probabilistic_constraints(c):
            c.add(("constraints", i, "probability"), "a probabilistic constraint needs variables with a 'distribution'")


def _points_file_exists(c):
    """The file of a user design exists."""
    st = c.spec.strategy
    if st.points_file is not None and not (c.study.base_dir / st.points_file).is_file():
        c.add(("strategy", "points_file"), f"points file not found: {st.points_file}")


def _benchmark_truth_names_parameters(c):
    """The benchmark's truth gives values of the study's parameters."""
    s = c.spec
    for name in s.benchmark.truth if s.benchmark else {}:
        if name not in s.parameters:
            c.add(("benchmark", "truth", name), f"unknown parameter {name!r}; parameters: {', '.join(s.parameters)}")


def _evaluator_accepts_its_settings(c):
    """Each case's evaluator backend accepts its settings (``check_evaluator``: for ``python``,
    the function imports)."""
    if c.check_evaluator:
        c.problems += _check_evaluator(c.study, c.fname)


def _every_parameter_reaches_the_evaluator(c):
    """A command evaluator's input files read every parameter (``check_evaluator``)."""
    if c.check_evaluator:
        from ..evaluators.command import unread_parameters

        for path, message in unread_parameters(c.study):
            c.add(path, message)


def _strategies():
    from ..strategy.base import STRATEGIES

    return STRATEGIES


def _names_of(registry, test) -> list[str]:
    """The names of ``registry``'s plug-ins that pass ``test`` (a question asked of the plug-in)."""
    return [name for name, plugin in registry.items() if test(plugin)]


def _samples_scatter() -> list[str]:
    """The strategies that sample the variables' scatter and check probabilities on it."""
    return _names_of(_strategies(), lambda st: st.stochastic and st.reliability_based)


def _designs_for_scatter() -> list[str]:
    """The strategies that design for scatter on their metamodels (robust and reliability-based design)."""
    return _names_of(_strategies(), lambda st: st.reliability_based and not st.stochastic)


def _listed(names, last: str) -> str:
    """``a, b or c`` (``last="or"``) or ``a, b and c``."""
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} {last} {names[-1]}"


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
RUN_COLUMNS = (
    "run",
    "iteration",
    "role",
    "round",
    "status",
    "objective",
    "violation",
    "wall_time",
    "attempts",
    "message",
)


def _names_unique(c):
    """One name, one thing: parameters, constants, dependent variables, responses (a case's own
    beside the base ones), composites and objective terms share the names of expressions and of
    runs.csv's columns (a response named like a parameter took its column and its place in the
    expressions)."""
    study, add, s = c.study, c.add, c.spec
    places = [(n, ("parameters", n), "parameter") for n in s.parameters]
    places += [(n, ("constants", n), "constant") for n in s.constants]
    places += [(n, ("dependent", n), "dependent variable") for n in s.dependent]
    places += [(n, ("responses", n), "response") for n in s.responses]
    places += [(n, ("cases", c, "responses", n), "response") for c, case in s.cases.items() for n in case.responses]
    places += [(n, ("composites", n), "composite") for n in s.composites]
    places += [(t.name, _term_path(s, i) + ("name",), "objective term") for i, t in enumerate(s.terms) if t.name]
    first: dict = {}
    for name, path, kind in places:
        if name in RUN_COLUMNS and kind not in ("constant", "dependent variable"):
            add(
                path,
                f"{name!r} is a column of runs.csv already ({', '.join(RUN_COLUMNS)}); give the {kind} another name",
            )
        if name not in first:
            first[name] = (path, kind)
            continue
        path0, kind0 = first[name]
        if kind == kind0 == "response":  # a case's response beside (or instead of) a base one
            continue
        line0 = _line_of(study.lines, path0)
        add(
            path,
            f"{name!r} is both {_a(kind)} and {_a(kind0)} ({dotted(path0)}"
            + (f", line {line0}" if line0 is not None else "")
            + "): parameters, constants, dependent "
            "variables, responses, composites and objective terms share one set of names",
        )


def _a(noun: str) -> str:
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def _expression_sites(study):
    """``(key path, Expression)`` of every expression of the study that can be read (the others
    are problems already)."""
    s = study.spec
    texts = [(("dependent", n), t) for n, t in s.dependent.items()]
    texts += [(("responses", n, "expression"), r.expression) for n, r in s.responses.items() if r.expression]
    texts += [
        (("cases", c, "responses", n, "expression"), r.expression)
        for c, case in s.cases.items()
        for n, r in case.responses.items()
        if r.expression
    ]
    texts += [(("composites", n), t) for n, t in s.composites.items()]
    for path, text in texts:
        try:
            yield path, compiled(text)
        except ExpressionError:
            continue


def _expressions_read_numbers(c):
    """An expression computes with numbers: one that reads a text constant or a categorical
    parameter (whose values are names) would fail at every run."""
    study, add, s = c.study, c.add, c.spec
    text = {n: f"the constant {n!r} is text ({v!r})" for n, v in s.constants.items() if isinstance(v, str)}
    text.update(
        {
            n: f"{n!r} is a categorical parameter (its values are the names {p.choices})"
            for n, p in s.parameters.items()
            if p.type == "categorical"
        }
    )
    for path, expr in _expression_sites(study):
        for name in sorted(expr.names & set(text)):
            add(path, f"{expr.text!r} reads {name!r}, but {text[name]}: expressions compute with numbers")


def _history_composites_on_metamodels(c):
    """A composite is computed on the metamodels from the predicted scalar responses; no
    history is predicted there (a history response has surfaces only through the objective's
    curve terms), so a composite that reads one is refused for the strategies that fit
    metamodels.  A scalar response by expression (``responses: NAME: {expression: ...}``) reads
    histories in every run and gets its own surface."""
    if not c.strategy.fits_metamodels:
        return
    study, add = c.study, c.add
    histories = {n for n, k in c.kinds.items() if k == "history"}
    for n, text in study.spec.composites.items():
        try:
            read = sorted(compiled(text).names & histories)
        except ExpressionError:
            continue
        if read:
            which = f"histor{'ies' if len(read) > 1 else 'y'} {', '.join(read)}"
            add(
                ("composites", n),
                f"{text!r} reads the {which}, which strategy {study.spec.strategy.type!r} "
                "cannot predict on its metamodels (composites are computed there from the predicted scalar "
                f"responses); make {n!r} a response (responses: {n}: {{expression: {text!r}}}), which has a "
                "surface of its own",
            )


def _distributions_meet_bounds(c):
    """A design variable's distribution exists wherever the variable may be (its mean anywhere
    from lower to upper: a lognormal or Weibull of given mean and std needs means above its
    location); a noise variable's bounds hold some of its probability."""
    study, add = c.study, c.add
    from ..probabilistic import marginal

    for n, p in study.spec.parameters.items():
        if p.distribution is None:
            continue
        d = p.distribution.model_dump(exclude_none=True)
        path = ("parameters", n, "distribution")
        if p.noise:
            try:
                m = marginal(d)
            except Exception as exc:  # OpenTURNS refuses the parameters
                add(path, f"a {d['type']} distribution with these parameters cannot be made: {_ot_message(exc)}")
                continue
            held = float(m.computeCDF(p.upper)) - float(m.computeCDF(p.lower))
            if not held > 0:
                rng = m.getRange()
                add(
                    path,
                    f"the bounds {p.lower:g} to {p.upper:g} hold none of its probability (the "
                    f"{d['type']} distribution lies from {rng.getLowerBound()[0]:g} to "
                    f"{rng.getUpperBound()[0]:g})",
                )
            continue
        for where, value in (("lower", p.lower), ("start", p.start_value), ("upper", p.upper)):
            try:
                marginal(d, mean=value)
            except Exception as exc:
                add(
                    path,
                    f"a {d['type']} distribution cannot have its mean at the {where} value {value:g} "
                    f"(a design variable's distribution is centred on its value, anywhere from "
                    f"{p.lower:g} to {p.upper:g}): {_ot_message(exc)}",
                )
                break


def _ot_message(exc) -> str:
    """The gist of an OpenTURNS error (its text without the C++ class names)."""
    text = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
    return text.split(" : ", 1)[-1].strip()[:200]


def _units_can_be_drawn(c):
    """A unit with ``$...$`` is matplotlib mathtext: it parses (the report draws it), or the
    study is refused here rather than the report failing after the runs."""
    study, add = c.study, c.add
    units = [(("parameters", n, "unit"), p.unit) for n, p in study.spec.parameters.items() if p.unit]
    units += [(("responses", n, "unit"), r.unit) for n, r in study.spec.responses.items() if r.unit]
    units += [
        (("cases", c, "responses", n, "unit"), r.unit)
        for c, case in study.spec.cases.items()
        for n, r in case.responses.items()
        if r.unit
    ]
    for path, unit in units:
        if "$" not in unit:
            continue
        from ..labels import mathtext_problem

        problem = mathtext_problem(unit)
        if problem:
            add(
                path,
                f"the unit {unit!r} is not valid mathtext ({problem}); write it as plain text, or fix "
                r"the TeX between the $ signs (a literal $ is \$)",
            )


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


#: the checks of a study, in the order its problems are listed
CHECKS = [
    _names_unique,
    _dependent_variables,
    _some_response,
    _each_case,
    _composites_are_scalars,
    _targets_read,
    _each_term,
    _objective_names_distinct,
    _ratings_rate_histories,
    _constraints_on_scalars,
    _the_strategys_own_checks,
    _expressions_read_numbers,
    _history_composites_on_metamodels,
    _distributions_meet_bounds,
    _units_can_be_drawn,
    _spread_needs_robust_design,
    _spread_needs_distributions,
    _distributions_are_used,
    _probabilistic_constraints_are_kept,
    _probabilistic_constraints_need_distributions,
    _points_file_exists,
    _benchmark_truth_names_parameters,
    _evaluator_accepts_its_settings,
    _every_parameter_reaches_the_evaluator,
]
#: the checks of each load case (``check(pass, case)``), case by case
CASE_CHECKS = [_placeholders_name_inputs, _response_expressions, _from_names_a_history]
#: the checks of each objective term (``check(pass, index, term)``), term by term
TERM_CHECKS = [_term_reads_its_kind, _term_target, _term_name_distinct]
