"""The conditional part of the GLSL preprocessor, evaluated before the course dialect reads a program.

A program often declares things twice under ``#ifdef GL_ES`` / ``#else``, or branches on
``__VERSION__``. The dialect rewrites declarations, so it must see only the branch GL would
compile: this pass keeps the tokens of the taken branches and drops the conditional directives
(the compiler, reading ``#version 450``, would otherwise take other branches). ``__VERSION__`` is the
program's version; a GLSL ES program (``#version 100`` or ``300 es``) has ``GL_ES`` and
``GL_FRAGMENT_PRECISION_HIGH`` defined, a desktop one ``GL_core_profile`` from 1.50 on. ``#define
NAME value`` and ``#undef`` are followed; an identifier that names no macro is 0, and expressions
are evaluated by C's rules (``&&`` gives 0 or 1, ``/`` truncates toward zero), as in C.
"""

from __future__ import annotations

import re

from .errors import ShaderError
from .glsl_lexer import Token

_DIRECTIVE = re.compile(r"#\s*(\w+)\s*(.*)$")
_EXPRESSION_TOKEN = re.compile(
    r"\s*(?:(defined)\b|(0[xX][0-9a-fA-F]+|\d+)[uUlL]*|([A-Za-z_]\w*)|(\|\||&&|==|!=|<=|>=|<<|>>|[-+*/%<>!~&|^()]))")


def _program_version(tokens: list[Token]) -> tuple[int, bool]:
    """(the #version's number, whether it is GLSL ES: ``100`` or ``300 es``)."""
    for token in tokens:
        if token.kind == "pp":
            match = re.match(r"#\s*version\s+(\d+)\s*(\w*)", token.text)
            if match:
                return int(match.group(1)), match.group(1) == "100" or match.group(2) == "es"
    return 110, False


# Binary operators by precedence, lowest first (C's, which GLSL's preprocessor keeps).
_BINARY = [("||",), ("&&",), ("|",), ("^",), ("&",), ("==", "!="), ("<", ">", "<=", ">="), ("<<", ">>"),
           ("+", "-"), ("*", "/", "%")]


def _apply(op: str, a: int, b: int) -> int:
    """C's value of ``a op b`` on integers: logical results 0 or 1, division toward zero."""
    if op in ("/", "%"):
        if b == 0:
            raise ZeroDivisionError("division by zero")
        quotient = abs(a) // abs(b) * (1 if (a < 0) == (b < 0) else -1)
        return quotient if op == "/" else a - quotient * b
    return {"||": lambda: int(bool(a) or bool(b)), "&&": lambda: int(bool(a) and bool(b)),
            "|": lambda: a | b, "^": lambda: a ^ b, "&": lambda: a & b, "==": lambda: int(a == b),
            "!=": lambda: int(a != b), "<": lambda: int(a < b), ">": lambda: int(a > b),
            "<=": lambda: int(a <= b), ">=": lambda: int(a >= b), "<<": lambda: a << b, ">>": lambda: a >> b,
            "+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b}[op]()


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


def _evaluate(text: str, macros: dict[str, str], where: Token) -> int:
    """The value of a #if / #elif expression, by C's rules (GLSL's preprocessor is C's)."""
    tokens: list[tuple[str, str]] = []
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        match = _EXPRESSION_TOKEN.match(text, pos)
        if match is None:
            raise ShaderError(f"{where.where()}: cannot evaluate `{text.strip()}` in this #if")
        pos = match.end()
        if match.group(1):
            tokens.append(("defined", "defined"))
        elif match.group(2):
            tokens.append(("num", str(int(match.group(2), 0))))
        elif match.group(3):
            tokens.append(("id", match.group(3)))
        else:
            tokens.append(("op", match.group(4)))
    # defined X / defined(X), then macros expanded (once, object-like, each to its own value)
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
        if kind == "id":
            body = macros.get(value, "0").strip() or "0"
            if i + 1 < len(tokens) and tokens[i + 1][1] == "(":
                raise ShaderError(f"{where.where()}: a function-like macro ({value}) in #if is not supported")
            items.append(_evaluate(body, {k: v for k, v in macros.items() if k != value}, where))
            i += 1
            continue
        items.append(int(value) if kind == "num" else value)
        i += 1
    try:
        result, end = _parse(items, 0)
        if end != len(items):
            raise ValueError(f"unexpected {items[end]!r}")
    except (ValueError, ZeroDivisionError) as exc:
        raise ShaderError(f"{where.where()}: cannot evaluate `{text.strip()}` in this #if ({exc})") from None
    return result


def resolve_conditionals(tokens: list[Token]) -> list[Token]:
    """``tokens`` with only the branches GL would compile, and no #if/#ifdef/#else/#endif."""
    version, es = _program_version(tokens)
    macros: dict[str, str] = {"__VERSION__": str(version)}
    if es:   # GLSL ES defines GL_ES, and fragment shaders' high precision
        macros.update(GL_ES="1", GL_FRAGMENT_PRECISION_HIGH="1")
    elif version >= 150:
        macros["GL_core_profile"] = "1"
    out: list[Token] = []
    # per open #if: (this branch is taken, some branch was taken, the enclosing block is live, opener)
    stack: list[tuple[bool, bool, bool, Token]] = []

    def live() -> bool:
        return all(taken for taken, _, _, _ in stack)

    for token in tokens:
        if token.kind != "pp":
            if live():
                # the program's version, not the one the dialect compiles it as (450)
                out.append(token.becomes(str(version), "num") if token.text == "__VERSION__" else token)
            continue
        match = _DIRECTIVE.match(token.text)
        word, rest = (match.group(1), match.group(2)) if match else ("", "")
        if word in ("if", "ifdef", "ifndef"):
            enclosing = live()
            if word == "if":
                value = enclosing and bool(_evaluate(rest, macros, token))
            else:
                name = rest.split()[0] if rest.split() else ""
                value = enclosing and ((name in macros) == (word == "ifdef"))
            stack.append((value, value, enclosing, token))
        elif word in ("elif", "else"):
            if not stack:
                raise ShaderError(f"{token.where()}: #{word} without #if")
            _, done, enclosing, opener = stack.pop()
            value = enclosing and not done and (word == "else" or bool(_evaluate(rest, macros, token)))
            stack.append((value, done or value, enclosing, opener))
        elif word == "endif":
            if not stack:
                raise ShaderError(f"{token.where()}: #endif without #if")
            stack.pop()
        elif live():
            if word == "define":
                definition = re.match(r"(\w+)(\([^)]*\))?\s*(.*)$", rest)
                if definition and not definition.group(2):
                    macros[definition.group(1)] = definition.group(3)
                elif definition:
                    macros[definition.group(1)] = "1"   # function-like: defined, not evaluable
            elif word == "undef":
                macros.pop(rest.strip(), None)
            out.append(token.becomes(re.sub(r"\b__VERSION__\b", str(version), token.text)))
    if stack:
        raise ShaderError(f"{stack[-1][3].where()}: this #{_DIRECTIVE.match(stack[-1][3].text).group(1)} is never "
                          "closed by #endif")
    return out
