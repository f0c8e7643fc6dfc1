"""Strict YAML loading with a line index.

PyYAML follows YAML 1.1, where ``NO``/``on``/``y`` silently become booleans and duplicate keys
silently keep the last value.  Both are errors here: YAML 1.2 requires a mapping's keys to be
unique (§3.2.1.1), and its core schema's booleans are only true and false (§10.3.2).  The loader
also records the line of every mapping key and sequence item so that validation errors can say
``FILE:LINE: dotted.key: message``.
"""

from __future__ import annotations

import re

import yaml

from ..errors import StudyError, dotted

# the words PyYAML (YAML 1.1) turns into booleans besides true/false
_YAML11_BOOL = re.compile(r"^(yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF)$")
_BOOL = re.compile(r"^(true|True|TRUE|false|False|FALSE)$")


class _TooDeep(Exception):
    def __init__(self, line):
        super().__init__(line)
        self.line = line


class _StrictLoader(yaml.SafeLoader):
    """Composes at most :data:`MAX_DEPTH` levels: deeper, the line where it goes deeper (composing
    recurses once per level, and 5000 levels ended in a RecursionError without a line)."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _TooDeep(self.peek_event().start_mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# Replace YAML 1.1's boolean resolver by YAML 1.2's (true/false only); a date is text.
_StrictLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:timestamp")]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
# YAML 1.2 floats: PyYAML (1.1) reads ``1e-3`` as a string because it wants a dot.
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


MAX_BYTES = 4_000_000  # a study file is a page or two; beyond this it is not one
MAX_VALUES = 100_000  # values after alias expansion (a 377-byte "billion laughs" file expands to 10⁹)
MAX_DEPTH = 64  # nesting of mappings and lists
_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "map", "seq")}
_MERGE = "tag:yaml.org,2002:merge"
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")


class _Limits:
    """What one document may expand to; the ancestors of the node being built (for cycles)."""

    def __init__(self):
        self.values, self.ancestors = 0, []


def load_yaml(text: str, filename: str) -> tuple[object, dict[tuple, int]]:
    """Parse ``text``; return the data and ``{key path: 1-based line}``.

    Raises :class:`StudyError` for syntax errors, duplicate keys, YAML-1.1 booleans, control
    characters, tags other than the plain types, and documents that nest too deep, contain
    themselves or expand (through aliases) beyond :data:`MAX_VALUES` values.  Merge keys
    (``<<: *defaults``) are merged, the mapping's own keys first.
    """
    if len(text) > MAX_BYTES:
        line = text.count("\n", 0, MAX_BYTES) + 1
        raise StudyError(
            [
                (
                    filename,
                    line,
                    "",
                    f"the file is {len(text)} characters long and passes the "
                    f"limit in this line; a study file is at most {MAX_BYTES}",
                )
            ]
        )
    bad = _CONTROL.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        raise StudyError(
            [
                (
                    filename,
                    line,
                    "",
                    f"control character {bad.group()!r} in the text; a study file is "
                    "plain text (tabs and newlines only)",
                )
            ]
        )
    try:
        root = yaml.compose(text, Loader=_StrictLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = mark.line + 1 if mark is not None else None
        raise StudyError([(filename, line, "", f"YAML syntax error: {exc.problem}")]) from None
    except yaml.YAMLError as exc:
        raise StudyError([(filename, None, "", f"YAML error: {exc}")]) from None
    except _TooDeep as exc:
        message = f"the file nests deeper than {MAX_DEPTH} levels (here)"
        raise StudyError([(filename, exc.line, "", message)]) from None
    except RecursionError:
        raise StudyError([(filename, None, "", f"the file nests deeper than {MAX_DEPTH} levels")]) from None
    if root is None:
        raise StudyError([(filename, 1, "", "the file is empty; expected a mapping of study keys")])
    lines: dict[tuple, int] = {}
    problems: list = []
    try:
        data = _build(root, (), lines, problems, filename, _Limits())
    except _TooBig as exc:
        raise StudyError([(filename, exc.line, dotted(exc.path), str(exc))]) from None
    if problems:
        raise StudyError(problems)
    return data, lines


class _TooBig(Exception):
    def __init__(self, message, node, path):
        super().__init__(message)
        self.line, self.path = node.start_mark.line + 1, path


def _build(node, path, lines, problems, filename, limits, is_key=False):
    limits.values += 1
    if limits.values > MAX_VALUES:
        raise _TooBig(
            f"the document expands to more than {MAX_VALUES} values (an alias used again and again?)", node, path
        )
    if len(limits.ancestors) >= MAX_DEPTH:
        raise _TooBig(f"nested deeper than {MAX_DEPTH} levels", node, path)
    if any(a is node for a in limits.ancestors):
        raise _TooBig("an alias refers to a node that contains it (the document would be infinite)", node, path)
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        if node.tag not in _TAGS:
            problems.append((filename, node.start_mark.line + 1, dotted(path), _tag_message(node.tag)))
            return None
        limits.ancestors.append(node)
        try:
            if isinstance(node, yaml.SequenceNode):
                return [
                    _build(item, path + (i,), lines, problems, filename, limits) for i, item in enumerate(node.value)
                ]
            return _build_mapping(node, path, lines, problems, filename, limits)
        finally:
            limits.ancestors.pop()
    # scalar
    if node.tag not in _TAGS:
        problems.append((filename, node.start_mark.line + 1, dotted(path), _tag_message(node.tag)))
        return node.value
    if (not is_key and node.tag == "tag:yaml.org,2002:str" and node.style is None) and _YAML11_BOOL.match(node.value):
        problems.append(
            (
                filename,
                node.start_mark.line + 1,
                dotted(path),
                f"{node.value!r} is a boolean in YAML 1.1 but a string in YAML 1.2; "
                "write true/false, or quote it to mean the text",
            )
        )
        return node.value
    try:
        return _StrictLoader(" ").construct_object(node, deep=True)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
        kind = node.tag.rsplit(":", 1)[-1]
        problems.append(
            (
                filename,
                node.start_mark.line + 1,
                dotted(path),
                f"cannot read {node.value!r} as {kind}: {type(exc).__name__}",
            )
        )
        return node.value


def _build_mapping(node, path, lines, problems, filename, limits):
    """A mapping's own keys, then those its merge keys (``<<``) bring that it does not have."""
    out: dict = {}
    first: dict = {}
    merged: list = []
    for knode, vnode in node.value:
        if knode.tag == _MERGE:
            sources = vnode.value if isinstance(vnode, yaml.SequenceNode) else [vnode]
            for src in sources:
                if not isinstance(src, yaml.MappingNode):
                    problems.append(
                        (
                            filename,
                            knode.start_mark.line + 1,
                            dotted(path),
                            "a merge key (<<) takes a mapping or a list of mappings",
                        )
                    )
                    continue
                merged.append(src)
            continue
        if not isinstance(knode, yaml.ScalarNode):
            problems.append((filename, knode.start_mark.line + 1, dotted(path), "mapping keys must be plain names"))
            continue
        key = _build(knode, path + ("<key>",), {}, problems, filename, limits, is_key=True)
        if not isinstance(key, (str, int, float)) or isinstance(key, bool):
            problems.append((filename, knode.start_mark.line + 1, dotted(path), "mapping keys must be plain names"))
            continue
        kline = knode.start_mark.line + 1
        if key in first:
            problems.append(
                (filename, kline, dotted(path + (key,)), f"duplicate key {key!r} (first at line {first[key]})")
            )
            continue
        first[key] = kline
        lines[path + (key,)] = kline
        out[key] = _build(vnode, path + (key,), lines, problems, filename, limits)
        lines[path + (key,)] = kline
    for src in merged:
        part = _build(src, path, {}, problems, filename, limits)
        sub_lines: dict = {}
        _build(src, path, sub_lines, [], filename, _Limits())  # where the merged keys stand
        for key, value in (part or {}).items():
            if key not in out:
                out[key] = value
                lines.update({k: v for k, v in sub_lines.items() if k[: len(path) + 1] == path + (key,)})
    return out


def _tag_message(tag) -> str:
    shown = tag.replace("tag:yaml.org,2002:", "!!")
    return (
        f"the tag {shown} is not allowed: a study file holds plain values (text, numbers, true/false, lists, mappings)"
    )
