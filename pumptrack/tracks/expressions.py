"""Safe parsing of the math expressions in track files, never executing the text.

Track files are user data (possibly hostile), so the text is never given to ``eval``, ``exec``,
``sympify``, ``parse_expr`` or ``lambdify``. It is parsed with ``ast.parse(mode="eval")`` and
the tree is rebuilt from a whitelist: ``+ - * / **``, unary ``+ -``, int and float literals, the
caller's names, ``pi`` and ``e`` and the smooth functions in :data:`FUNCTION_NAMES`.
:func:`parse` builds exact SymPy (the geometry, derived from it); :func:`evaluate` computes a
float from numbers (a lap length, a start state), with the same checks and without importing
SymPy, which takes 0.3 s: a solve on a built-in track never needs it.

Size limits keep both the parse and SymPy's automatic evaluation cheap: the text length, the paren
depth and tree depth, the node count, the literal magnitude, the constant exponents, the bit size
of every exact number and the magnitude of every constant sub-expression are all bounded, so that
e.g. ``10**10**10``, ``((2*x)**64)**64...`` or ``exp(exp(exp(exp(30))))`` are refused before
SymPy starts computing with huge numbers.
"""

from __future__ import annotations

import ast
import bisect
import operator
import re
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from decimal import Decimal
from fractions import Fraction
from functools import cache
from typing import TYPE_CHECKING, Any

import mpmath

if TYPE_CHECKING:
    import sympy as sp

#: Longest accepted expression text, in characters (checked before parsing).
MAX_CHARS = 2000
#: Most syntax-tree nodes (operator and load-context markers are not counted).
MAX_NODES = 400
#: Deepest nesting: of brackets in the text and of the syntax tree.
MAX_DEPTH = 40
#: Largest magnitude of a numeric literal.
MAX_LITERAL = 10**12
#: Largest magnitude of a constant exponent.
MAX_EXPONENT = 64
#: Largest bit size of the numerator or denominator of any exact number in a result (bounds the
#: cost of SymPy's exact arithmetic, e.g. the factoring in ``sqrt`` of a rational).
MAX_NUMBER_BITS = 512
#: Largest magnitude of a constant sub-expression (keeps every constant a finite double).
MAX_VALUE = 1e300
#: Decimal digits :func:`evaluate` computes with before rounding to a double (17 would do for
#: one operation; the margin covers a chain of them).
EVALUATE_DIGITS = 40


class ExpressionError(ValueError):
    """An expression is refused; the message names the place and the offending token."""


#: Functions an expression may call: the smooth elementary ones (no abs, no min/max); the
#: same names in SymPy and in ``math``.
FUNCTION_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "atan2", "asin", "acos", "atan",
                  "sinh", "cosh", "tanh")  # fmt: skip
#: Number of arguments of each function; atan2 is atan2(y, x), log has no base argument.
_ARITY: dict[str, int] = {name: 2 if name == "atan2" else 1 for name in FUNCTION_NAMES}
#: Named constants, used when the caller's names do not define the identifier.
CONSTANT_NAMES = ("pi", "e")

_BINARY: dict[type[ast.operator], Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_OPERATOR_TEXT: dict[type[ast.AST], str] = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.BitAnd: "&",
    ast.UAdd: "+",
    ast.USub: "-",
    ast.Not: "not",
    ast.Invert: "~",
}
#: Words for the refused kinds of syntax, for the error messages.
_KINDS: dict[type[ast.AST], str] = {
    ast.Subscript: "subscript",
    ast.Slice: "slice",
    ast.Lambda: "lambda",
    ast.ListComp: "comprehension",
    ast.SetComp: "comprehension",
    ast.DictComp: "comprehension",
    ast.GeneratorExp: "comprehension",
    ast.Compare: "comparison",
    ast.BoolOp: "boolean operator",
    ast.IfExp: "conditional expression",
    ast.JoinedStr: "f-string",
    ast.FormattedValue: "f-string",
    ast.NamedExpr: "assignment expression",
    ast.Starred: "starred expression",
    ast.Tuple: "tuple",
    ast.List: "list",
    ast.Set: "set",
    ast.Dict: "dict",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
}
#: Tree nodes that only mark an operator or a load context: not counted, no depth of their own.
_MARKERS = (ast.expr_context, ast.operator, ast.unaryop, ast.boolop, ast.cmpop)
#: Operators whose left-associative chains count as one nesting level, by precedence group.
_CHAINS: dict[type[ast.operator], int] = {ast.Add: 0, ast.Sub: 0, ast.Mult: 1, ast.Div: 1}
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_OPEN, _CLOSE = "([{", ")]}"


