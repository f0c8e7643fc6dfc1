"""Imports run one way, from the command line down to the leaves (docs/architecture.md, the data
flow): a test that walks every import of ``src/neckopt/`` (lazy ones inside functions too) and fails
on an edge back up, or on two modules that import each other through any chain."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "neckopt"

#: stage of a module (the first matching prefix); a module may import its own stage and below
STAGES = [
    (
        0,
        (
            "errors",
            "fileio",
            "registry",
            "placeholders",
            "space",
            "terms",
            "metrics",
            "expressions",
            "examples",
            "labels",
            "progress",
            "starters",
            "unread",
            "__init__",
        ),
    ),
    (1, ("surrogate", "doe", "optimize", "evaluators", "execution", "headneck", "responses", "probabilistic")),
    (2, ("objectives",)),
    (3, ("study",)),
    (4, ("store",)),
    (5, ("strategy",)),
    (6, ("results", "analysis")),
    (7, ("report", "export")),
    (8, ("api", "bench", "cli", "__main__")),
]
TOP = {"__init__", "__main__"}  # the package's face imports the API; a module imports only its __version__

#: the seams: a plug-in axis' base (its ABC and registry), importable from any stage; they
#: themselves import only stage 0 and other seams
SEAMS = {
    "surrogate.base",
    "doe.base",
    "optimize.base",
    "objectives.base",
    "execution.base",
    "evaluators.base",
    "strategy.base",
    "evaluators.readers",
}

#: edges named in the house issue, whatever the stages say
FORBIDDEN = [
    ("analysis", "strategy"),
    ("strategy", "results"),
    ("surrogate.base", "surrogate.polynomial"),
    ("surrogate.base", "surrogate.kriging"),
    ("surrogate.base", "surrogate.rbf"),
    ("surrogate.base", "surrogate.neural"),
    ("headneck", "optimize"),
    ("headneck", "strategy"),
    ("headneck", "surrogate"),
    ("optimize", "headneck"),
    ("strategy", "headneck"),
]
PHYSICS_ADAPTER = "headneck.evaluator"  # the one headneck module that meets the evaluator protocol


def _modules():
    for p in sorted(PACKAGE.rglob("*.py")):
        rel = p.relative_to(PACKAGE).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        yield ".".join(parts) or "__init__", p, rel.name == "__init__"


def _imports(name, path, is_package):
    """The neckopt modules ``path`` imports, as dotted names under the package."""
    package = name if is_package else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("neckopt."):
                    yield a.name[len("neckopt.") :]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".") if package and package != "__init__" else []
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("neckopt"):
                target = node.module[len("neckopt") :].lstrip(".")
            else:
                continue
            if node.module is None:  # from . import x, y
                for a in node.names:
                    yield f"{target}.{a.name}" if target else a.name
            else:
                yield target


def _stage(module):
    if module in SEAMS:
        return 0
    top = module.split(".")[0]
    top = "__init__" if not top or top.startswith("__") else top  # the package itself (__version__)
    return next(s for s, tops in STAGES if top in tops)


def _under(module, prefix):
    return module == prefix or module.startswith(prefix + ".")


def test_no_import_goes_back_up_the_data_flow():
    bad = []
    for name, path, is_package in _modules():
        for target in set(_imports(name, path, is_package)):
            if not target or _under(name, target) or _under(target, name.split(".")[0]):
                continue  # within its own stage folder
            if (8 if name in TOP else _stage(name)) < _stage(target) or (name in SEAMS and _stage(target) > 0):
                bad.append(f"{name} -> {target}")
            if any(_under(name, a) and _under(target, b) for a, b in FORBIDDEN):
                bad.append(f"{name} -> {target} (named in the house issue)")
            if _under(name, "headneck") and name != PHYSICS_ADAPTER and _under(target, "evaluators"):
                bad.append(f"{name} -> {target} (the physics meets the evaluator protocol only in {PHYSICS_ADAPTER})")
    assert not bad, "\n".join(sorted(set(bad)))


def test_the_walk_sees_lazy_and_relative_imports():
    """The test above can fail: it finds a relative import made inside a function."""
    found = set(_imports("api", PACKAGE / "api.py", False))
    assert {"strategy", "report", "store"} <= found
    assert "surrogate" in set(_imports("analysis", PACKAGE / "analysis" / "__init__.py", True))


def _graph():
    """``{module: modules it imports}``, every edge resolved to a module of the package (``from .x
    import name`` to ``x``, ``from . import sub`` to ``sub``).  A function-level import is an edge
    like a module-level one: it hides a circle from Python's loader, not from the reader, and both
    circles the house issue found went through lazy imports.  An import of the package root (its
    ``__version__``) is no edge: the root holds only that and names it loads from ``api`` on use."""
    known = {name: (path, is_package) for name, path, is_package in _modules()}
    graph = {}
    for name, (path, is_package) in known.items():
        graph[name] = set()
        for target in _imports(name, path, is_package):
            while target and target not in known:  # an attribute of a module: the module
                target = target.rpartition(".")[0]
            if target and target != name:
                graph[name].add(target)
    return graph


def _circles(graph):
    """The strongly connected components of more than one module (Tarjan 1972), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on_stack.discard(component[-1])
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_no_two_modules_import_each_other_through_any_chain():
    graph = _graph()
    circles = _circles(graph)
    assert not circles, "\n".join(
        " <-> ".join(c) + ": " + "; ".join(f"{a} -> {b}" for a in c for b in sorted(graph[a]) if b in c)
        for c in circles
    )


def test_the_circle_search_finds_a_circle_through_a_chain_and_ignores_a_tree():
    """The test above can fail: a three-module circle is found beside modules outside it."""
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}) == [["a", "b", "c"]]
    assert _circles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
    assert "headneck.joints" in _graph()["headneck.model"]  # ``from . import joints`` resolves


def test_a_script_run_from_the_clone_imports_the_installed_package_not_a_folder_beside_it():
    """The package lives under ``src/`` (the src layout): Python's current folder at the clone's
    root holds no ``neckopt/`` to shadow the install."""
    import subprocess
    import sys

    root = PACKAGE.parents[1]
    assert not (root / "neckopt").exists()
    r = subprocess.run(
        [sys.executable, "-c", "import neckopt; print(neckopt.__file__)"],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0 and Path(r.stdout.strip()).resolve() == (PACKAGE / "__init__.py").resolve(), r.stderr
