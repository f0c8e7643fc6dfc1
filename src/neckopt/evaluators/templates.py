"""Input-deck templates: LS-OPT's ``<<NAME>>`` / ``<<NAME:FORMAT>>`` tags and LS-DYNA ``*PARAMETER``
cards.  FORMAT is a Python format spec whose width is a hard limit, so a value that does not fit
LS-DYNA's 10-column field is an error, never a shifted card."""

from __future__ import annotations

import re

TAG = re.compile(r"<<\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?::([^<\n]*?))?>>")


class TemplateError(ValueError):
    """A placeholder that cannot be filled (unknown name, value wider than its field)."""


def fill(text: str, values: dict) -> str:
    """Replace ``<<NAME>>`` and ``<<NAME:FORMAT>>`` in ``text``."""

    def sub(m):
        name, spec = m.group(1), m.group(2)
        if name not in values:
            raise TemplateError(f"<<{name}>> names no parameter or constant")
        return format_value(values[name], spec, name)

    return TAG.sub(sub, text)


MAX_FIELD = 1000  # the widest field or precision a tag may ask for (a deck line is 80 or 256)


def check_format(spec: str | None, name: str = "") -> None:
    """A ``<<NAME:FORMAT>>`` spec that asks for a field or a precision beyond :data:`MAX_FIELD`
    characters is an error before anything is formatted (``<<x:10000000000>>`` would take the
    memory of the machine)."""
    for digits in re.findall(r"\d+", spec or ""):
        if int(digits) > MAX_FIELD:
            raise TemplateError(f"<<{name}:{spec}>>: a field of {digits} characters; at most {MAX_FIELD}")


def format_value(value, spec: str | None, name: str = "") -> str:
    if spec is None or spec == "":
        return repr(float(value)) if isinstance(value, float) else str(value)
    check_format(spec, name)
    try:
        out = format(value, spec)
    except (ValueError, TypeError) as exc:
        raise TemplateError(f"<<{name}:{spec}>>: {exc}") from None
    width = re.match(r"^(?:.?[<>=^])?[-+ ]?[#0]?(\d+)", spec)
    if width and len(out) > int(width.group(1)):
        raise TemplateError(
            f"<<{name}:{spec}>>: {value!r} takes {len(out)} characters, more than its field of {width.group(1)}"
        )
    return out


def rewrite_parameter_cards(text: str, values: dict) -> str:
    """Rewrite the values of LS-DYNA ``*PARAMETER`` cards whose names match (case-insensitive),
    keeping fixed 10-column fields (type letter R/I/C and name in one field, value in the next,
    up to four pairs a line) or free-format comma cards.  A card that names one of ``values``
    where neither reading finds it (spaces instead of columns, a name without its value, a
    long-format block, a ``*PARAMETER_EXPRESSION`` defining it) is a :class:`TemplateError`."""
    return _parameter_cards(text, values)[0]


def parameter_card_names(text: str, names) -> set:
    """The ``names`` whose ``*PARAMETER`` cards in ``text`` a run rewrites (a card naming one of
    them that cannot be rewritten is a :class:`TemplateError`, as in a run)."""
    return _parameter_cards(text, {n: 1 for n in names})[1]