def parse(text: str, names: Mapping[str, sp.Expr], where: str) -> sp.Expr:
    """Parse one expression into exact SymPy without executing it.

    `names` maps every allowed identifier (the path coordinate, parameters, definitions) to its
    SymPy value; `where` (e.g. "tracks/oval.toml: key 'bank'") starts every error message.
    """
    source, tree = _checked_tree(text, where)
    return _SympyBuilder(source, names).build(tree.body)


def evaluate(text: str, values: Mapping[str, float], where: str) -> float:
    """The value of one expression in the given numbers, as a float; checked as :func:`parse`
    checks (a constant that is not a finite real number is refused). Computed by mpmath (the
    package SymPy computes with; 0.02 s to import, SymPy 0.3 s) and rounded once."""
    source, tree = _checked_tree(text, where)
    with mpmath.workdps(EVALUATE_DIGITS):
        return float(_NumberBuilder(source, values).build(tree.body))


def _checked_tree(text: str, where: str) -> tuple[_Source, ast.Expression]:
    """The text's syntax tree, after the checks of its length, brackets and size."""
    if not isinstance(text, str):
        raise ExpressionError(f"{where}: expression must be a string, not {type(text).__name__}")
    if len(text) > MAX_CHARS:
        raise ExpressionError(
            f"{where}: expression too long ({len(text)} characters, at most {MAX_CHARS})"
        )
    if not text.strip():
        raise ExpressionError(f"{where}: empty expression")
    source = _Source(text, where)
    source.check_brackets()
    tree = source.parse()
    source.check_size(tree)
    return source, tree


def _quote(token: str) -> str:
    """The token for an error message: one line, at most 40 characters, quoted."""
    token = " ".join(token.split())
    return repr(token if len(token) <= 40 else token[:37] + "...")


def _bits(number: sp.Rational) -> int:
    """Bit size of the larger of numerator and denominator."""
    return max(int(number.p).bit_length(), int(number.q).bit_length())


class _Source:
    """The text with its positions: AST (line, UTF-8 byte column) -> character column."""

    def __init__(self, text: str, where: str) -> None:
        self.text = text
        self.where = where
        #: leading blanks are skipped: the parser would call them an unexpected indent
        self.skip = len(text) - len(text.lstrip(" \t\r\n"))
        self.body = text[self.skip :]
        self._body_starts = _line_starts(self.body)
        self._starts = _line_starts(text)
        self._multiline = _LINE_BREAK.search(text.strip()) is not None

    def fail(self, message: str, index: int | None = None) -> ExpressionError:
        """The error "where: message at column n" (n for the character at text[index])."""
        if index is None:
            return ExpressionError(f"{self.where}: {message}")
        line = bisect.bisect_right(self._starts, index) - 1
        column = index - self._starts[line] + 1
        at = f"line {line + 1}, column {column}" if self._multiline else f"column {column}"
        return ExpressionError(f"{self.where}: {message} at {at}")

    def index(self, lineno: int, col_offset: int) -> int:
        """Index in the text of an AST position (1-based line, 0-based UTF-8 byte offset)."""
        start = self._body_starts[lineno - 1]
        line = self.body[start:].encode("utf-8")[:col_offset]
        return self.skip + start + len(line.decode("utf-8", errors="ignore"))

    def start(self, node: ast.AST) -> int:
        """Index of the first character of a node."""
        return self.index(node.lineno, node.col_offset)  # type: ignore[attr-defined]

    def end(self, node: ast.AST) -> int:
        """Index just after the last character of a node."""
        return self.index(node.end_lineno, node.end_col_offset)  # type: ignore[attr-defined]

    def segment(self, node: ast.AST) -> str:
        """The source text of a node."""
        return self.text[self.start(node) : self.end(node)]

    def find(self, symbol: str, after: ast.AST, before: ast.AST) -> int:
        """Index of an operator symbol written between two nodes (else of the first node)."""
        found = self.text.find(symbol, self.end(after), self.start(before))
        return found if found >= 0 else self.start(after)

    def check_brackets(self) -> None:
        """Refuse bracket nesting deeper than MAX_DEPTH, before the parser recurses into it."""
        depth = 0
        for i, char in enumerate(self.text):
            if char in _OPEN:
                depth += 1
                if depth > MAX_DEPTH:
                    message = f"brackets nested deeper than {MAX_DEPTH} levels {_quote(char)}"
                    raise self.fail(message, i)
            elif char in _CLOSE:
                depth -= 1

    def parse(self) -> ast.Expression:
        """The syntax tree; syntax errors become ExpressionError."""
        try:
            with warnings.catch_warnings(action="ignore"):
                return ast.parse(self.body, mode="eval")
        except SyntaxError as exc:
            at = self._syntax_index(exc)
            token = self.text[at : at + 20].splitlines()[0] if at < len(self.text) else ""
            near = _quote(token) if token.strip() else "the end"
            raise self.fail(f"invalid syntax ({exc.msg}) near {near}", at) from None
        except (ValueError, RecursionError, MemoryError) as exc:
            raise self.fail(f"invalid syntax ({exc or type(exc).__name__})") from None

    def _syntax_index(self, exc: SyntaxError) -> int:
        """Index in the text of a syntax error (offset: 1-based characters; 0 means the end)."""
        if not exc.lineno or not exc.offset:
            return len(self.text.rstrip())
        line_start = self._body_starts[min(exc.lineno, len(self._body_starts)) - 1]
        return min(self.skip + line_start + exc.offset - 1, len(self.text))

    def check_size(self, tree: ast.Expression) -> None:
        """Refuse more than MAX_NODES nodes or nesting deeper than MAX_DEPTH (walked iteratively).

        A chain of same-precedence operators (a + b - c + ..., a*b/c*...) is one level, not one
        per operator, so long sums such as Fourier series stay within the depth limit.
        """
        stack: list[tuple[ast.AST, int]] = [(tree.body, 1)]
        count = 0
        while stack:
            node, depth = stack.pop()
            count += 1
            if count > MAX_NODES:
                raise self.fail(f"expression too large (more than {MAX_NODES} syntax nodes)")
            if depth > MAX_DEPTH:
                message = f"expression nested deeper than {MAX_DEPTH} levels"
                raise self.fail(f"{message} {_quote(self.segment(node))}", self.start(node))
            stack.extend(
                (child, depth if child is _chain_left(node) else depth + 1)
                for child in ast.iter_child_nodes(node)
                if not isinstance(child, _MARKERS)
            )


