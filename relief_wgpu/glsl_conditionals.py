"""The conditional part of the GLSL preprocessor, evaluated before the course dialect reads a program.

A program often declares things twice under ``#ifdef GL_ES`` / ``#else``, or branches on
``__VERSION__``. The dialect rewrites declarations, so it must see only the branch GL would
compile: this pass keeps the tokens of the taken branches and drops the conditional directives
(the compiler, reading ``#version 450``, would otherwise take other branches). ``__VERSION__`` is the
program's version; a GLSL ES program (``#version 100`` or ``300 es``, or a Shadertoy program
without a #version) has ``GL_ES`` and ``GL_FRAGMENT_PRECISION_HIGH`` defined, a desktop one
``GL_core_profile`` (and ``GL_compatibility_profile`` for that profile) from 1.50 on.
``#define NAME value``, ``#undef`` and ``#line`` are followed, and expressions evaluated by C's
rules: macros replaced by their text, an identifier that names no macro 0, ``&&`` 0 or 1, ``/``
toward zero, ``010`` octal.
"""

from __future__ import annotations

import itertools
import operator
import re

from .errors import ShaderError
from .glsl_lexer import Token

_DIRECTIVE = re.compile(r"#\s*(\w+)\s*(.*)$")
_EXPRESSION_TOKEN = re.compile(
    r"\s*(?:(defined)\b|(0[xX][0-9a-fA-F]+|\d+)[uUlL]*|([A-Za-z_]\w*)|(\|\||&&|==|!=|<=|>=|<<|>>|[-+*/%<>!~&|^()]))")


def program_version(tokens: list[Token]) -> tuple[int, str]:
    """(the #version's number, its profile: "es" for ``100`` or ``300 es``, "compatibility" or
    "core"). Without a #version: 1.10, or GLSL ES 3.00 for a Shadertoy program (one defining
    mainImage and no main), as Shadertoy compiles it."""
    for token in tokens:
        if token.kind == "pp":
            match = re.match(r"#\s*version\s+(\d+)\s*(\w*)", token.text)
            if match:
                number, profile = int(match.group(1)), match.group(2)
                return number, "es" if number == 100 or profile == "es" else profile or "core"
    calls = {t.text for t, n in itertools.pairwise(tokens) if n.text == "("}
    if "mainImage" in calls and "main" not in calls:   # with a main() of its own it is glslViewer's wrapper
        return 300, "es"
    return 110, "core"


# Binary operators by precedence, lowest first (C's, which GLSL's preprocessor keeps).
_BINARY = [("||",), ("&&",), ("|",), ("^",), ("&",), ("==", "!="), ("<", ">", "<=", ">="), ("<<", ">>"),
           ("+", "-"), ("*", "/", "%")]


_OPERATORS = {"|": operator.or_, "^": operator.xor, "&": operator.and_, "<<": operator.lshift, ">>": operator.rshift,
              "+": operator.add, "-": operator.sub, "*": operator.mul, "==": operator.eq, "!=": operator.ne,
              "<": operator.lt, ">": operator.gt, "<=": operator.le, ">=": operator.ge}


def _apply(op: str, a: int, b: int) -> int:
    """C's value of ``a op b`` on integers: logical results 0 or 1, division toward zero."""
    if op in ("/", "%"):
        if b == 0:
            raise ZeroDivisionError("division by zero")
        quotient = abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1)
        return quotient if op == "/" else a - quotient * b
    if op in ("||", "&&"):
        return int(bool(a) or bool(b)) if op == "||" else int(bool(a) and bool(b))
    return int(_OPERATORS[op](a, b))


