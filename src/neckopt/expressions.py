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
"""
from __future__ import annotations

import ast
import functools
import math

import numpy as np

SCALAR_FUNCTIONS = ("abs", "sqrt", "exp", "log", "log10", "sin", "cos", "tan", "atan2", "min", "max")
HISTORY_FUNCTIONS = ("integral", "derivative", "at", "initial", "final", "mean", "crossplot", "cfc")
_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call, ast.Name,
            ast.Constant, ast.Load, ast.operator, ast.unaryop, ast.boolop, ast.cmpop, ast.Attribute)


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
            if len(other.t) != len(self.t) or not np.allclose(other.t, self.t, rtol=0, atol=1e-12 * max(1.0, abs(self.t[-1]))):
                raise ExpressionError("histories of different time bases cannot be combined sample by sample")
            return other.y
        return float(other)

    def _new(self, y):
        return History(self.t, y)

    def __add__(self, o): return self._new(self.y + self._other(o))
    def __radd__(self, o): return self._new(self._other(o) + self.y)
    def __sub__(self, o): return self._new(self.y - self._other(o))
    def __rsub__(self, o): return self._new(self._other(o) - self.y)
    def __mul__(self, o): return self._new(self.y * self._other(o))
    def __rmul__(self, o): return self._new(self._other(o) * self.y)
    def __truediv__(self, o): return self._new(self.y / self._other(o))
    def __rtruediv__(self, o): return self._new(self._other(o) / self.y)
    def __pow__(self, o): return self._new(self.y ** self._other(o))
    def __neg__(self): return self._new(-self.y)
    def __pos__(self): return self
    def __abs__(self): return self._new(np.abs(self.y))


def _elementwise(fn):
    def f(x, *rest):
        if isinstance(x, History):
            return History(x.t, fn(x.y, *rest))
        return float(fn(float(x), *rest))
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
    "sqrt": _elementwise(np.sqrt), "exp": _elementwise(np.exp), "log": _elementwise(np.log),
    "log10": _elementwise(np.log10), "sin": _elementwise(np.sin), "cos": _elementwise(np.cos),
    "tan": _elementwise(np.tan), "atan2": lambda y, x: math.atan2(float(y), float(x)),
    "min": _min, "max": _max,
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
        try:
            tree = ast.parse(self.text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot read {self.text!r}: {exc.msg}") from None
        self.names: set[str] = set()
        self.tree = _Dotted().visit(tree).body
        called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}    # function names
        for node in ast.walk(tree):
            if not isinstance(node, _ALLOWED):
                raise ExpressionError(f"{self.text!r}: {type(node).__name__} is not allowed in an expression "
                                      "(numbers, names, arithmetic, comparisons, 'a if c else b' and functions)")
            if isinstance(node, ast.Attribute):
                raise ExpressionError(f"{self.text!r}: attribute access is not allowed (a dotted name is "
                                      "'case.response')")
            if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)) or \
                    isinstance(node, ast.Constant) and isinstance(node.value, bool):
                raise ExpressionError(f"{self.text!r}: only numbers are constants here, not {node.value!r}")
            if isinstance(node, ast.Call):
                if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                    what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                    raise ExpressionError(f"{self.text!r}: unknown function {what!r}; functions: "
                                          f"{', '.join(SCALAR_FUNCTIONS + HISTORY_FUNCTIONS)}")
            elif isinstance(node, ast.Name) and id(node) not in called:
                if "__" in node.id:
                    raise ExpressionError(f"{self.text!r}: the name {node.id!r} is not allowed")
                self.names.add(node.id)
        if known is not None:
            unknown = sorted(self.names - set(known))
            if unknown:
                raise ExpressionError(f"{self.text!r}: unknown name{'s' * (len(unknown) > 1)} {', '.join(unknown)}; "
                                      f"known: {', '.join(sorted(known)) or 'none'}")

    def kind(self, kinds: dict) -> str:
        """``"history"`` or ``"scalar"``: what the expression gives, from the kinds of its names."""
        return _kind(self.tree, kinds, self.text)

    def evaluate(self, values: dict):
        from simpleeval import SimpleEval
        missing = self.names - set(values)
        if missing:
            raise ExpressionError(f"{self.text!r}: no value for {', '.join(sorted(missing))}")
        ev = SimpleEval(functions=FUNCTIONS, names=values)
        try:
            out = ev.eval(self.text, previously_parsed=self.tree)
        except ExpressionError:
            raise
        except Exception as exc:          # a division by zero, a log of a negative number, ...
            raise ExpressionError(f"{self.text!r}: {type(exc).__name__}: {exc}") from None
        if isinstance(out, bool):
            return float(out)
        return out if isinstance(out, History) else float(out)

    def __repr__(self):
        return f"Expression({self.text!r})"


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
        return _kind(node.args[0], kinds, text) if node.args else "scalar"     # elementwise functions
    return "scalar"


class _Dotted(ast.NodeTransformer):
    """``case.response`` (an attribute of a plain name) becomes the one name ``"case.response"``."""

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name):
            return ast.copy_location(ast.Name(id=f"{node.value.id}.{node.attr}", ctx=ast.Load()), node)
        return self.generic_visit(node)


@functools.lru_cache(maxsize=4096)
def compiled(text: str) -> Expression:
    """The expression of ``text``, parsed and checked once."""
    return Expression(text)


def expression_order(exprs: dict) -> list:
    """The names of ``exprs`` (name -> Expression) so that each comes after those it reads;
    ``ValueError`` naming a cycle."""
    done, order, visiting = set(), [], set()

    def visit(n, chain):
        if n in done:
            return
        if n in visiting:
            raise ValueError(f"{' -> '.join(chain + [n])}: expressions that read each other")
        visiting.add(n)
        for m in sorted(exprs[n].names & set(exprs)):
            visit(m, chain + [n])
        visiting.discard(n)
        done.add(n)
        order.append(n)
    for n in exprs:
        visit(n, [])
    return order