def _chain_left(node: ast.AST) -> ast.BinOp | None:
    """The left operand of a + - or * / node when it continues the same chain (a + b - c)."""
    if isinstance(node, ast.BinOp) and isinstance(node.left, ast.BinOp):
        group = _CHAINS.get(type(node.op))
        if group is not None and group == _CHAINS.get(type(node.left.op)):
            return node.left
    return None


def _line_starts(text: str) -> list[int]:
    """Index of the first character of each line (line breaks as the Python tokenizer sees them)."""
    return [0, *(match.end() for match in _LINE_BREAK.finditer(text))]


class _Builder(ABC):
    """Rebuilds a checked syntax tree, refusing anything off the whitelist; subclasses say what
    a value is (exact SymPy or a float) and what checks it must pass."""

    def __init__(self, source: _Source, names: Mapping[str, Any]) -> None:
        self.source = source
        self.names = names

    def build(self, node: ast.expr) -> Any:
        """The value of a node, checked (:meth:`_checked`)."""
        if isinstance(node, ast.BinOp):
            return self._binary(node)
        if isinstance(node, ast.Constant):
            value = self._number(node)
        elif isinstance(node, ast.Name):
            value = self._name(node)
        elif isinstance(node, ast.UnaryOp):
            value = self._unary(node)
        elif isinstance(node, ast.Call):
            value = self._call(node)
        elif isinstance(node, ast.Attribute):
            dot = self.source.text.find(".", self.source.end(node.value), self.source.end(node))
            raise self.source.fail(
                f"attribute access {_quote('.' + node.attr)} is not allowed",
                dot if dot >= 0 else self.source.start(node),
            )
        else:
            kind = _KINDS.get(type(node), type(node).__name__)
            raise self._refuse(node, f"{kind} {_quote(self.source.segment(node))} is not allowed")
        return self._checked(node, value)

    # What a value is: the subclasses' part.
    @abstractmethod
    def _literal(self, value: int | Fraction) -> Any:
        """A literal number (exact: an int or the fraction of its decimal text)."""

    @abstractmethod
    def _given(self, name: str, value: Any) -> Any:
        """The caller's value of a name."""

    @abstractmethod
    def _constant(self, name: str) -> Any:
        """pi or e."""

    @abstractmethod
    def _function(self, name: str) -> Callable[..., Any]:
        """The function of a whitelisted name."""

    @abstractmethod
    def _apply(self, node: ast.AST, function: Callable[..., Any], *args: Any) -> Any:
        """function(*args) for the node (an operator or a call)."""

    @abstractmethod
    def _exponent(self, node: ast.AST, value: Any) -> float | None:
        """The value of a constant exponent (None: not a constant)."""

    @abstractmethod
    def _checked(self, node: ast.AST, value: Any) -> Any:
        """The node's value, refused if it breaks a limit."""

    def _refuse(self, node: ast.AST, message: str) -> ExpressionError:
        """The error for a message about a node, at the node's first character."""
        return self.source.fail(message, self.source.start(node))

    def _number(self, node: ast.Constant) -> Any:
        """An int or float literal, exactly (floats from their decimal text), as a value."""
        value, token = node.value, self.source.segment(node)
        if isinstance(value, bool) or not isinstance(value, int | float):
            kind = {bool: "boolean", str: "string", bytes: "bytes", complex: "complex number"}
            word = kind.get(type(value), "constant")
            raise self._refuse(node, f"{word} {_quote(token)} is not allowed")
        if isinstance(value, int):
            exact = Decimal(value)
        else:
            exact = Decimal(token.replace("_", ""))
        if abs(exact) > MAX_LITERAL:
            raise self._refuse(node, f"number {_quote(token)} too large (at most {MAX_LITERAL})")
        # e.g. 1e-999999999: the exact fraction would need a 10**999999999 denominator
        if exact.as_tuple().exponent < -MAX_CHARS:  # type: ignore[operator]
            raise self._refuse(node, f"number {_quote(token)} has too many digits")
        return self._literal(value if isinstance(value, int) else Fraction(exact))

    def _name(self, node: ast.Name) -> Any:
        """A caller's name, else a constant; function names need a call."""
        if node.id in self.names:
            return self._given(node.id, self.names[node.id])
        if node.id in CONSTANT_NAMES:
            return self._constant(node.id)
        if node.id in FUNCTION_NAMES:
            raise self._refuse(node, f"function {_quote(node.id)} needs arguments in parentheses")
        raise self._refuse(node, f"unknown name {_quote(node.id)}")

    def _unary(self, node: ast.UnaryOp) -> Any:
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand)
        if isinstance(node.op, ast.USub):
            return -self.build(node.operand)
        symbol = _OPERATOR_TEXT.get(type(node.op), type(node.op).__name__)
        raise self._refuse(node, f"operator {_quote(symbol)} is not allowed")

    def _binary(self, node: ast.BinOp) -> Any:
        """A binary operation; a + - or * / chain is built in a loop, not recursively."""
        chain = [node]
        while (left := _chain_left(chain[-1])) is not None:
            chain.append(left)
        value = self.build(chain[-1].left)
        for link in reversed(chain):
            value = self._checked(link, self._operate(link, value))
        return value

    def _operate(self, node: ast.BinOp, left: Any) -> Any:
        """left (op) right for + - * / **; a constant exponent must be real, |.| <= MAX_EXPONENT."""
        symbol = _OPERATOR_TEXT.get(type(node.op), type(node.op).__name__)
        at = self.source.find(symbol, node.left, node.right)
        operation = _BINARY.get(type(node.op))
        if operation is None:
            raise self.source.fail(f"operator {_quote(symbol)} is not allowed", at)
        right = self.build(node.right)
        if isinstance(node.op, ast.Pow):
            exponent = self._exponent(node.right, right)
            if exponent is not None and abs(exponent) > MAX_EXPONENT:
                shown = _quote(str(right))[1:-1]
                message = f"exponent {shown} too large (at most {MAX_EXPONENT})"
                raise self.source.fail(message, at)
        return self._apply(node, operation, left, right)

    def _call(self, node: ast.Call) -> Any:
        """A whitelisted function with the right number of positional arguments."""
        allowed = ", ".join(FUNCTION_NAMES)
        if not isinstance(node.func, ast.Name):
            callee = _quote(self.source.segment(node.func))
            raise self._refuse(node, f"call of {callee} is not allowed (only {allowed})")
        name = node.func.id
        if name not in FUNCTION_NAMES:
            raise self._refuse(node, f"function {_quote(name)} is not allowed (allowed: {allowed})")
        if node.keywords:
            keyword = node.keywords[0]
            token = _quote(self.source.segment(keyword))
            raise self._refuse(keyword, f"keyword argument {token} is not allowed")
        args = [self.build(arg) for arg in node.args]
        if len(args) != _ARITY[name]:
            wanted = f"{_ARITY[name]} argument" + ("s" if _ARITY[name] > 1 else "")
            message = f"function {_quote(name)} takes {wanted}, got {len(args)}"
            raise self._refuse(node, message)
        return self._apply(node, self._function(name), *args)

    def _too_large(self, node: ast.AST) -> ExpressionError:
        token = _quote(self.source.segment(node))
        return self._refuse(node, f"constant {token} too large (at most {MAX_VALUE:g})")

    def _not_real(self, node: ast.AST) -> ExpressionError:
        token = _quote(self.source.segment(node))
        return self._refuse(node, f"constant {token} is not a real number")