def _parse(items: list[int | str], pos: int, level: int = 0) -> tuple[int, int]:
    """(value, next position) of the expression at ``items[pos:]`` whose operators bind at least as
    tightly as ``_BINARY[level]``: precedence climbing over numbers, operators and parentheses."""
    if level == len(_BINARY):   # a unary operator, a number or a parenthesised expression
        item = items[pos] if pos < len(items) else None
        if item in ("+", "-", "!", "~"):
            value, pos = _parse(items, pos + 1, level)
            return {"+": value, "-": -value, "!": int(not value), "~": ~value}[item], pos
        if item == "(":
            value, pos = _parse(items, pos + 1)
            if pos >= len(items) or items[pos] != ")":
                raise ValueError("a ( is not closed")
            return value, pos + 1
        if isinstance(item, int):
            return item, pos + 1
        raise ValueError(f"expected a number, got {item!r}")
    value, pos = _parse(items, pos, level + 1)
    while pos < len(items) and items[pos] in _BINARY[level]:
        op = items[pos]
        right, pos = _parse(items, pos + 1, level + 1)
        value = _apply(op, value, right)
    return value, pos


def _lex(text: str, where: Token) -> list[tuple[str, str]]:
    """(kind, text) tokens of a #if expression: "defined", "num", "id" or "op"."""
    tokens: list[tuple[str, str]] = []
    pos = 0
    while text[pos:].strip():
        match = _EXPRESSION_TOKEN.match(text, pos)
        if match is None:
            raise ShaderError(f"{where.where()}: cannot evaluate `{text.strip()}` in this #if")
        pos = match.end()
        if match.group(1):
            tokens.append(("defined", "defined"))
        elif match.group(2):
            tokens.append(("num", match.group(2)))
        elif match.group(3):
            tokens.append(("id", match.group(3)))
        else:
            tokens.append(("op", match.group(4)))
    return tokens


def _c_integer(literal: str) -> int:
    """A C integer literal's value: 0x hexadecimal, a leading 0 octal, else decimal."""
    if literal[:2].lower() == "0x":
        return int(literal, 16)
    return int(literal, 8) if len(literal) > 1 and literal[0] == "0" else int(literal)


def _expanded(tokens: list[tuple[str, str]], macros: dict[str, str], where: Token,
              active: frozenset[str] = frozenset()) -> list[int | str]:
    """The numbers and operators of ``tokens`` once ``defined`` is read and macros are replaced by
    their bodies' tokens, as C does (``#define A 1+1`` makes ``A*2`` 3); a name in ``active`` (its
    own expansion) or naming no macro is 0."""
    items: list[int | str] = []
    i = 0
    while i < len(tokens):
        kind, value = tokens[i]
        if kind == "defined":
            if i + 1 < len(tokens) and tokens[i + 1][1] == "(":
                name, i = tokens[i + 2][1] if i + 2 < len(tokens) else "", i + 4
            else:
                name, i = tokens[i + 1][1] if i + 1 < len(tokens) else "", i + 2
            items.append(int(name in macros))
            continue
        i += 1
        if kind == "id":
            if i < len(tokens) and tokens[i][1] == "(" and value in macros:
                raise ShaderError(f"{where.where()}: a function-like macro ({value}) in #if is not supported")
            if value in macros and value not in active:
                items += _expanded(_lex(macros[value], where), macros, where, active | {value})
            else:
                items.append(0)
        elif kind == "num":
            try:
                items.append(_c_integer(value))
            except ValueError:
                raise ShaderError(f"{where.where()}: {value} is no integer this #if can read") from None
        else:
            items.append(value)
    return items


def _evaluate(text: str, macros: dict[str, str], where: Token, line_offset: int = 0) -> int:
    """The value of a #if / #elif expression, by C's rules (GLSL's preprocessor is C's);
    ``line_offset``: what #line moved the line numbers by."""
    items = _expanded(_lex(text, where), {**macros, "__LINE__": str(where.line + line_offset)}, where)
    try:
        result, end = _parse(items, 0)
        if end != len(items):
            raise ValueError(f"unexpected {items[end]!r}")
    except (ValueError, ZeroDivisionError) as exc:
        raise ShaderError(f"{where.where()}: cannot evaluate `{text.strip()}` in this #if ({exc})") from None
    return result


