"""Surfaces ``z(x, y)`` given as expression strings, with exact gradients.

The text is parsed with :func:`ast.parse` and checked node by node against a
whitelist; it is never given to ``eval``, ``exec`` or ``compile``. The checked
tree is turned once into nested closures that run numpy on whole arrays and
carry forward-mode derivatives, so :meth:`ExpressionSurface.gradient` is exact.
"""

from __future__ import annotations

import ast
import math
import operator
import reprlib
from collections.abc import Callable
from typing import Any, NamedTuple, NoReturn

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ExpressionError, InvalidTypeError
from .protocol import coordinates

__all__ = ["ExpressionSurface"]

MAX_LENGTH = 10_000  # characters; bounds parse time and tree size
MAX_DEPTH = 200  # AST levels; keeps compiling and evaluating far from the recursion limit

# A derivative is an array, a float, or None meaning "structurally zero" (the
# subtree does not depend on that variable). Skipping None saves work and avoids
# 0 * inf = nan, e.g. d/dy of sqrt(x) at x = 0.
Dual = tuple[Any, Any, Any]  # (value, d/dx, d/dy)


class _Node(NamedTuple):
    value: Callable[[np.ndarray, np.ndarray], Any]
    dual: Callable[[np.ndarray, np.ndarray], Dual]
    const: float | None  # the value, when the subtree uses neither x nor y


def _add(p: Any, q: Any) -> Any:
    return q if p is None else p if q is None else p + q


def _sub(p: Any, q: Any) -> Any:
    return p if q is None else -q if p is None else p - q


def _scale(g: Any, d: Any) -> Any:
    return None if d is None else g * d


def _pick(cond: Any, p: Any, q: Any) -> Any:
    if p is None and q is None:
        return None
    return np.where(cond, 0.0 if p is None else p, 0.0 if q is None else q)


# name -> (function, derivative as a function of the argument u and the value v)
_UNARY: dict[str, tuple[Callable[[Any], Any], Callable[[Any, Any], Any]]] = {
    "exp": (np.exp, lambda u, v: v),
    "log": (np.log, lambda u, v: 1.0 / u),
    "log10": (np.log10, lambda u, v: 1.0 / (u * math.log(10.0))),
    "log2": (np.log2, lambda u, v: 1.0 / (u * math.log(2.0))),
    "sqrt": (np.sqrt, lambda u, v: 0.5 / v),
    "sin": (np.sin, lambda u, v: np.cos(u)),
    "cos": (np.cos, lambda u, v: -np.sin(u)),
    "tan": (np.tan, lambda u, v: 1.0 + v * v),
    "arcsin": (np.arcsin, lambda u, v: 1.0 / np.sqrt(1.0 - u * u)),
    "arccos": (np.arccos, lambda u, v: -1.0 / np.sqrt(1.0 - u * u)),
    "arctan": (np.arctan, lambda u, v: 1.0 / (1.0 + u * u)),
    "sinh": (np.sinh, lambda u, v: np.cosh(u)),
    "cosh": (np.cosh, lambda u, v: np.sinh(u)),
    "tanh": (np.tanh, lambda u, v: 1.0 - v * v),
    "abs": (np.abs, lambda u, v: np.sign(u)),  # sign(0) = 0 is a valid subgradient
}
_ALIASES = {"asin": "arcsin", "acos": "arccos", "atan": "arctan"}


def _hypot(a: Any, ax: Any, ay: Any, b: Any, bx: Any, by: Any) -> Dual:
    v = np.hypot(a, b)
    ga, gb = a / v, b / v
    return v, _add(_scale(ga, ax), _scale(gb, bx)), _add(_scale(ga, ay), _scale(gb, by))


def _arctan2(a: Any, ax: Any, ay: Any, b: Any, bx: Any, by: Any) -> Dual:
    r2 = a * a + b * b
    ga, gb = b / r2, -a / r2
    v = np.arctan2(a, b)
    return v, _add(_scale(ga, ax), _scale(gb, bx)), _add(_scale(ga, ay), _scale(gb, by))