def _parameter_cards(text: str, values: dict) -> tuple[str, set]:
    lower = {k.lower(): v for k, v in values.items()}
    original = {k.lower(): k for k in values}
    out, block, long_format, done = [], None, False, set()
    for no, line in enumerate(text.splitlines(keepends=True), 1):
        stripped = line.strip()
        if stripped.startswith("*"):
            words = stripped.upper().replace(",", " ").split()
            keyword = words[0].rstrip("+")
            if keyword == "*KEYWORD":
                long_format = any(w.startswith("LONG=") and w[5:6] in ("Y", "S") for w in words)
            block = (
                "value"
                if keyword in ("*PARAMETER", "*PARAMETER_LOCAL")
                else "expression"
                if keyword in ("*PARAMETER_EXPRESSION", "*PARAMETER_EXPRESSION_LOCAL")
                else None
            )
            if block and (words[0].endswith("+") or "+" in words[1:2] or long_format):
                block += " long"
            out.append(line)
            continue
        if block is None or stripped.startswith("$") or not stripped:
            out.append(line)
            continue
        named = _named(stripped, lower)
        where = f"line {no}: {stripped[:80]!r}"
        if block.endswith("long") and named:
            raise TemplateError(
                f"{where}: a long-format (20-column) *PARAMETER card names "
                f"{_names(named, original)}; its value is not rewritten: write the card in "
                "10-column fields or with commas, or use <<NAME>>"
            )
        if block.startswith("expression"):
            defined = _type_and_name(stripped.split(",")[0] if "," in stripped else line[:10])[1].lower()
            if defined in lower:
                raise TemplateError(
                    f"{where}: *PARAMETER_EXPRESSION defines {original[defined]} by an "
                    "expression, which a run does not replace: define it by *PARAMETER, or "
                    "use <<NAME>>"
                )
            out.append(line)
            continue
        new, rewritten = _rewrite_card(line, lower)
        missed = named - rewritten
        if missed:
            raise TemplateError(
                f"{where}: the *PARAMETER card names {_names(missed, original)} but not in "
                "LS-DYNA's format, so its value cannot be rewritten: 10-column fields (type "
                "letter and name in columns 1-10, the value in 11-20, ...) or "
                "comma-separated ('R name, value')"
            )
        done |= {original[n] for n in rewritten}
        out.append(new)
    return "".join(out), done


def _named(card: str, lower: dict) -> set:
    """The names of ``lower`` a card mentions, read leniently (words between spaces and commas,
    with or without their type letter)."""
    out = set()
    for word in re.split(r"[\s,]+", card.lower()):
        if len(word) <= 1 and word in "ric":
            continue
        for cand in (word, word[1:] if word[:1] in "ric" else None):
            if cand in lower:
                out.add(cand)
    return out


def _names(lowered, original) -> str:
    return ", ".join(original[n] for n in sorted(lowered))


def _rewrite_card(line: str, values: dict) -> tuple[str, set]:
    body, nl = (line[:-1], "\n") if line.endswith("\n") else (line, "")
    if body.endswith("\r"):
        body, nl = body[:-1], "\r" + nl
    done = set()
    if "," in body:  # free format: R name, value, R name, value
        parts = body.split(",")
        for k in range(0, len(parts) - 1, 2):
            typ, name = _type_and_name(parts[k])
            if name.lower() in values:
                parts[k + 1] = " " + _fit(values[name.lower()], typ, 20, name)
                done.add(name.lower())
        return ",".join(parts) + nl, done
    fields = [body[k : k + 10] for k in range(0, max(len(body), 10), 10)]
    for k in range(0, len(fields) - 1, 2):
        typ, name = _type_and_name(fields[k])
        if name.lower() in values:
            fields[k + 1] = _fit(values[name.lower()], typ, 10, name).rjust(10)
            done.add(name.lower())
    return "".join(fields).rstrip() + nl, done


def _type_and_name(field: str):
    f = field.strip()
    if len(f) > 1 and f[0].upper() in "RIC" and (f[1] == " " or len(f.split()) == 2):
        return f[0].upper(), f[1:].strip()
    if f[:1].upper() in "RIC" and len(f) > 1:
        return f[0].upper(), f[1:].strip()
    return "R", f


def _fit(value, typ: str, width: int, name: str) -> str:
    if typ == "C":
        s = str(value)
    elif isinstance(value, str):
        raise TemplateError(f"*PARAMETER {typ} {name}: {value!r} is not a number (a C card takes text)")
    elif typ == "I":
        if float(value) != int(float(value)):
            raise TemplateError(f"*PARAMETER I {name}: {value} is not an integer")
        s = str(int(float(value)))
    else:
        v = float(value)
        s = repr(v) if len(repr(v)) <= width else None  # exact when it fits, else the most digits that do
        for digits in range(width, 0, -1) if s is None else ():
            cand = f"{v:.{digits}g}"
            if len(cand) <= width:
                s = cand
                break
        if s is None:
            raise TemplateError(f"*PARAMETER {name}: {value} does not fit {width} characters")
    if len(s) > width:
        raise TemplateError(f"*PARAMETER {name}: {value} does not fit {width} characters")
    return s