def integer_constant(text: str, constants: dict[str, int]) -> int | None:
    """The value of a constant integer expression in the code (a layout location, an array
    index: ``0``, ``00``, ``0u``, ``(0)``, ``LOC`` with ``#define LOC 0`` or ``const int LOC = 0``),
    by C's rules; None where it names anything else or is not one."""
    where = Token("op", text, "<constant>", 1, 1)
    try:
        lexed = _lex(text, where)
        if not lexed or any(kind == "defined" or (kind == "id" and value not in constants) for kind, value in lexed):
            return None
        return _evaluate(text, {name: str(value) for name, value in constants.items()}, where)
    except ShaderError:
        return None


def resolve_conditionals(tokens: list[Token]) -> list[Token]:
    """``tokens`` with only the branches GL would compile, and no #if/#ifdef/#else/#endif."""
    version, profile = program_version(tokens)
    # __FILE__ is GLSL's source string number: 0 for one string, until #line N M sets it to M
    macros: dict[str, str] = {"__VERSION__": str(version), "__FILE__": "0"}
    if profile == "es":   # GLSL ES defines GL_ES, and fragment shaders' high precision
        macros.update(GL_ES="1", GL_FRAGMENT_PRECISION_HIGH="1")
    elif version >= 150:   # every desktop profile defines GL_core_profile; compatibility adds its own
        macros.update({"GL_core_profile": "1", f"GL_{profile}_profile": "1"})
    out: list[Token] = []
    # per open #if: (this branch is taken, some branch was taken, the enclosing block is live, opener)
    stack: list[tuple[bool, bool, bool, Token]] = []
    line_offset = 0

    def live() -> bool:
        return all(taken for taken, _, _, _ in stack)

    for token in tokens:
        if token.kind != "pp":
            if live():
                # the program's version, not the one the dialect compiles it as (450)
                if token.text == "__VERSION__":
                    token = token.becomes(str(version), "num")
                elif token.text == "__LINE__":   # the program's line (as #line sets it), not the dialect's
                    token = token.becomes(str(token.line + line_offset), "num")
                elif token.text == "__FILE__":
                    token = token.becomes(macros["__FILE__"], "num")
                out.append(token)
            continue
        match = _DIRECTIVE.match(token.text)
        word, rest = (match.group(1), match.group(2)) if match else ("", "")
        if word in ("if", "ifdef", "ifndef"):
            enclosing = live()
            if word == "if":
                value = enclosing and bool(_evaluate(rest, macros, token, line_offset))
            else:
                name = rest.split()[0] if rest.split() else ""
                value = enclosing and ((name in macros) == (word == "ifdef"))
            stack.append((value, value, enclosing, token))
        elif word in ("elif", "else"):
            if not stack:
                raise ShaderError(f"{token.where()}: #{word} without #if")
            _, done, enclosing, opener = stack.pop()
            value = enclosing and not done and (word == "else" or bool(_evaluate(rest, macros, token, line_offset)))
            stack.append((value, done or value, enclosing, opener))
        elif word == "endif":
            if not stack:
                raise ShaderError(f"{token.where()}: #endif without #if")
            stack.pop()
        elif live():
            if word == "line" and rest.split() and rest.split()[0].isdigit():   # the next line is that number
                line_offset = int(rest.split()[0]) - (token.line + 1)
                if len(rest.split()) > 1 and rest.split()[1].isdigit():
                    macros["__FILE__"] = str(int(rest.split()[1]))
            if word == "define":
                definition = re.match(r"(\w+)(\([^)]*\))?\s*(.*)$", rest)
                if definition and not definition.group(2):
                    macros[definition.group(1)] = definition.group(3)
                elif definition:
                    macros[definition.group(1)] = "1"   # function-like: defined, not evaluable
            elif word == "undef":
                macros.pop(rest.strip(), None)
            text = re.sub(r"\b__VERSION__\b", str(version), token.text)
            out.append(token.becomes(re.sub(r"\b__FILE__\b", macros["__FILE__"], text) if word == "define" else text))
    if stack:
        raise ShaderError(f"{stack[-1][3].where()}: this #{_DIRECTIVE.match(stack[-1][3].text).group(1)} is never "
                          "closed by #endif")
    return out