def _minimum(a: Any, ax: Any, ay: Any, b: Any, bx: Any, by: Any) -> Dual:
    first = a <= b  # ties take the first argument's derivative
    return np.minimum(a, b), _pick(first, ax, bx), _pick(first, ay, by)


def _maximum(a: Any, ax: Any, ay: Any, b: Any, bx: Any, by: Any) -> Dual:
    first = a >= b
    return np.maximum(a, b), _pick(first, ax, bx), _pick(first, ay, by)


def _plus(u: Any, ux: Any, uy: Any, v: Any, vx: Any, vy: Any) -> Dual:
    return u + v, _add(ux, vx), _add(uy, vy)


def _minus(u: Any, ux: Any, uy: Any, v: Any, vx: Any, vy: Any) -> Dual:
    return u - v, _sub(ux, vx), _sub(uy, vy)


def _times(u: Any, ux: Any, uy: Any, v: Any, vx: Any, vy: Any) -> Dual:
    return u * v, _add(_scale(v, ux), _scale(u, vx)), _add(_scale(v, uy), _scale(u, vy))


def _divide(u: Any, ux: Any, uy: Any, v: Any, vx: Any, vy: Any) -> Dual:
    q = u / v  # (u/v)' = (u' - q v') / v
    tx, ty = _sub(ux, _scale(q, vx)), _sub(uy, _scale(q, vy))
    return q, None if tx is None else tx / v, None if ty is None else ty / v


_ARITH = {
    ast.Add: (operator.add, _plus),
    ast.Sub: (operator.sub, _minus),
    ast.Mult: (operator.mul, _times),
    ast.Div: (operator.truediv, _divide),
}
_BINARY: dict[str, tuple[Callable[[Any, Any], Any], Callable[..., Dual]]] = {
    "hypot": (np.hypot, _hypot),
    "arctan2": (np.arctan2, _arctan2),
    "minimum": (np.minimum, _minimum),
    "maximum": (np.maximum, _maximum),
}
_FUNCTIONS = sorted([*_UNARY, *_BINARY, *_ALIASES])
_CONSTANTS = {"pi": math.pi, "e": math.e}

_BAD_OPERATORS = {
    ast.Mod: "'%'",
    ast.FloorDiv: "'//'",
    ast.MatMult: "'@'",
    ast.LShift: "'<<'",
    ast.RShift: "'>>'",
    ast.BitOr: "'|'",
    ast.BitAnd: "'&'",
    ast.Not: "'not'",
    ast.Invert: "'~'",
}
_BAD_NODES = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscripting",
    ast.Lambda: "lambda",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a generator expression",
    ast.Compare: "comparison",
    ast.BoolOp: "'and'/'or'",
    ast.IfExp: "'if'/'else'",
    ast.List: "a list",
    ast.Tuple: "a tuple",
    ast.Set: "a set",
    ast.Dict: "a dict",
    ast.JoinedStr: "an f-string",
    ast.NamedExpr: "':='",
    ast.Starred: "unpacking",
    ast.Await: "'await'",
    ast.Yield: "'yield'",
    ast.YieldFrom: "'yield'",
    ast.Slice: "a slice",
}


def _show(expression: str) -> str:
    # Quote the user's text; cap it so a huge input does not flood the terminal.
    if len(expression) <= 80:
        return repr(expression)
    return f"{expression[:60]!r}... ({len(expression)} characters)"


def _const(c: float) -> _Node:
    # A numpy scalar, not a Python float, so 1/0 gives inf and (-8)**(1/3) nan
    # instead of raising ZeroDivisionError or returning a complex number.
    c = np.float64(c)
    return _Node(lambda x, y: c, lambda x, y: (c, None, None), float(c))


def _fold(node: _Node, *children: _Node) -> _Node:
    """Evaluate a subtree once, at construction, when it uses neither x nor y."""
    if all(child.const is not None for child in children):
        with np.errstate(all="ignore"):
            return _const(node.value(np.float64(0.0), np.float64(0.0)))
    return node