@cache
def _sympy() -> tuple[Any, dict[str, Any], tuple[Any, ...]]:
    """SymPy (imported on first use), its functions by name and its non-finite values."""
    import sympy

    functions = {name: getattr(sympy, name) for name in FUNCTION_NAMES}
    return sympy, functions, (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)


class _SympyBuilder(_Builder):
    """Values are exact SymPy expressions; exact numbers have a bounded size."""

    def _literal(self, value: int | Fraction) -> sp.Expr:
        sympy = _sympy()[0]
        if isinstance(value, int):
            return sympy.Integer(value)
        return sympy.Rational(value.numerator, value.denominator)

    def _given(self, name: str, value: Any) -> sp.Expr:
        if not isinstance(value, _sympy()[0].Expr):
            raise TypeError(f"names[{name!r}] must be a SymPy expression, not {value!r}")
        return value

    def _constant(self, name: str) -> sp.Expr:
        sympy = _sympy()[0]
        return sympy.pi if name == "pi" else sympy.E

    def _function(self, name: str) -> Callable[..., sp.Expr]:
        return _sympy()[1][name]

    def _apply(self, node: ast.AST, function: Callable[..., Any], *args: Any) -> sp.Expr:
        return function(*args)

    def _exponent(self, node: ast.AST, value: sp.Expr) -> float | None:
        return self._real_value(node, value) if value.is_number else None

    def _checked(self, node: ast.AST, value: sp.Expr) -> sp.Expr:
        """Refuse infinities, oversized exact numbers and constants that are not finite reals."""
        sympy, _, non_finite = _sympy()
        token = _quote(self.source.segment(node))
        if value.has(*non_finite):
            raise self._refuse(node, f"undefined or infinite value {token}")
        if any(_bits(number) > MAX_NUMBER_BITS for number in value.atoms(sympy.Rational)):
            message = f"exact numbers longer than {MAX_NUMBER_BITS} bits in {token}"
            raise self._refuse(node, message)
        if value.is_number:
            self._real_value(node, value)
        return value

    def _real_value(self, node: ast.AST, value: sp.Expr) -> float:
        """The value of a constant; refused unless it is a real number of magnitude <= MAX_VALUE.

        Every constant sub-expression is checked as it is built, so the ones evaluated here have
        bounded arguments and evalf stays cheap.
        """
        approx = value.evalf(15)
        if not approx.is_Number:
            raise self._not_real(node)
        if not approx.is_finite or abs(approx) > MAX_VALUE:
            raise self._too_large(node)
        return float(approx)


