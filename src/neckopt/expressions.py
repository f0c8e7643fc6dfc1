"""The expression language of study files: derived responses, composites, constraints and
dependent variables (LS-OPT's mathematical expressions).

An expression is one Python-syntax expression: numbers, names, arithmetic (``+ - * / ** %``),
comparisons, ``and/or/not``, the conditional ``a if c else b``, and calls of the functions below.
Names are parameters, constants, dependent variables, responses and composites, a response of a
load case written ``case.response``.  Parsing and evaluation are simpleeval's (a well-kept safe
evaluator); before that, the tree is checked against a whitelist — no attribute access (a dotted
name is a case's response, nothing else), no subscripts, no comprehensions, no lambdas, no
imports, only the listed functions — so an expression can only compute.

History functions (a history is a curve ``(t, y)``): ``max(h)``, ``min(h)``, ``integral(h)``
(trapezoidal), ``derivative(h)`` (a history, central differences), ``at(h, t)`` (linear
interpolation), ``initial(h)``, ``final(h)``, ``mean(h)``, ``crossplot(x, y)`` (the history of
``y`` against ``x``: a force–displacement curve from two histories of one time base), ``cfc(h,
class)`` (SAE J211 filtering, e.g. ``cfc(a_head, 60)``); histories of one time base add,
subtract, multiply and divide sample by sample, and with numbers.

An expression is a total function: numbers are floats (an integer is read as one, so no power or
product grows an integer of millions of digits, and every operation costs the same), an
expression is at most :data:`MAX_LENGTH` characters long and nests at most :data:`MAX_DEPTH`
levels deep, and every failure — a division by zero, a square root of a negative number, a
result that is not finite, text where a number belongs — is an :class:`ExpressionError` that
names the expression and the values it read.
"""

from __future__ import annotations

import ast
import functools
import math
import numbers
import operator
import threading

import numpy as np

SCALAR_FUNCTIONS = ("abs", "sqrt", "exp", "log", "log10", "sin", "cos", "tan", "atan2", "min", "max")
HISTORY_FUNCTIONS = ("integral", "derivative", "at", "initial", "final", "mean", "crossplot", "cfc")
_ALLOWED = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.BoolOp,
    ast.Compare,
    ast.IfExp,
    ast.Call,
    ast.Name,
    ast.Constant,
    ast.Load,
    ast.boolop,
    ast.Attribute,
)
_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//", ast.Mod: "%", ast.Pow: "**"}
_UNARY = {ast.USub: "-", ast.UAdd: "+", ast.Not: "not"}
_COMPARE = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}
MAX_LENGTH = 10_000  # characters of one expression
MAX_DEPTH = 100  # levels of nesting: a sum of 100 terms, or 99 signs before a name


class ExpressionError(ValueError):
    """An expression that cannot be read, names something unknown, or cannot be evaluated."""


class History:
    """A curve ``y(t)`` inside an expression; arithmetic sample by sample with numbers and with
    histories of the same time base."""

    __slots__ = ("t", "y")

    def __init__(self, t, y):
        self.t, self.y = np.asarray(t, float), np.asarray(y, float)

    def _other(self, other):
        if isinstance(other, History):
            same = len(other.t) == len(self.t) and np.allclose(
                other.t, self.t, rtol=0, atol=1e-12 * max(1.0, abs(self.t[-1]))
            )
            if not same:
                raise ExpressionError("histories of different time bases cannot be combined sample by sample")
            return other.y
        return float(other)

    def _new(self, y):
        return History(self.t, y)

    def __add__(self, o):
        return self._new(self.y + self._other(o))

    def __radd__(self, o):
        return self._new(self._other(o) + self.y)

    def __sub__(self, o):
        return self._new(self.y - self._other(o))

    def __rsub__(self, o):
        return self._new(self._other(o) - self.y)

    def __mul__(self, o):
        return self._new(self.y * self._other(o))

    def __rmul__(self, o):
        return self._new(self._other(o) * self.y)

    def __truediv__(self, o):
        return self._new(self.y / self._other(o))

    def __rtruediv__(self, o):
        return self._new(self._other(o) / self.y)

    def __pow__(self, o):
        return self._new(self.y ** self._other(o))

    def __neg__(self):
        return self._new(-self.y)

    def __pos__(self):
        return self

    def __abs__(self):
        return self._new(np.abs(self.y))

    def __bool__(self):
        raise ExpressionError("a history is neither true nor false; test a number taken from it, e.g. max(h) > 1")


