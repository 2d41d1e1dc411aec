"""Tests of rmdijkstra.surfaces.expression: safe parsing, values, exact gradients."""

from __future__ import annotations

import ast
import doctest
import inspect
import pickle
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rmdijkstra.errors import ExpressionError, InvalidTypeError, InvalidValueError
from rmdijkstra.surfaces import expression as expression_module
from rmdijkstra.surfaces.expression import ExpressionSurface

ONE_PEAK = "6*exp(-((x-5)**2+(y-6)**2)/5)"
THREE_PEAKS = "8*exp(-((x-3)**2+(y-2)**2)/2) + 9*exp(-((x-7)**2+(y-3)**2)/2) + 8*exp(-((x-6)**2+(y-8)**2)/2)"
TRIG = "sin(x)*cos(y) + 0.5*tanh(x - y) + sqrt(x**2 + 1) + log(y + 10) + abs(x - 1) + hypot(x, y)/3"

RNG = np.random.default_rng(12345)
GRID_X, GRID_Y = np.meshgrid(np.linspace(0.0, 10.0, 41), np.linspace(0.0, 10.0, 37))


def one_peak(x, y):
    return 6 * np.exp(-((x - 5) ** 2 + (y - 6) ** 2) / 5)


def three_peaks(x, y):
    return (
        8 * np.exp(-((x - 3) ** 2 + (y - 2) ** 2) / 2)
        + 9 * np.exp(-((x - 7) ** 2 + (y - 3) ** 2) / 2)
        + 8 * np.exp(-((x - 6) ** 2 + (y - 8) ** 2) / 2)
    )


def trig(x, y):
    return (
        np.sin(x) * np.cos(y)
        + 0.5 * np.tanh(x - y)
        + np.sqrt(x**2 + 1)
        + np.log(y + 10)
        + np.abs(x - 1)
        + np.hypot(x, y) / 3
    )


def central_difference(surface, x, y, h=1e-6):
    """(dz/dx, dz/dy) by central differences with a step relative to |x|, |y|."""
    hx, hy = h * np.maximum(1.0, np.abs(x)), h * np.maximum(1.0, np.abs(y))
    dx = (surface.height(x + hx, y) - surface.height(x - hx, y)) / (2 * hx)
    dy = (surface.height(x, y + hy) - surface.height(x, y - hy)) / (2 * hy)
    return dx, dy


# ---------------------------------------------------------------- heights


@pytest.mark.parametrize(("text", "formula"), [(ONE_PEAK, one_peak), (THREE_PEAKS, three_peaks), (TRIG, trig)])
def test_height_matches_numpy_formula(text, formula):
    surface = ExpressionSurface(text)
    z = surface.height(GRID_X, GRID_Y)
    assert z.dtype == np.float64
    np.testing.assert_allclose(z, formula(GRID_X, GRID_Y), rtol=1e-14, atol=0)


def test_one_peak_top_and_constants():
    assert ExpressionSurface(ONE_PEAK).height(5.0, 6.0) == 6.0
    np.testing.assert_allclose(ExpressionSurface("pi + e + 2*x").height(1.0, 0.0), np.pi + np.e + 2.0, rtol=1e-15)
    assert ExpressionSurface("2**-1 + 1e3 + 0x10 + 1_000").height(0, 0) == 0.5 + 1000 + 16 + 1000


def test_operator_precedence_follows_python():
    s = ExpressionSurface("-x**2 + 2**3**2 - 8/4/2")
    assert s.height(3.0, 0.0) == -9.0 + 512.0 - 1.0


def test_aliases_match_numpy_names():
    x = np.linspace(-0.9, 0.9, 19)
    for alias, name in [("asin", "arcsin"), ("acos", "arccos"), ("atan", "arctan")]:
        np.testing.assert_array_equal(
            ExpressionSurface(f"{alias}(x)").height(x, 0.0), ExpressionSurface(f"{name}(x)").height(x, 0.0)
        )


def test_constant_subexpressions_with_bad_values_give_nonfinite_not_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # errstate must silence numpy's RuntimeWarnings
        assert np.isinf(ExpressionSurface("1/0 + x").height(1.0, 2.0))
        assert np.isnan(ExpressionSurface("(-8)**(1/3)").height(1.0, 2.0))
        assert np.isinf(ExpressionSurface("10**400").height(1.0, 2.0))
        z = ExpressionSurface("log(x) + sqrt(y)").height([-1.0, 0.0, 1.0], [1.0, 1.0, -1.0])
        assert np.isnan(z[0]) and np.isneginf(z[1]) and np.isnan(z[2])