def _atan2(y: Any, x: Any) -> Any:
    """atan2, undefined at the origin (as in SymPy; mpmath's and math's give 0)."""
    if y == 0 and x == 0:
        raise ZeroDivisionError("atan2(0, 0)")
    return mpmath.atan2(y, x)


class _NumberBuilder(_Builder):
    """Values are mpmath reals at EVALUATE_DIGITS digits, rounded to a float once at the end
    (so ``pi/3`` is the double nearest to pi/3, as SymPy's value is, not math.pi/3, one unit in
    the last place off); every one must be a finite real of magnitude <= MAX_VALUE."""

    def _literal(self, value: int | Fraction) -> Any:
        if isinstance(value, int):
            return mpmath.mpf(value)
        return mpmath.mpf(value.numerator) / value.denominator

    def _given(self, name: str, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TypeError(f"values[{name!r}] must be a number, not {value!r}")
        return mpmath.mpf(value)

    def _constant(self, name: str) -> Any:
        return +mpmath.pi if name == "pi" else +mpmath.e

    def _function(self, name: str) -> Callable[..., Any]:
        return _atan2 if name == "atan2" else getattr(mpmath, name)

    def _apply(self, node: ast.AST, function: Callable[..., Any], *args: Any) -> Any:
        try:
            value = function(*args)
        except ZeroDivisionError:
            raise self._refuse(
                node, f"undefined or infinite value {_quote(self.source.segment(node))}"
            ) from None
        if isinstance(value, mpmath.mpc):  # sqrt(-1), asin(2), (-8)**(1/3), log(-1)
            raise self._not_real(node)
        return value

    def _exponent(self, node: ast.AST, value: Any) -> float:
        return float(value)

    def _checked(self, node: ast.AST, value: Any) -> Any:
        if not mpmath.isfinite(value) or abs(value) > MAX_VALUE:
            raise self._too_large(node)
        return value
