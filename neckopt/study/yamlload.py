"""Strict YAML loading with a line index.

PyYAML follows YAML 1.1, where ``NO``/``on``/``y`` silently become booleans and duplicate keys
silently keep the last value.  Both are errors here (reference/python-ecosystem.md §6).  The
loader also records the line of every mapping key and sequence item so that validation errors
can say ``FILE:LINE: dotted.key: message``.
"""
from __future__ import annotations

import re

import yaml

from ..errors import StudyError

# the words PyYAML (YAML 1.1) turns into booleans besides true/false
_YAML11_BOOL = re.compile(r"^(yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF)$")
_BOOL = re.compile(r"^(true|True|TRUE|false|False|FALSE)$")


class _StrictLoader(yaml.SafeLoader):
    pass


# Replace YAML 1.1's boolean resolver by YAML 1.2's (true/false only).
_StrictLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
# YAML 1.2 floats: PyYAML (1.1) reads ``1e-3`` as a string because it wants a dot.
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(text: str, filename: str) -> tuple[object, dict[tuple, int]]:
    """Parse ``text``; return the data and ``{key path: 1-based line}``.

    Raises :class:`StudyError` for syntax errors, duplicate keys and YAML-1.1 booleans.
    """
    try:
        root = yaml.compose(text, Loader=_StrictLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = mark.line + 1 if mark is not None else None
        raise StudyError([(filename, line, "", f"YAML syntax error: {exc.problem}")]) from None
    if root is None:
        raise StudyError([(filename, 1, "", "the file is empty; expected a mapping of study keys")])
    lines: dict[tuple, int] = {}
    problems: list = []
    data = _build(root, (), lines, problems, filename)
    if problems:
        raise StudyError(problems)
    return data, lines


def _build(node, path, lines, problems, filename, is_key=False):
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        out: dict = {}
        first: dict = {}
        for knode, vnode in node.value:
            key = _build(knode, path + ("<key>",), {}, problems, filename, is_key=True)
            if not isinstance(key, (str, int, float)):
                problems.append((filename, knode.start_mark.line + 1, dotted(path), "mapping keys must be plain names"))
                continue
            kline = knode.start_mark.line + 1
            if key in first:
                problems.append((filename, kline, dotted(path + (key,)),
                                 f"duplicate key {key!r} (first at line {first[key]})"))
                continue
            first[key] = kline
            lines[path + (key,)] = kline
            out[key] = _build(vnode, path + (key,), lines, problems, filename)
            lines[path + (key,)] = kline
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(item, path + (i,), lines, problems, filename) for i, item in enumerate(node.value)]
    # scalar
    if (not is_key and node.tag == "tag:yaml.org,2002:str" and node.style is None) and _YAML11_BOOL.match(node.value):
        problems.append((filename, node.start_mark.line + 1, dotted(path),
                         f"{node.value!r} is a boolean in YAML 1.1 but a string in YAML 1.2; "
                         "write true/false, or quote it to mean the text"))
        return node.value
    return _StrictLoader(" ").construct_object(node, deep=True)


def dotted(path) -> str:
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out

