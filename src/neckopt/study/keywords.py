"""The keyword reference of study files, generated from the schema (``docs/keywords.md``).

Every key a study file may hold: its dotted path, type, default, allowed values, one-line
meaning, and an example from a shipped study where one uses it.  ``tests/test_docs.py`` fails
when the page differs from what this module writes.

    python -m neckopt.study.keywords > docs/keywords.md
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[3]
_SECTIONS = {
    "name": "the study",
    "description": "the study",
    "seed": "the study",
    "parameters": "design variables",
    "constants": "design variables",
    "dependent": "design variables",
    "evaluator": "the evaluator",
    "responses": "responses",
    "cases": "load cases",
    "composites": "responses",
    "targets": "responses",
    "objective": "objective and constraints",
    "objectives": "objective and constraints",
    "constraints": "objective and constraints",
    "ratings": "objective and constraints",
    "strategy": "strategy",
    "execution": "execution",
    "analysis": "analysis and report",
    "benchmark": "benchmark",
}


def _deref(node: dict, defs: dict) -> dict:
    while "$ref" in node:
        node = defs[node["$ref"].rsplit("/", 1)[1]]
    return node


def _type(node: dict, defs: dict) -> str:
    if "$ref" in node:
        target = _deref(node, defs)
        return "mapping" if target.get("type") == "object" else _type(target, defs)
    if "const" in node:
        return f"`{node['const']}`"
    if "enum" in node:
        return "one of " + ", ".join(f"`{v}`" for v in node["enum"])
    for key in ("anyOf", "oneOf"):
        if key in node:
            parts = [p for p in node[key] if p.get("type") != "null"]
            text = " or ".join(dict.fromkeys(_type(p, defs) for p in parts))
            return text + (", optional" if len(parts) < len(node[key]) else "")
    t = node.get("type")
    if t == "array":
        return "list of " + _type(node.get("items", {}), defs)
    if t == "object" and "patternProperties" in node:
        return "mapping of names"
    bounds = [
        f"{op} {node[k]}"
        for k, op in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<"))
        if k in node
    ]
    return (t or "any") + (f" ({', '.join(bounds)})" if bounds else "")


def _default(node: dict) -> str:
    if "default" not in node:
        return ""
    text = json.dumps(node["default"], ensure_ascii=False)
    return "" if node["default"] is None else ("(see below)" if len(text) > 40 else f"`{text}`")


def _meaning(node: dict, defs: dict) -> str:
    text = node.get("description")
    union = node.get("discriminator")
    if not text and union and union.get("mapping"):
        text = f"one of {', '.join(union['mapping'])}, by its {union['propertyName']}"
    if not text:
        for part in [node, *node.get("anyOf", []), *node.get("oneOf", [])]:
            if "$ref" in part:
                text = _deref(part, defs).get("description")
                break
    text = " ".join((text or "").split())
    for abbreviation in ("e.g.", "i.e.", "cf."):
        text = text.replace(abbreviation + " ", abbreviation.replace(".", "\0") + " ")
    first = text.split(". ")[0].replace("\0", ".").rstrip(".")
    return first.replace("|", "\\|")


def _children(node: dict, defs: dict):
    """(suffix, child node) pairs to descend into: properties, named entries, list items,
    the variants of a discriminated union."""
    node = _deref(node, defs)
    for key in ("anyOf", "oneOf"):
        if key in node:
            variants = [p for p in node[key] if "$ref" in p]
            tag = node.get("discriminator", {}).get("propertyName", "type")
            mapping = node.get("discriminator", {}).get("mapping", {})
            if mapping:
                for value, ref in mapping.items():
                    yield f" ({tag}: {value})", {"$ref": ref}
            elif len(variants) == 1:
                yield "", variants[0]
            return
    for name, sub in node.get("properties", {}).items():
        yield f".{name}", sub
    for sub in node.get("patternProperties", {}).values():
        yield ".NAME", sub
    if node.get("type") == "array" and any(k in node.get("items", {}) for k in ("$ref", "oneOf", "anyOf")):
        yield "[]", node["items"]


def rows(schema: dict) -> list[tuple[str, str, str, str]]:
    """(dotted key, type, default, meaning) of every key, depth first."""
    defs = schema.get("$defs", {})
    out = []

    def walk(path, node, depth):
        for suffix, child in _children(node, defs):
            key = (path + suffix).lstrip(".")
            if suffix.startswith(" ("):
                out.append(
                    (
                        key,
                        "variant",
                        "",
                        _meaning(_deref(child, defs), defs) or f"the keys below apply when {suffix.strip(' ()')}",
                    )
                )
            elif suffix:
                meaning = (
                    _meaning(child, defs)
                    or ("selects this variant" if "const" in child else "")
                    or (f"one entry of {path.rsplit('.', 1)[-1]}, by its name" if suffix == ".NAME" else "")
                )
                out.append((key, _type(child, defs), _default(child), meaning))
            if depth < 8:
                walk(key if suffix else path, child, depth + 1)

    walk("", schema, 0)
    return out


def _examples() -> dict:
    """dotted key (names replaced by NAME, list items by []) -> (study file, its value) from the
    shipped studies."""
    found = {}

    named = {"parameters", "constants", "dependent", "responses", "cases", "composites", "targets", "extract"}

    def flatten(prefix, value, path):
        if isinstance(value, dict):
            tag = next((t for t in ("type", "reader") if isinstance(value.get(t), str)), None)
            last = prefix.rsplit(".", 1)[-1]
            if tag and (prefix.endswith(("[]", ".NAME")) or last in ("evaluator", "pulse")):
                prefix = f"{prefix} ({tag}: {value[tag]})"
            for k, v in value.items():
                flatten(f"{prefix}.NAME" if last in named else f"{prefix}.{k}".lstrip("."), v, path)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for item in value:
                flatten(prefix + "[]", item, path)
        elif prefix and prefix not in found:
            found[prefix] = (path, value)

    for path in sorted(p for p in (ROOT / "studies").rglob("*.yaml") if not p.name.startswith(".")):
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError:
            continue
        flatten("", data, path.relative_to(ROOT).as_posix())
    return found


def markdown() -> str:
    from ..headneck.settings import HeadneckSettings
    from . import json_schema

    schema = json_schema()
    table = rows(schema)
    hn = HeadneckSettings.model_json_schema()
    table += [(f"evaluator (type: headneck).{k}", t, d, m) for k, t, d, m in rows(hn) if k != "type"]
    examples = _examples()
    lines = [
        "# Study file keywords",
        "",
        "Every key of a study file, generated from the schema the loader validates with "
        "(`python -m neckopt.study.keywords > docs/keywords.md`; `tests/test_docs.py` fails when this page "
        "is out of date). `NAME` stands for a name you choose, `[]` for each item of a list, "
        "`(type: X)` for the keys that apply when `type` is X. Examples are the first shipped study "
        "(`studies/`) that sets the key. The JSON Schema itself: `neckopt schema`.",
        "",
    ]
    section = None
    for key, typ, default, meaning in table:
        top = key.split(".")[0].split(" ")[0].split("[")[0]
        title = _SECTIONS.get(top, top)
        if title != section:
            lines += [
                "",
                f"## {title[0].upper() + title[1:]}",
                "",
                "| key | type | default | meaning | example |",
                "|---|---|---|---|---|",
            ]
            section = title
        ex = None if key.endswith(")") else examples.get(key)
        example = f"`{json.dumps(ex[1], ensure_ascii=False)}` ({ex[0]})" if ex and len(json.dumps(ex[1])) <= 60 else ""
        lines.append(f"| `{key}` | {typ} | {default} | {meaning} | {example} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