def _elementwise(fn, scalar):
    """``fn`` (numpy) sample by sample on a history, ``scalar`` (math: a domain error is an
    error, not a NaN) on a number."""

    def f(x, *rest):
        if isinstance(x, History):
            return History(x.t, fn(x.y, *rest))
        return float(scalar(float(x), *rest))

    return f


def _max(*args):
    if len(args) == 1 and isinstance(args[0], History):
        return float(np.max(args[0].y))
    return float(max(_scalars(args, "max")))


def _min(*args):
    if len(args) == 1 and isinstance(args[0], History):
        return float(np.min(args[0].y))
    return float(min(_scalars(args, "min")))


def _scalars(args, name):
    if any(isinstance(a, History) for a in args):
        raise ExpressionError(f"{name}() takes one history, or numbers")
    return [float(a) for a in args]


def _history(h, name) -> History:
    if not isinstance(h, History):
        raise ExpressionError(f"{name}() takes a history; got a number")
    return h


def _at(h, t):
    h = _history(h, "at")
    if not h.t[0] <= float(t) <= h.t[-1]:
        raise ExpressionError(f"at(): t = {float(t):g} s is outside the history ({h.t[0]:g} to {h.t[-1]:g} s)")
    return float(np.interp(float(t), h.t, h.y))


def _crossplot(x, y):
    """``y`` against ``x`` (LS-OPT's crossplot): a history whose abscissa is the values of ``x``."""
    x, y = _history(x, "crossplot"), _history(y, "crossplot")
    if len(x.t) != len(y.t) or not np.allclose(x.t, y.t):
        raise ExpressionError("crossplot(x, y) needs two histories of one time base")
    return History(x.y, y.y)


def _cfc(h, cfc_class):
    from .metrics import cfc_filter

    h = _history(h, "cfc")
    dt = float(np.mean(np.diff(h.t)))
    return History(h.t, cfc_filter(h.y, dt, float(cfc_class)))


FUNCTIONS = {
    "abs": lambda x: abs(x) if isinstance(x, History) else abs(float(x)),
    "sqrt": _elementwise(np.sqrt, math.sqrt),
    "exp": _elementwise(np.exp, math.exp),
    "log": _elementwise(np.log, math.log),
    "log10": _elementwise(np.log10, math.log10),
    "sin": _elementwise(np.sin, math.sin),
    "cos": _elementwise(np.cos, math.cos),
    "tan": _elementwise(np.tan, math.tan),
    "atan2": lambda y, x: math.atan2(float(y), float(x)),
    "min": _min,
    "max": _max,
    "integral": lambda h: float(np.trapezoid(_history(h, "integral").y, h.t)),
    "derivative": lambda h: History(_history(h, "derivative").t, np.gradient(h.y, h.t)),
    "at": _at,
    "initial": lambda h: float(_history(h, "initial").y[0]),
    "final": lambda h: float(_history(h, "final").y[-1]),
    "mean": lambda h: float(np.trapezoid(_history(h, "mean").y, h.t) / (h.t[-1] - h.t[0])),
    "crossplot": _crossplot,
    "cfc": _cfc,
}