def _binary(f: Callable[[Any, Any], Any], rule: Callable[..., Dual], a: _Node, b: _Node) -> _Node:
    fa, fb, da, db = a.value, b.value, a.dual, b.dual
    return _fold(_Node(lambda x, y: f(fa(x, y), fb(x, y)), lambda x, y: rule(*da(x, y), *db(x, y)), None), a, b)


class _Compiler:
    """Validates an AST against the whitelist and turns it into closures."""

    def __init__(self, expression: str) -> None:
        self.expression = expression

    def fail(self, reason: str) -> ExpressionError:
        return ExpressionError(f"invalid surface expression {_show(self.expression)}: {reason}")

    def compile(self, node: ast.AST) -> _Node:
        if isinstance(node, ast.Constant):
            return self.constant(node.value)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.BinOp):
            return self.binop(node)
        if isinstance(node, ast.UnaryOp):
            return self.unaryop(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        what = _BAD_NODES.get(type(node), f"the syntax {type(node).__name__}")
        self.reject(f"{what} is not allowed")

    def reject(self, reason: str) -> NoReturn:
        raise self.fail(f"{reason}; use numbers, x, y, pi, e, + - * / ** and function calls such as exp(x)")

    def bad_operator(self, op: ast.AST) -> ExpressionError:
        return self.fail(
            f"operator {_BAD_OPERATORS.get(type(op), type(op).__name__)} is not allowed; allowed operators: + - * / **"
        )

    def constant(self, value: object) -> _Node:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            kind = {str: "a string", bytes: "a bytes literal", complex: "a complex number"}
            self.reject(f"{kind.get(type(value), f'the constant {value!r}')} is not allowed")
        try:
            return _const(float(value))
        except OverflowError:
            raise self.fail("an integer literal is too large for a float") from None

    def name(self, name: str) -> _Node:
        if name == "x":
            return _Node(lambda x, y: x, lambda x, y: (x, 1.0, None), None)
        if name == "y":
            return _Node(lambda x, y: y, lambda x, y: (y, None, 1.0), None)
        if name in _CONSTANTS:
            return _const(_CONSTANTS[name])
        if name in _FUNCTIONS:
            raise self.fail(f"'{name}' is a function; call it, e.g. {name}(x)")
        raise self.fail(f"unknown name '{name}'; allowed names: x, y, pi, e")

    def binop(self, node: ast.BinOp) -> _Node:
        if isinstance(node.op, ast.BitXor):
            raise self.fail("'^' is bitwise xor, use ** for powers")
        if type(node.op) in _BAD_OPERATORS:
            raise self.bad_operator(node.op)
        a, b = self.compile(node.left), self.compile(node.right)
        if isinstance(node.op, ast.Pow):
            return _fold(self.power(a, b), a, b)
        return _binary(*_ARITH[type(node.op)], a, b)

    @staticmethod
    def power(a: _Node, b: _Node) -> _Node:
        fa, fb, da, db = a.value, b.value, a.dual, b.dual
        value = lambda x, y: fa(x, y) ** fb(x, y)  # noqa: E731
        if b.const is not None:
            # Constant exponent: c a**(c-1) a' needs no log, so negative bases work.
            c = b.const
            if c == 0.0:
                return _Node(value, lambda x, y: (value(x, y), None, None), None)

            def dual_const(x: Any, y: Any) -> Dual:
                u, ux, uy = da(x, y)
                g = c * u ** (c - 1.0)
                return u**c, _scale(g, ux), _scale(g, uy)

            return _Node(value, dual_const, None)

        def dual(x: Any, y: Any) -> Dual:
            # d(u**v) = v u**(v-1) u' + u**v log(u) v'
            u, ux, uy = da(x, y)
            v, vx, vy = db(x, y)
            w = u**v
            gu = v * u ** (v - 1.0) if (ux is not None or uy is not None) else None
            gv = w * np.log(u)
            return w, _add(_scale(gu, ux), _scale(gv, vx)), _add(_scale(gu, uy), _scale(gv, vy))

        return _Node(value, dual, None)

    def unaryop(self, node: ast.UnaryOp) -> _Node:
        if not isinstance(node.op, (ast.UAdd, ast.USub)):
            raise self.bad_operator(node.op)
        a = self.compile(node.operand)
        if isinstance(node.op, ast.UAdd):
            return a
        fa, da = a.value, a.dual

        def dual(x: Any, y: Any) -> Dual:
            u, ux, uy = da(x, y)
            return -u, None if ux is None else -ux, None if uy is None else -uy

        return _fold(_Node(lambda x, y: -fa(x, y), dual, None), a)

    def call(self, node: ast.Call) -> _Node:
        if not isinstance(node.func, ast.Name):
            self.reject("only functions named directly may be called, e.g. exp(x)")
        name = _ALIASES.get(node.func.id, node.func.id)
        if name in ("x", "y", *_CONSTANTS):
            raise self.fail(f"'{name}' is not a function")
        if name not in _UNARY and name not in _BINARY:
            allowed = ", ".join(_FUNCTIONS)
            raise self.fail(f"unknown function '{name}'; allowed functions: {allowed}")
        if node.keywords:
            raise self.fail(f"keyword arguments are not allowed (in the call of {name})")
        if any(isinstance(arg, ast.Starred) for arg in node.args):
            raise self.fail(f"argument unpacking is not allowed (in the call of {name})")
        arity = 1 if name in _UNARY else 2
        if len(node.args) != arity:
            plural = "argument" if arity == 1 else "arguments"
            raise self.fail(f"{node.func.id}() takes {arity} {plural}, got {len(node.args)}")
        args = [self.compile(arg) for arg in node.args]
        if arity == 1:
            (a,) = args
            f, fprime = _UNARY[name]
            fa, da = a.value, a.dual

            def dual(x: Any, y: Any) -> Dual:
                u, ux, uy = da(x, y)
                v = f(u)
                g = fprime(u, v)
                return v, _scale(g, ux), _scale(g, uy)

            return _fold(_Node(lambda x, y: f(fa(x, y)), dual, None), a)
        return _binary(*_BINARY[name], *args)


class _ExpressionTypeError(ExpressionError, InvalidTypeError):
    """An expression that is not a str: an ExpressionError, and a TypeError as every wrong type is."""


def _parse(expression: object) -> _Node:
    """Check ``expression`` completely and return its compiled tree."""
    if not isinstance(expression, str):
        raise _ExpressionTypeError(
            f"invalid surface expression {reprlib.repr(expression)}: expected a str, got {type(expression).__name__}"
        )
    compiler = _Compiler(expression)
    if len(expression) > MAX_LENGTH:
        raise compiler.fail(f"longer than {MAX_LENGTH} characters")
    text = expression.lstrip()  # eval mode rejects leading blanks as an "indent"
    if not text.strip():
        raise compiler.fail("the expression is empty")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        line, col = exc.lineno or 1, exc.offset
        if col is None:
            where = ""
        elif col == 0 or (line == 1 and col > len(text)):  # Python reports 0 at end of input
            where = f" at the end of the expression (column {len(expression) + 1})"
        else:
            col += len(expression) - len(text) if line == 1 else 0
            where = f" at line {line}, column {col}" if "\n" in text else f" at column {col}"
        raise compiler.fail(f"syntax error{where}: {exc.msg}") from None
    except (RecursionError, MemoryError, ValueError):  # deep nesting, or null bytes
        raise compiler.fail("the expression is nested too deeply or cannot be parsed") from None
    # Measure depth iteratively so a deep tree cannot overflow the stack here.
    stack: list[tuple[ast.AST, int]] = [(tree.body, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise compiler.fail(f"nested more than {MAX_DEPTH} levels deep")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return compiler.compile(tree.body)


def _finish(v: Any, shape: tuple[int, ...], *inputs: np.ndarray) -> np.ndarray:
    """Return ``v`` as a fresh float64 array of ``shape`` (it may be a scalar or an input)."""
    if v is None:
        return np.zeros(shape)
    if isinstance(v, np.ndarray) and v.shape == shape and v.dtype == np.float64 and not any(v is a for a in inputs):
        return v
    return np.array(np.broadcast_to(np.asarray(v, dtype=np.float64), shape))


class ExpressionSurface:
    """A height surface ``z = f(x, y)`` written as an arithmetic expression.

    The expression is validated against a whitelist when the object is made and
    never evaluated as Python code. Allowed: int and float numbers, the names
    ``x``, ``y``, ``pi``, ``e``; the operators ``+ - * / **`` (``**`` is the
    power, ``^`` is rejected), unary ``+ -`` and parentheses; and calls, with
    positional arguments, of ``exp, log, log10, log2, sqrt, sin, cos, tan,
    arcsin, arccos, arctan, sinh, cosh, tanh, abs`` (one argument) and
    ``hypot, minimum, maximum, arctan2`` (two arguments), which mean the numpy
    functions of the same name. ``asin``, ``acos`` and ``atan`` are aliases of
    ``arcsin``, ``arccos`` and ``arctan``.

    Parameters
    ----------
    expression : str
        The formula, at most 10,000 characters and 200 levels deep.

    Raises
    ------
    ExpressionError
        If ``expression`` is not a str, is empty, is not valid syntax, or uses
        anything outside the whitelist. The message quotes the expression.
        For a value that is not a str the error is also an
        :class:`~rmdijkstra.errors.InvalidTypeError` (so a :class:`TypeError`).

    Notes
    -----
    :meth:`gradient` is exact: the expression is differentiated by forward-mode
    automatic differentiation. At kinks (``abs`` at 0, ``minimum``/``maximum``
    at ties, where the first argument wins) it returns a one-sided value.
    Values outside a function's domain give ``nan`` or ``inf`` without a
    warning; checking for them is up to the caller.

    Examples
    --------
    >>> s = ExpressionSurface("6*exp(-((x-5)**2+(y-6)**2)/5)")
    >>> float(s.height(5.0, 6.0))
    6.0
    >>> s.height([0.0, 5.0], [6.0, 6.0]).shape
    (2,)
    >>> gx, gy = ExpressionSurface("x**2*y").gradient(3.0, 2.0)
    >>> float(gx), float(gy)
    (12.0, 9.0)
    >>> ExpressionSurface("2^x")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rmdijkstra.errors.ExpressionError: invalid surface expression '2^x': '^' is bitwise xor, ...
    """

    def __init__(self, expression: str) -> None:
        self._root = _parse(expression)
        self._expression = expression

    @property
    def expression(self) -> str:
        """Str : The expression text as given."""
        return self._expression

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Evaluate the surface height.

        Parameters
        ----------
        x, y : array_like of float
            Plane coordinates; their shapes must broadcast together.

        Returns
        -------
        numpy.ndarray of float64, shape ``np.broadcast_shapes(shape(x), shape(y))``
            ``z(x, y)``; a new array, possibly holding ``nan`` or ``inf``.
        """
        xa, ya, shape = coordinates(x, y)
        with np.errstate(all="ignore"):
            v = self._root.value(xa, ya)
        return _finish(v, shape, xa, ya)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate the exact gradient of the height.

        Parameters
        ----------
        x, y : array_like of float
            Plane coordinates; their shapes must broadcast together.

        Returns
        -------
        dzdx, dzdy : numpy.ndarray of float64, shape ``np.broadcast_shapes(shape(x), shape(y))``
            The partial derivatives ``dz/dx`` and ``dz/dy``; new arrays.
        """
        xa, ya, shape = coordinates(x, y)
        with np.errstate(all="ignore"):
            _, dx, dy = self._root.dual(xa, ya)
        gx = _finish(dx, shape, xa, ya)
        gy = _finish(dy, shape, xa, ya, gx)
        return gx, gy

    def __repr__(self) -> str:
        return f"ExpressionSurface({self._expression!r})"

    def __reduce__(self) -> tuple[type, tuple[str]]:
        # The compiled closures cannot be pickled; rebuild them from the text.
        return (type(self), (self._expression,))
