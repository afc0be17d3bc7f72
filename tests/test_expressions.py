"""Track-file expressions become exact SymPy by whitelist; hostile text is refused, never run."""

from __future__ import annotations

import ast
import builtins

import pytest
import sympy as sp
import sympy.parsing.sympy_parser

from pumptrack.tracks import expressions
from pumptrack.tracks.expressions import (
    FUNCTION_NAMES,
    MAX_CHARS,
    MAX_DEPTH,
    MAX_NODES,
    ExpressionError,
    evaluate,
    parse,
)

WHERE = "tracks/x.toml: key 'path'"
phi, x, y, R, r, w, s = sp.symbols("phi x y R r w s")
NAMES: dict[str, sp.Expr] = {"phi": phi, "x": x, "y": y, "R": R, "r": r, "w": w}


def refuse(text: object, names: dict[str, sp.Expr] | None = None) -> str:
    """The one-line message of the ExpressionError that parsing `text` raises."""
    with pytest.raises(ExpressionError) as info:
        parse(text, NAMES if names is None else names, WHERE)  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith(WHERE + ": ")
    assert "\n" not in message
    return message


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pi/2*cos(phi)**2", sp.pi / 2 * sp.cos(phi) ** 2),
        ("(R + r*cos(w))*cos(phi)", (R + r * sp.cos(w)) * sp.cos(phi)),
        ("0.2*(1 - cos(2*x))", sp.Rational(1, 5) * (1 - sp.cos(2 * x))),
        ("-x + +y - -1", -x + y + 1),
        ("x**2/(1 + y)**0.5", x**2 / sp.sqrt(1 + y)),
        ("e**x * exp(-x)", sp.Integer(1)),
        ("sqrt(x) + log(y) + tan(w)", sp.sqrt(x) + sp.log(y) + sp.tan(w)),
        ("sinh(x) - cosh(x) + tanh(x)", sp.sinh(x) - sp.cosh(x) + sp.tanh(x)),
        ("asin(x) + acos(y) + atan(w)", sp.asin(x) + sp.acos(y) + sp.atan(w)),
        ("  x + 1", x + 1),
        ("(x +\n  y)", x + y),
        ("0x10 + 1_000", sp.Integer(1016)),
    ],
)
def test_parses_to_the_sympy_built_by_hand(text: str, expected: sp.Expr) -> None:
    assert parse(text, NAMES, WHERE) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0.2", sp.Rational(1, 5)),
        ("0.59559", sp.Rational(59559, 100000)),
        ("1e-3", sp.Rational(1, 1000)),
        ("1.5E2", sp.Integer(150)),
        ("1_000.25", sp.Rational(4001, 4)),
        (".5", sp.Rational(1, 2)),
        ("0.1234567890123456789", sp.Rational(1234567890123456789, 10**19)),
    ],
)
def test_decimals_are_exact(text: str, expected: sp.Rational) -> None:
    value = parse(text, NAMES, WHERE)
    assert value == expected
    assert not value.atoms(sp.Float)


def test_atan2_takes_y_then_x() -> None:
    assert parse("atan2(y, x)", NAMES, WHERE) == sp.atan2(y, x)
    assert parse("atan2(y, x)", NAMES, WHERE) != sp.atan2(x, y)
    assert parse("atan2(1, 0)", {}, WHERE) == sp.pi / 2
    assert parse("atan2(0, -1)", {}, WHERE) == sp.pi


def test_whitelist_is_exactly_the_smooth_functions_and_two_constants() -> None:
    one = ("sin", "cos", "tan", "exp", "log", "sqrt", "asin", "acos", "atan")
    one += ("sinh", "cosh", "tanh")
    assert set(FUNCTION_NAMES) == {*one, "atan2"}
    for name in one:
        assert parse(f"{name}(x)", NAMES, WHERE) == getattr(sp, name)(x)
    assert parse("pi", {}, WHERE) == sp.pi
    assert parse("e", {}, WHERE) == sp.E


def test_definitions_in_names_substitute() -> None:
    names = {"s": s, "R": R, "k": 2 * s + R, "bump": sp.sin(s) ** 2}
    assert parse("k**2 - bump", names, WHERE) == (2 * s + R) ** 2 - sp.sin(s) ** 2


def test_names_win_over_constants() -> None:
    e = sp.Symbol("e")
    assert parse("e + pi", {"e": e}, WHERE) == e + sp.pi
    assert parse("e", {}, WHERE) == sp.E


def test_long_sums_count_as_one_nesting_level() -> None:
    terms = [f"{k}*cos({k}*x)" for k in range(1, 46)]
    assert len(terms) > MAX_DEPTH
    assert parse(" + ".join(terms), NAMES, WHERE) == sum(k * sp.cos(k * x) for k in range(1, 46))
    assert parse("*".join(["x"] * 60), NAMES, WHERE) == x**60