class Expression:
    """A checked expression: ``names`` it reads; ``evaluate(values)`` with ``values[name]`` a
    number or a :class:`History`."""

    def __init__(self, text: str, known=None):
        self.text = str(text)
        self._quoted = q = _short(self.text, 200)

        def refused(message):
            return ExpressionError(f"{q}: {message}")

        if len(self.text) > MAX_LENGTH:
            raise ExpressionError(
                f"{_short(self.text)}: {len(self.text)} characters; an expression is at "
                f"most {MAX_LENGTH} (split it into composites or dependent variables)"
            )
        try:
            tree = ast.parse(self.text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot read {_short(self.text)}: {exc.msg}") from None
        except (RecursionError, MemoryError):
            raise ExpressionError(
                f"cannot read {_short(self.text)}: it nests too deep (at most {MAX_DEPTH} levels)"
            ) from None
        except ValueError as exc:  # a NUL character
            raise ExpressionError(f"cannot read {_short(self.text)}: {exc}") from None
        _check_depth(tree, self.text)
        called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}  # function names
        for node in ast.walk(tree):
            if isinstance(node, (ast.operator, ast.unaryop, ast.cmpop)):
                if type(node) not in {**_BINARY, **_UNARY, **_COMPARE}:
                    raise refused(
                        f"the operator {_symbol(node)} is not allowed (arithmetic + - * / // % **, "
                        "comparisons, and, or, not)"
                    )
                continue
            if not isinstance(node, _ALLOWED):
                raise refused(
                    f"{type(node).__name__} is not allowed in an expression (numbers, names, "
                    "arithmetic, comparisons, 'a if c else b' and functions)"
                )
            if isinstance(node, ast.Attribute) and not isinstance(node.value, ast.Name):
                raise refused("attribute access is not allowed (a dotted name is 'case.response')")
            if (
                isinstance(node, ast.Constant)
                and not isinstance(node.value, (int, float))
                or isinstance(node, ast.Constant)
                and isinstance(node.value, bool)
            ):
                raise refused(f"only numbers are constants here, not {node.value!r}")
            if isinstance(node, ast.Constant) and not _finite_number(node.value):
                raise refused(f"the number {_short(str(node.value), 40)} is not a finite float (at most about 1.8e308)")
            if isinstance(node, ast.Call):
                if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                    what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                    raise refused(
                        f"unknown function {what!r}; functions: {', '.join(SCALAR_FUNCTIONS + HISTORY_FUNCTIONS)}"
                    )
            elif isinstance(node, ast.Name) and id(node) not in called and "__" in node.id:
                raise refused(f"the name {node.id!r} is not allowed")
        self.tree = _Prepared().visit(tree).body  # dotted names joined, integers made floats
        called = {id(n.func) for n in ast.walk(self.tree) if isinstance(n, ast.Call)}
        self.names: set[str] = {n.id for n in ast.walk(self.tree) if isinstance(n, ast.Name) and id(n) not in called}
        if any("__" in n for n in self.names):
            raise refused(f"the name {min(n for n in self.names if '__' in n)!r} is not allowed")
        _check_constant_parts(self.tree, q)
        if known is not None:
            unknown = sorted(self.names - set(known))
            if unknown:
                raise refused(
                    f"unknown name{'s' * (len(unknown) > 1)} {', '.join(unknown)}; "
                    f"known: {', '.join(sorted(known)) or 'none'}"
                )

    def kind(self, kinds: dict) -> str:
        """``"history"`` or ``"scalar"``: what the expression gives, from the kinds of its names."""
        return _kind(self.tree, kinds, self.text)

    def evaluate(self, values: dict):
        """The value for ``values`` (a float or a :class:`History` with finite samples); every
        failure an :class:`ExpressionError` naming the expression and the values it read."""
        missing = self.names - set(values)
        if missing:
            raise ExpressionError(f"{self._quoted}: no value for {', '.join(sorted(missing))}")
        env = {n: values[n] for n in self.names}
        try:
            env = {n: _operand(v, n) for n, v in env.items()}
            ev = _evaluator()
            ev.names = env
            if not any(type(v) is History for v in env.values()):
                return _result(ev.eval(self.text, previously_parsed=self.tree))
            with np.errstate(all="ignore"):  # non-finite samples are found and named
                return _result(ev.eval(self.text, previously_parsed=self.tree))
        except ExpressionError as exc:
            raise ExpressionError(f"{self._quoted}: {exc}{_reading(env)}") from None
        except Exception as exc:  # an argument of the wrong kind, a wrong number of them, ...
            raise ExpressionError(f"{self._quoted}: {type(exc).__name__}: {exc}{_reading(env)}") from None

    def __repr__(self):
        return f"Expression({self.text!r})"


def _short(text: str, n: int = 60) -> str:
    return repr(text if len(text) <= n else text[:n] + "...")


def _symbol(node) -> str:
    return {
        ast.LShift: "<<",
        ast.RShift: ">>",
        ast.BitAnd: "&",
        ast.BitOr: "|",
        ast.BitXor: "^",
        ast.MatMult: "@",
        ast.Invert: "~",
        ast.In: "in",
        ast.NotIn: "not in",
        ast.Is: "is",
        ast.IsNot: "is not",
    }.get(type(node), type(node).__name__)


def _check_depth(tree, text):
    """:data:`MAX_DEPTH` levels at most (the evaluation recurses once per level)."""
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        depth += isinstance(node, ast.expr)
        if depth > MAX_DEPTH:
            raise ExpressionError(
                f"{_short(text)}: nests deeper than {MAX_DEPTH} levels (a chain of more "
                f"than {MAX_DEPTH} terms or signs); split it into composites or dependent "
                "variables"
            )
        stack.extend((child, depth) for child in ast.iter_child_nodes(node))


