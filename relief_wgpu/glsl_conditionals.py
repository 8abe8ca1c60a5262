"""The conditional part of the GLSL preprocessor, evaluated before the course dialect reads a program.

A program often declares things twice under ``#ifdef GL_ES`` / ``#else``, or branches on
``__VERSION__``. The dialect rewrites declarations, so it must see only the branch GL would
compile: this pass keeps the tokens of the taken branches and drops the conditional directives
(the compiler, reading ``#version 450``, would otherwise take other branches). Desktop GL is what
is emulated: ``GL_ES`` is undefined, ``__VERSION__`` is the program's version, and ``GL_core_profile``
is defined from 1.50 on. ``#define NAME value`` and ``#undef`` are followed; an identifier that
names no macro is 0, as in C.
"""

from __future__ import annotations

import re

from .errors import ShaderError
from .glsl_lexer import Token

_DIRECTIVE = re.compile(r"#\s*(\w+)\s*(.*)$")
_EXPRESSION_TOKEN = re.compile(
    r"\s*(?:(defined)\b|(0[xX][0-9a-fA-F]+|\d+)[uUlL]*|([A-Za-z_]\w*)|(\|\||&&|==|!=|<=|>=|<<|>>|[-+*/%<>!~&|^()]))")


def _program_version(tokens: list[Token]) -> int:
    for token in tokens:
        if token.kind == "pp":
            match = re.match(r"#\s*version\s+(\d+)", token.text)
            if match:
                return int(match.group(1))
    return 110


def _evaluate(text: str, macros: dict[str, str], where: Token) -> int:
    """The value of a #if / #elif expression."""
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
    # defined X / defined(X), then macros expanded (once, object-like), then Python evaluates it
    out: list[str] = []
    i = 0
    while i < len(tokens):
        kind, value = tokens[i]
        if kind == "defined":
            if i + 1 < len(tokens) and tokens[i + 1][1] == "(":
                name, i = tokens[i + 2][1] if i + 2 < len(tokens) else "", i + 4
            else:
                name, i = tokens[i + 1][1] if i + 1 < len(tokens) else "", i + 2
            out.append("1" if name in macros else "0")
            continue
        if kind == "id":
            body = macros.get(value, "0").strip() or "0"
            if i + 1 < len(tokens) and tokens[i + 1][1] == "(":
                raise ShaderError(f"{where.where()}: a function-like macro ({value}) in #if is not supported")
            out.append(f"({_evaluate(body, {k: v for k, v in macros.items() if k != value}, where)})")
            i += 1
            continue
        out.append({"&&": " and ", "||": " or ", "!": " not ", "/": "//"}.get(value, value) if kind == "op" else value)
        i += 1
    expression = "".join(out)
    try:
        # the expression holds only numbers, operators and parentheses by now
        return int(eval(expression, {"__builtins__": {}}, {}))
    except Exception as exc:
        raise ShaderError(f"{where.where()}: cannot evaluate `{text.strip()}` in this #if ({exc})") from None


def resolve_conditionals(tokens: list[Token]) -> list[Token]:
    """``tokens`` with only the branches GL would compile, and no #if/#ifdef/#else/#endif."""
    version = _program_version(tokens)
    macros: dict[str, str] = {"__VERSION__": str(version)}
    if version >= 150:
        macros["GL_core_profile"] = "1"
    out: list[Token] = []
    # per open #if: (this branch is taken, some branch was taken, the enclosing block is live, opener)
    stack: list[tuple[bool, bool, bool, Token]] = []

    def live() -> bool:
        return all(taken for taken, _, _, _ in stack)

    for token in tokens:
        if token.kind != "pp":
            if live():
                out.append(token)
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
            out.append(token)
    if stack:
        raise ShaderError(f"{stack[-1][3].where()}: this #{_DIRECTIVE.match(stack[-1][3].text).group(1)} is never "
                          "closed by #endif")
    return out