#: Hostile or unsupported texts and the token their refusal names.
HOSTILE = [
    ("__import__('os').system('x')", "__import__('os').system"),
    ("__import__('os')", "'__import__'"),
    ("().__class__.__bases__", "'.__bases__'"),
    ("x.__class__", "'.__class__'"),
    ("getattr(x, 'y')", "'getattr'"),
    ("eval('1')", "'eval'"),
    ("abs(x)", "'abs'"),
    ("lambda: 1", "'lambda: 1'"),
    ("[x for x in ()]", "'[x for x in ()]'"),
    ("(x for x in ())", "'(x for x in ())'"),
    ("10**10**10", "exponent 10000000000"),
    ("x**1000", "exponent 1000"),
    ("x**-65", "exponent -65"),
    ('"1"*10**6', "'\"1\"'"),
    ("'a'", "\"'a'\""),
    ("b'x'", "\"b'x'\""),
    ("True", "'True'"),
    ("None", "'None'"),
    ("...", "'...'"),
    ("1j", "'1j'"),
    ("x if x else 1", "'x if x else 1'"),
    ("x < 1", "'x < 1'"),
    ("x and y", "'x and y'"),
    ("not x", "'not'"),
    ("~x", "'~'"),
    ("foo(x)", "'foo'"),
    ("foo", "'foo'"),
    ("sin", "'sin'"),
    ("sin(x, y)", "'sin'"),
    ("atan2(x)", "'atan2'"),
    ("sin(x=1)", "'x=1'"),
    ("sin(**x)", "'**x'"),
    ("sin(*x)", "'*x'"),
    ("x[0]", "'x[0]'"),
    ("(x, y)", "'(x, y)'"),
    ("[x]", "'[x]'"),
    ("{x: 1}", "'{x: 1}'"),
    ("(x := 1)", "'x := 1'"),
    ("f'{x}'", "\"f'{x}'\""),
    ("x // 2", "'//'"),
    ("x % 2", "'%'"),
    ("x @ y", "'@'"),
    ("x | y", "'|'"),
    ("x << 1", "'<<'"),
    ("1/0", "'1/0'"),
    ("x/0", "'x/0'"),
    ("log(0)", "'log(0)'"),
    ("atan2(0, 0)", "'atan2(0, 0)'"),
    ("sqrt(-1)", "'sqrt(-1)'"),
    ("asin(2)", "'asin(2)'"),
    ("1e13", "'1e13'"),
    ("1e-3000", "'1e-3000'"),
    ("exp(exp(exp(exp(30))))", "'exp(exp(30))'"),
    ("((2*x)**64)**64", "'((2*x)**64)**64'"),
    ("1 +", "invalid syntax"),
    ("x $ 2", "'$ 2'"),
]


@pytest.mark.parametrize(("text", "token"), HOSTILE)
def test_hostile_and_unsupported_text_is_refused(text: str, token: str) -> None:
    assert token in refuse(text)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("R + r*foo", "unknown name 'foo' at column 7"),
        ("x.__class__", "attribute access '.__class__' is not allowed at column 2"),
        ("10**10**10", "exponent 10000000000 too large (at most 64) at column 3"),
        ("x**1000", "exponent 1000 too large (at most 64) at column 2"),
        ("sin(x=1)", "keyword argument 'x=1' is not allowed at column 5"),
        ("1 + eval(x)", "function 'eval' is not allowed (allowed: sin, cos, tan, exp, log, sqrt, "
         "atan2, asin, acos, atan, sinh, cosh, tanh) at column 5"),
        ("(x +\n  foo)", "unknown name 'foo' at line 2, column 3"),
        ("1 +", "invalid syntax (invalid syntax) near the end at column 4"),
    ],
)
def test_message_format(text: str, message: str) -> None:
    assert refuse(text) == f"{WHERE}: {message}"


def test_columns_count_characters_not_bytes() -> None:
    assert refuse("φ + foo", {"φ": phi}).endswith("unknown name 'foo' at column 5")


def test_error_is_a_value_error() -> None:
    assert issubclass(ExpressionError, ValueError)


@pytest.mark.parametrize("text", ["", "   ", "\n\t", None, 1, b"x", ["x"]])
def test_empty_and_non_string_input_is_refused(text: object) -> None:
    refuse(text)