def _check_constant_parts(tree, quoted):
    """Each largest part that reads no name (``10**400``, ``1/0``, ``sqrt(-1)``) evaluated once:
    one that fails would fail at every point, so it is an error of the study file."""
    names = {}  # id(node) -> the node's part reads a name
    order, stack = [], [tree]
    while stack:
        node = stack.pop()
        order.append(node)
        stack.extend(ast.iter_child_nodes(node))
    functions = {id(n.func) for n in order if isinstance(n, ast.Call)}
    for node in reversed(order):  # children before parents
        names[id(node)] = (
            isinstance(node, ast.Name)
            and id(node) not in functions
            or any(names[id(c)] for c in ast.iter_child_nodes(node))
        )
    stack = [tree]
    while stack:
        node = stack.pop()
        if names[id(node)]:
            stack.extend(c for c in ast.iter_child_nodes(node) if isinstance(c, ast.expr))
        elif not isinstance(node, (ast.Constant, ast.Name)):
            ev = _evaluator()
            ev.names = {}
            try:
                _result(ev.eval("", previously_parsed=node))
            except ExpressionError as exc:
                raise ExpressionError(f"{quoted}: {exc}") from None
            except Exception as exc:
                raise ExpressionError(f"{quoted}: {type(exc).__name__}: {exc}") from None


def _finite_number(v) -> bool:
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _operand(v, name=None):
    """``v`` as an expression computes with it: a float or a :class:`History`."""
    t = type(v)
    if t is float and v - v == 0.0:  # finite (inf - inf and NaN - NaN are NaN)
        return v
    if t is History:
        return v
    if isinstance(v, (bool, np.bool_, numbers.Real)) and not isinstance(v, str):
        try:
            out = float(v)
        except OverflowError:
            out = math.inf
        if not math.isfinite(out):
            shown = f"{name} = " if name else ""
            raise ExpressionError(f"{shown}{_short(str(v), 40)} is not a finite number")
        return out
    what = f"{name} is " if name else ""
    kind = "text" if isinstance(v, str) else type(v).__name__
    raise ExpressionError(f"{what}{kind} ({_short(str(v), 40)}), not a number: expressions compute with numbers")


def _show(v) -> str:
    if isinstance(v, History):
        return f"a history of {len(v.t)} samples"
    return f"{v:.6g}" if isinstance(v, float) else _short(str(v), 40)


def _reading(env) -> str:
    """`` (with a = 1, h = a history of 11 samples)``: the values an expression read."""
    if not env:
        return ""
    shown = [f"{n} = {_show(env[n])}" for n in sorted(env)[:8]]
    return f" (with {', '.join(shown)}{', ...' if len(env) > 8 else ''})"


def _checked(out, what):
    """``out`` if it is a finite float or a history of finite samples, else an ExpressionError
    saying ``what()`` gave it."""
    if isinstance(out, History):
        bad = ~np.isfinite(out.y)
        if bad.any():
            raise ExpressionError(
                f"{what()} gives non-finite values at {int(bad.sum())} of {len(bad)} "
                f"samples (the first at t = {out.t[np.argmax(bad)]:g})"
            )
        return out
    if isinstance(out, (bool, np.bool_)):
        return float(out)
    if isinstance(out, complex):
        raise ExpressionError(f"{what()} is not a real number")
    out = float(out)
    if not math.isfinite(out):
        raise ExpressionError(f"{what()} is not finite ({out})")
    return out


def _result(out):
    if isinstance(out, (History, bool, np.bool_, float, int)):
        return _checked(_operand(out) if not isinstance(out, History) else out, lambda: "the result")
    raise ExpressionError(f"gives {type(out).__name__} ({_short(str(out), 40)}), not a number or a history")


def _binary(symbol, fn):
    def apply(a, b):
        a, b = _operand(a), _operand(b)
        try:
            out = fn(a, b)
        except ArithmeticError as exc:  # a division by zero, a power that overflows
            raise ExpressionError(f"{_term(a)} {symbol} {_term(b)}: {type(exc).__name__}: {exc}") from None
        if type(out) is float and out - out == 0.0:
            return out
        return _checked(out, lambda: f"{_term(a)} {symbol} {_term(b)}")

    return apply


def _term(v) -> str:
    """``v`` shown as an operand (a negative number in parentheses)."""
    return f"({_show(v)})" if isinstance(v, float) and v < 0 else _show(v)


def _compare(fn):
    def apply(a, b):
        a, b = _operand(a), _operand(b)
        if isinstance(a, History) or isinstance(b, History):
            raise ExpressionError("a history cannot be compared; compare a number taken from it, e.g. max(h) > 1")
        return fn(a, b)

    return apply