# ---------------------------------------------------------------- gradients

_PX = RNG.uniform(0.5, 3.0, size=60)
_PY = RNG.uniform(0.5, 3.0, size=60)

ANALYTIC = [
    ("x**2*y + sin(x*y)", lambda x, y: (2 * x * y + y * np.cos(x * y), x**2 + x * np.cos(x * y))),
    ("exp(x*y)", lambda x, y: (y * np.exp(x * y), x * np.exp(x * y))),
    ("sqrt(x**2 + y**2 + 1)", lambda x, y: (x / np.sqrt(x**2 + y**2 + 1), y / np.sqrt(x**2 + y**2 + 1))),
    ("log(x**2 + y**2 + 1)", lambda x, y: (2 * x / (x**2 + y**2 + 1), 2 * y / (x**2 + y**2 + 1))),
    ("hypot(x, 2*y)", lambda x, y: (x / np.hypot(x, 2 * y), 4 * y / np.hypot(x, 2 * y))),
    ("arctan2(y, x)", lambda x, y: (-y / (x**2 + y**2), x / (x**2 + y**2))),
    ("minimum(x**2, y)", lambda x, y: (np.where(x**2 <= y, 2 * x, 0.0), np.where(x**2 <= y, 0.0, 1.0))),
    ("maximum(x, y)", lambda x, y: (np.where(x >= y, 1.0, 0.0), np.where(x >= y, 0.0, 1.0))),
    ("x/y", lambda x, y: (1 / y, -x / y**2)),
    ("x**y", lambda x, y: (y * x ** (y - 1), x**y * np.log(x))),
    ("2**(x*y)", lambda x, y: (y * np.log(2) * 2 ** (x * y), x * np.log(2) * 2 ** (x * y))),
    (ONE_PEAK, lambda x, y: (-2 * (x - 5) / 5 * one_peak(x, y), -2 * (y - 6) / 5 * one_peak(x, y))),
]