def test_a_megabyte_is_refused_by_length_before_parsing(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_parse(*args: object, **kwargs: object) -> None:
        raise AssertionError("ast.parse must not see an over-long expression")

    monkeypatch.setattr(ast, "parse", no_parse)
    for text in ["1" * 2**20, '"1"*' * (2**20 // 4)]:
        message = refuse(text)
        assert f"too long ({2**20} characters, at most {MAX_CHARS})" in message


def test_deep_brackets_are_refused_before_parsing(monkeypatch: pytest.MonkeyPatch) -> None:
    assert "too long" in refuse("(" * 5000 + "x" + ")" * 5000)
    assert parse("(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH, NAMES, WHERE) == x
    monkeypatch.setattr(ast, "parse", lambda *args, **kwargs: pytest.fail("parsed"))
    deep = "sin(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1)
    column = 4 * (MAX_DEPTH + 1)  # the opening bracket of the innermost sin
    assert f"nested deeper than {MAX_DEPTH} levels '(' at column {column}" in refuse(deep)


def test_deep_trees_without_brackets_are_refused() -> None:
    assert parse("-" * (MAX_DEPTH - 1) + "x", NAMES, WHERE) == -x
    assert f"nested deeper than {MAX_DEPTH} levels" in refuse("-" * MAX_DEPTH + "x")
    assert "nested deeper" in refuse("x**" * 100 + "x")


def test_node_count_is_bounded() -> None:
    assert parse("+".join(["x"] * (MAX_NODES // 2)), NAMES, WHERE) == MAX_NODES // 2 * x
    assert f"more than {MAX_NODES} syntax nodes" in refuse("+".join(["x"] * (MAX_NODES // 2 + 1)))


def test_no_eval_exec_sympify_parse_expr_or_lambdify(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("a code-executing parser was called")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    monkeypatch.setattr(sp, "sympify", forbidden)
    monkeypatch.setattr(sp, "parse_expr", forbidden)
    monkeypatch.setattr(sp, "lambdify", forbidden)
    monkeypatch.setattr(sympy.parsing.sympy_parser, "parse_expr", forbidden)
    assert parse("pi/2*cos(phi)**2", NAMES, WHERE) == sp.pi / 2 * sp.cos(phi) ** 2
    assert parse("0.2*(1 - cos(2*x))", NAMES, WHERE) == sp.Rational(1, 5) * (1 - sp.cos(2 * x))
    assert parse("atan2(y, x) + sqrt(R)", NAMES, WHERE) == sp.atan2(y, x) + sp.sqrt(R)
    assert "'foo'" in refuse("foo(x)")


def test_limits_are_the_documented_ones() -> None:
    assert (MAX_CHARS, MAX_NODES, MAX_DEPTH) == (2000, 400, 40)
    assert (expressions.MAX_LITERAL, expressions.MAX_EXPONENT) == (10**12, 64)


#: Numbers for the names of NAMES, for evaluate().
VALUES = {"phi": 0.3, "x": 0.7, "y": 1.9, "R": 4.0, "r": 0.25, "w": -0.4}


@pytest.mark.parametrize(
    "text",
    [
        "pi/2*cos(phi)**2",
        "(R + r*cos(w))*cos(phi)",
        "0.2*(1 - cos(2*x))",
        "-x + +y - -1",
        "x**2/(1 + y)**0.5",
        "e**x * exp(-x)",
        "sqrt(x) + log(y) + tan(w)",
        "sinh(x) - cosh(x) + tanh(x)",
        "asin(x) + acos(w) + atan(R) + atan2(w, -x)",
        "0x10 + 1_000 + 0.1234567890123456789",
        " + ".join(f"{k}*cos({k}*x)" for k in range(1, 46)),
    ],
)
def test_evaluate_agrees_with_the_sympy_value(text: str) -> None:
    exact = parse(text, NAMES, WHERE).subs({NAMES[k]: sp.Float(v, 30) for k, v in VALUES.items()})
    assert evaluate(text, VALUES, WHERE) == pytest.approx(float(exact), rel=1e-14, abs=1e-14)


@pytest.mark.parametrize(
    "text", ["pi/3", "22/3.6", "exp(1)/7", "sqrt(2)*pi", "atan2(1, 3) - log(10)", "0.1 + 0.2"]
)
def test_evaluate_rounds_once_as_sympy_does(text: str) -> None:
    """Not math.pi / 3 (one unit in the last place below): the double nearest the value."""
    assert evaluate(text, {}, WHERE) == float(parse(text, {}, WHERE))


@pytest.mark.parametrize(("text", "token"), HOSTILE)
def test_evaluate_refuses_what_parse_refuses(text: str, token: str) -> None:
    with pytest.raises(ExpressionError) as info:
        evaluate(text, VALUES, WHERE)  # type: ignore[arg-type]
    assert str(info.value).startswith(WHERE + ": ")
    assert token in str(info.value)