def _unary(symbol, fn):
    def apply(a):
        a = _operand(a)
        return fn(a) if symbol == "not" else _checked(fn(a), lambda: f"{symbol}{_show(a)}")

    return apply


_FN = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
    ast.Not: operator.not_,
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_OPERATORS = {
    **{op: _binary(sym, _FN[op]) for op, sym in _BINARY.items()},
    **{op: _unary(sym, _FN[op]) for op, sym in _UNARY.items()},
    **{op: _compare(_FN[op]) for op in _COMPARE},
}


def _function(name, fn):
    def call(*args):
        args = [_operand(a) for a in args]

        def what():
            return f"{name}({', '.join(map(_show, args))})"

        try:
            out = fn(*args)
        except ExpressionError as exc:
            raise ExpressionError(f"{what()}: {exc}") from None
        except ValueError as exc:  # math: a square root of a negative number, ...
            raise ExpressionError(f"{what()}: {exc}") from None
        except (ArithmeticError, TypeError) as exc:
            raise ExpressionError(f"{what()}: {type(exc).__name__}: {exc}") from None
        if type(out) is float and out - out == 0.0:
            return out
        return _checked(out, what)

    return call


_CHECKED = {name: _function(name, fn) for name, fn in FUNCTIONS.items()}
_LOCAL = threading.local()


def _evaluator():
    """simpleeval's evaluator with the checked operators and functions, one per thread (made
    once: making one costs as much as evaluating a short expression)."""
    ev = getattr(_LOCAL, "ev", None)
    if ev is None:
        from simpleeval import SimpleEval

        ev = _LOCAL.ev = SimpleEval(operators=_OPERATORS, functions=_CHECKED, names={})
    return ev


_TO_SCALAR = {"integral", "at", "initial", "final", "mean", "atan2"}
_TO_HISTORY = {"derivative", "crossplot", "cfc"}


def _kind(node, kinds, text) -> str:
    if isinstance(node, ast.Name):
        return kinds.get(node.id, "scalar")
    if isinstance(node, ast.Constant) or isinstance(node, (ast.Compare, ast.BoolOp)):
        return "scalar"
    if isinstance(node, ast.UnaryOp):
        return _kind(node.operand, kinds, text)
    if isinstance(node, ast.BinOp):
        return "history" if "history" in (_kind(node.left, kinds, text), _kind(node.right, kinds, text)) else "scalar"
    if isinstance(node, ast.IfExp):
        a, b = _kind(node.body, kinds, text), _kind(node.orelse, kinds, text)
        if a != b:
            raise ExpressionError(f"{text!r}: the two branches of 'a if c else b' give a {a} and a {b}")
        return a
    if isinstance(node, ast.Call):
        name = node.func.id
        if name in _TO_SCALAR or name in ("min", "max"):
            return "scalar"
        if name in _TO_HISTORY:
            return "history"
        return _kind(node.args[0], kinds, text) if node.args else "scalar"  # elementwise functions
    return "scalar"


class _Prepared(ast.NodeTransformer):
    """``case.response`` (an attribute of a plain name) becomes the one name ``"case.response"``;
    an integer constant becomes a float."""

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name):
            return ast.copy_location(ast.Name(id=f"{node.value.id}.{node.attr}", ctx=ast.Load()), node)
        return self.generic_visit(node)

    def visit_Constant(self, node):
        return ast.copy_location(ast.Constant(float(node.value)), node)


@functools.lru_cache(maxsize=4096)
def compiled(text: str) -> Expression:
    """The expression of ``text``, parsed and checked once."""
    return Expression(text)


def expression_order(exprs: dict) -> list:
    """The names of ``exprs`` (name -> Expression) so that each comes after those it reads;
    ``ValueError`` naming a cycle."""
    done, order = set(), []
    for root in exprs:
        if root in done:
            continue
        chain, on_chain = [(root, iter(sorted(exprs[root].names & set(exprs))))], {root}
        while chain:
            name, reads = chain[-1]
            m = next(reads, None)
            if m is None:
                chain.pop()
                on_chain.discard(name)
                done.add(name)
                order.append(name)
            elif m in on_chain:
                cycle = " -> ".join([n for n, _ in chain] + [m])
                raise ValueError(f"{cycle}: expressions that read each other")
            elif m not in done:
                chain.append((m, iter(sorted(exprs[m].names & set(exprs)))))
                on_chain.add(m)
    return order