@pytest.mark.parametrize(("text", "exact"), ANALYTIC, ids=[t for t, _ in ANALYTIC])
def test_gradient_matches_hand_derived(text, exact):
    gx, gy = ExpressionSurface(text).gradient(_PX, _PY)
    ex, ey = exact(_PX, _PY)
    np.testing.assert_allclose(gx, ex, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(gy, ey, rtol=1e-12, atol=1e-14)


# For each whitelisted function an expression, and x, y ranges on which it is smooth.
FUNCTION_CASES = {
    "exp": ("exp(0.3*x - 0.2*y)", (-3, 3)),
    "log": ("log(0.3*x + 0.2*y)", (0.2, 3)),
    "log10": ("log10(0.3*x + 0.2*y)", (0.2, 3)),
    "log2": ("log2(0.3*x + 0.2*y)", (0.2, 3)),
    "sqrt": ("sqrt(0.3*x + 0.2*y)", (0.2, 3)),
    "sin": ("sin(x*y)", (-2, 2)),
    "cos": ("cos(x*y)", (-2, 2)),
    "tan": ("tan(0.3*x + 0.2*y)", (-2, 2)),
    "arcsin": ("arcsin(0.3*x - 0.2*y)", (-1.5, 1.5)),
    "arccos": ("arccos(0.3*x - 0.2*y)", (-1.5, 1.5)),
    "arctan": ("arctan(x*y)", (-3, 3)),
    "asin": ("asin(0.3*x - 0.2*y)", (-1.5, 1.5)),
    "acos": ("acos(0.3*x - 0.2*y)", (-1.5, 1.5)),
    "atan": ("atan(x - y)", (-3, 3)),
    "sinh": ("sinh(x - y)", (-2, 2)),
    "cosh": ("cosh(x - y)", (-2, 2)),
    "tanh": ("tanh(x - 2*y)", (-2, 2)),
    "abs": ("abs(x - y)", (-3, 3)),
    "hypot": ("hypot(x, y - 0.5)", (-3, 3)),
    "minimum": ("minimum(x, y**2)", (-2, 2)),
    "maximum": ("maximum(x, y**2)", (-2, 2)),
    "arctan2": ("arctan2(y, x + 0.5)", (-3, 3)),
}


def test_function_cases_cover_the_whitelist():
    allowed = re.search(r"allowed functions: (.*)$", _message("nosuch(x)")).group(1)
    assert set(FUNCTION_CASES) == set(allowed.split(", "))


@pytest.mark.parametrize("name", sorted(FUNCTION_CASES))
def test_gradient_agrees_with_finite_differences(name):
    text, (lo, hi) = FUNCTION_CASES[name]
    surface = ExpressionSurface(text)
    rng = np.random.default_rng(7)
    x, y = rng.uniform(lo, hi, size=40), rng.uniform(lo, hi, size=40)
    gx, gy = surface.gradient(x, y)
    fx, fy = central_difference(surface, x, y)
    np.testing.assert_allclose(gx, fx, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(gy, fy, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("text", [THREE_PEAKS, TRIG, "x**y / (1 + y**2)", "(x - 5)**3 * y"])
def test_composite_gradient_agrees_with_finite_differences(text):
    x, y = RNG.uniform(0.5, 9.5, size=50), RNG.uniform(0.5, 9.5, size=50)
    surface = ExpressionSurface(text)
    fx, fy = central_difference(surface, x, y)
    gx, gy = surface.gradient(x, y)
    scale = np.max(np.abs(surface.height(x, y))) + 1.0
    np.testing.assert_allclose(gx, fx, rtol=1e-6, atol=1e-7 * scale)
    np.testing.assert_allclose(gy, fy, rtol=1e-6, atol=1e-7 * scale)


def test_negative_base_with_integer_power():
    s = ExpressionSurface("(x-5)**3")
    assert s.height(0.0, 1.0) == -125.0
    gx, gy = s.gradient(0.0, 1.0)
    assert gx == 75.0 and gy == 0.0
    gx, _ = ExpressionSurface("(x-5)**-2").gradient(0.0, 0.0)
    assert gx == pytest.approx(2 / 125, rel=1e-14)
    gx, _ = ExpressionSurface("x**2").gradient(-3.0, 0.0)
    assert gx == -6.0


def test_structural_zeros_do_not_become_nan():
    # d/dy sqrt(x) is 0 even at x = 0 where d/dx is infinite.
    gx, gy = ExpressionSurface("sqrt(x)").gradient(0.0, 1.0)
    assert np.isinf(gx) and gy == 0.0
    gx, gy = ExpressionSurface("x**0").gradient(0.0, 0.0)
    assert gx == 0.0 and gy == 0.0


def test_kinks_give_one_sided_derivatives():
    gx, _ = ExpressionSurface("abs(x)").gradient([-2.0, 0.0, 2.0], 0.0)
    np.testing.assert_array_equal(gx, [-1.0, 0.0, 1.0])
    gx, gy = ExpressionSurface("minimum(x, y)").gradient(1.0, 1.0)  # tie: first argument
    assert (gx, gy) == (1.0, 0.0)


# ---------------------------------------------------------------- shapes

SHAPE_CASES = [
    ((), ()),
    ((5,), (5,)),
    ((4, 3), (4, 3)),
    ((3, 1), (1, 4)),
    ((2, 1, 3), (3,)),
    ((), (6,)),
]


@pytest.mark.parametrize("text", [ONE_PEAK, "5", "pi", "y", "x", "+x", "-2.5"])
@pytest.mark.parametrize(("sx", "sy"), SHAPE_CASES)
def test_output_shapes_broadcast(text, sx, sy):
    x, y = RNG.uniform(0, 10, size=sx), RNG.uniform(0, 10, size=sy)
    expected = np.broadcast_shapes(np.shape(x), np.shape(y))
    s = ExpressionSurface(text)
    z = s.height(x, y)
    gx, gy = s.gradient(x, y)
    for a in (z, gx, gy):
        assert isinstance(a, np.ndarray) and a.shape == expected and a.dtype == np.float64
    assert gx is not gy


def test_constant_expression_fills_broadcast_shape():
    s = ExpressionSurface("5")
    z = s.height(np.zeros((3, 1)), np.zeros((1, 4)))
    np.testing.assert_array_equal(z, np.full((3, 4), 5.0))
    gx, gy = s.gradient(np.zeros((3, 1)), np.zeros((1, 4)))
    np.testing.assert_array_equal(gx, np.zeros((3, 4)))
    np.testing.assert_array_equal(gy, np.zeros((3, 4)))
    z[0, 0] = 1.0  # result is writable and owns its data
    assert s.height(0.0, 0.0) == 5.0


def test_python_scalars_lists_and_ints():
    s = ExpressionSurface("x*y")
    assert s.height(2, 3).shape == () and s.height(2, 3) == 6.0
    np.testing.assert_array_equal(s.height([1, 2], [[1], [2]]), [[1.0, 2.0], [2.0, 4.0]])


def test_results_never_alias_inputs():
    x = np.arange(4.0)
    for text in ("x", "+x", "(x)"):
        z = ExpressionSurface(text).height(x, 0.0)
        z[:] = -1.0
        np.testing.assert_array_equal(x, np.arange(4.0))


def test_incompatible_shapes_raise_value_error():
    for evaluate in (ExpressionSurface("x + y").height, ExpressionSurface("x + y").gradient):
        with pytest.raises(
            InvalidValueError,
            match=r"^x and y must have shapes that broadcast together, "
            r"got shapes \(3,\) and \(4,\)$",
        ):
            evaluate(np.zeros(3), np.zeros(4))


@pytest.mark.parametrize("x", ["1", [1j], None, [[1.0], [2.0, 3.0]]])
def test_coordinates_that_are_not_numbers_raise_invalid_value_error(x):
    with pytest.raises(InvalidValueError, match=r"^x must be real numbers, got "):
        ExpressionSurface("x + y").height(x, 0.0)


# ---------------------------------------------------------------- rejections


def _message(text) -> str:
    with pytest.raises(ExpressionError) as info:
        ExpressionSurface(text)
    return str(info.value)


REJECTED = [
    ("__import__('os').system('echo hi')", "only functions named directly"),
    ("x.__class__", "attribute access is not allowed"),
    ("np.exp(x)", "only functions named directly"),
    ("x[0]", "subscripting is not allowed"),
    ("(lambda: 1)()", "only functions named directly"),
    ("lambda: 1", "lambda is not allowed"),
    ("[x for x in y]", "comprehension is not allowed"),
    ("(x for x in y)", "generator expression is not allowed"),
    ("open('f')", "unknown function 'open'; allowed functions: abs, acos, arccos"),
    ("foo(x)", "unknown function 'foo'"),
    ("exp(x, y)", r"exp\(\) takes 1 argument, got 2"),
    ("hypot(x)", r"hypot\(\) takes 2 arguments, got 1"),
    ("minimum(x, y, 1)", r"minimum\(\) takes 2 arguments, got 3"),
    ("exp()", r"exp\(\) takes 1 argument, got 0"),
    ("exp(x=1)", "keyword arguments are not allowed"),
    ("exp(*[x])", "unpacking is not allowed"),
    ("x if y else 1", "'if'/'else' is not allowed"),
    ("x < y", "comparison is not allowed"),
    ("x and y", "'and'/'or' is not allowed"),
    ("not x", "operator 'not' is not allowed"),
    ("~x", "operator '~' is not allowed"),
    ("2^x", r"'\^' is bitwise xor, use \*\* for powers"),
    ("x % 2", "operator '%' is not allowed"),
    ("x // 2", "operator '//' is not allowed"),
    ("x | y", r"operator '\|' is not allowed"),
    ("x << 1", "operator '<<' is not allowed"),
    ("z", "unknown name 'z'; allowed names: x, y, pi, e"),
    ("__builtins__", "unknown name '__builtins__'"),
    ("exp", "'exp' is a function"),
    ("x(1)", "'x' is not a function"),
    ("pi(2)", "'pi' is not a function"),
    ("True", "the constant True is not allowed"),
    ("None + x", "the constant None is not allowed"),
    ("1j", "complex number is not allowed"),
    ("'x'", "a string is not allowed"),
    ("b'x'", "bytes literal is not allowed"),
    ("f'{x}'", "f-string is not allowed"),
    ("(x, y)", "tuple is not allowed"),
    ("[x]", "a list is not allowed"),
    ("{x: y}", "a dict is not allowed"),
    ("(x := 1)", "':=' is not allowed"),
    ("...", "the constant Ellipsis is not allowed"),
    ("", "empty"),
    ("   ", "empty"),
    ("x +", "syntax error at the end of the expression"),
    ("x + * y", "syntax error at column 5"),
    ("exp(x", "syntax error at column 4: '\\(' was never closed"),
    ("x = 1", "syntax error"),
    ("3x", "syntax error"),
    ("x; y", "syntax error"),
]


@pytest.mark.parametrize(("text", "reason"), REJECTED, ids=[t or "empty" for t, _ in REJECTED])
def test_rejections_name_the_expression_and_the_reason(text, reason):
    with pytest.raises(ExpressionError, match=re.escape(f"invalid surface expression {text!r}")):
        ExpressionSurface(text)
    assert re.search(reason, _message(text))


def test_huge_integer_literal_rejected():
    text = "1" + "0" * 400 + " * x"
    message = _message(text)
    assert message.startswith(f"invalid surface expression {text[:60]!r}... ({len(text)} characters)")
    assert "integer literal is too large for a float" in message


def test_expression_error_is_a_value_error():
    with pytest.raises(ValueError):
        ExpressionSurface("2^x")


def test_import_attempt_has_no_side_effect(capfd):
    with pytest.raises(ExpressionError):
        ExpressionSurface("__import__('os').system('echo hi')")
    assert "hi" not in capfd.readouterr().out


def test_syntax_error_column_accounts_for_leading_blanks():
    assert "at column 8" in _message("   x + * y")  # the "*", after 3 blanks
    assert ExpressionSurface("  x + y ").height(1.0, 2.0) == 3.0


@pytest.mark.parametrize("value", [None, 5, 1.5, b"x", ["x"], np.array(["x"])])
def test_non_str_input_rejected(value):
    with pytest.raises(ExpressionError, match="expected a str"):
        ExpressionSurface(value)
    with pytest.raises(InvalidTypeError, match="expected a str"):  # a wrong type: a TypeError as well
        ExpressionSurface(value)


def test_long_expression_rejected():
    text = "x+" * 10_000
    message = _message(text)
    assert "longer than 10000 characters" in message
    assert "x+x+x+" in message and "20000 characters" in message
    assert len(message) < 300  # the whole text is not echoed


@pytest.mark.parametrize(
    "text",
    ["(" * 500 + "x" + ")" * 500, "-" * 9000 + "x", "x+" * 4000 + "x", "sin(" * 300 + "x" + ")" * 300, "(" * 100000],
)
def test_deep_nesting_is_expression_error_or_accepted(text):
    text = text[:10_000]
    try:
        surface = ExpressionSurface(text)
    except ExpressionError as exc:
        assert text[:20] in str(exc)
    else:  # only if accepted: evaluation must work too
        assert np.isfinite(surface.height(1.0, 1.0))
        surface.gradient(1.0, 1.0)


def test_moderate_nesting_is_accepted_and_evaluates():
    x = np.linspace(-1, 1, 5)
    s = ExpressionSurface("sin(" * 60 + "x" + ")" * 60)
    expected = x
    for _ in range(60):
        expected = np.sin(expected)
    np.testing.assert_allclose(s.height(x, 0.0), expected, rtol=1e-14)
    chain = ExpressionSurface("x+" * 150 + "x")
    assert chain.height(2.0, 0.0) == 302.0
    assert chain.gradient(2.0, 0.0)[0] == 151.0
    assert ExpressionSurface("-" * 150 + "x").height(3.0, 0.0) == 3.0
    assert ExpressionSurface("(" * 150 + "x" + ")" * 150).height(3.0, 0.0) == 3.0


def test_module_never_calls_eval_exec_or_compile():
    tree = ast.parse(inspect.getsource(expression_module))
    called = {node.func.id for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    assert not called & {"eval", "exec", "compile", "__import__", "getattr"}


# ---------------------------------------------------------------- object protocol


def test_expression_repr_and_pickle():
    text = "  6*exp(-((x-5)**2+(y-6)**2)/5) "
    s = ExpressionSurface(text)
    assert s.expression == text
    assert repr(s) == f"ExpressionSurface({text!r})"
    with pytest.raises(AttributeError):
        s.expression = "x"
    clone = pickle.loads(pickle.dumps(s))
    assert clone.expression == text
    np.testing.assert_array_equal(clone.height(GRID_X, GRID_Y), s.height(GRID_X, GRID_Y))


def test_docstring_examples():
    result = doctest.testmod(expression_module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


# ---------------------------------------------------------------- invariants

coefficients = st.floats(-3, 3, allow_nan=False)
points = hnp.arrays(
    np.float64, st.integers(1, 20), elements=st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
)


@settings(max_examples=60, deadline=None, database=None)
@given(a=coefficients, b=coefficients, x=points, y=st.floats(-1e6, 1e6))
def test_linear_gradient_is_exactly_the_coefficients(a, b, x, y):
    s = ExpressionSurface(f"{a!r}*x + {b!r}*y")
    gx, gy = s.gradient(x, y)
    assert gx.shape == gy.shape == x.shape
    assert np.all(gx == a) and np.all(gy == b)
    np.testing.assert_array_equal(s.height(x, y), a * x + b * y)


@settings(max_examples=60, deadline=None, database=None)
@given(x=points, y=points)
def test_x_minus_x_is_zero(x, y):
    s = ExpressionSurface("x - x")
    yy = y[:1]  # broadcast a (1,) array against x
    z = s.height(x, yy)
    np.testing.assert_array_equal(z, np.zeros(x.shape))
    gx, gy = s.gradient(x, yy)
    np.testing.assert_array_equal(gx, 0.0)
    np.testing.assert_array_equal(gy, 0.0)
