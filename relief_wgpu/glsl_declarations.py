"""Top-level GLSL constructs (directives, declarations, functions, prototypes) as token lists, and
declarations taken apart into qualifiers, type and declarators; uniform initialisers evaluated."""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass

from .errors import ShaderError
from .glsl_lexer import Token, matching, split_top_level
from .glsl_names import DOUBLE_TYPES, PRECISION, QUALIFIERS
from .std140 import basic


@dataclass
class Item:
    """A top-level construct: a directive, a declaration, a struct, a function (or prototype)."""

    kind: str            # 'pp', 'decl', 'func', 'proto'
    tokens: list[Token]


def top_level_items(tokens: list[Token]) -> list[Item]:
    items: list[Item] = []
    i = 0
    while i < len(tokens):
        if tokens[i].kind == "pp":
            items.append(Item("pp", [tokens[i]]))
            i += 1
            continue
        j, kind = i, "decl"
        while j < len(tokens):
            t = tokens[j]
            if t.kind == "op" and t.text in "([":
                j = matching(tokens, j) + 1
                continue
            if t.kind == "op" and t.text == "{":
                previous = tokens[j - 1] if j > i else None
                close = matching(tokens, j)
                if previous is not None and previous.text == ")":  # a function body
                    kind = "func"
                    j = close
                    break
                j = close + 1
                continue
            if t.kind == "op" and t.text == ";":
                break
            if t.kind == "op" and t.text == "}":
                raise ShaderError(f"{t.where()}: unexpected '}}'")
            j += 1
        if j >= len(tokens):
            raise ShaderError(f"{tokens[i].where()}: this declaration never ends (a ';' is missing?)")
        body = tokens[i:j + 1]
        if kind == "decl" and any(t.text == "(" for t in body) and is_prototype(body):
            kind = "proto"
        items.append(Item(kind, body))
        i = j + 1
    return items


def is_prototype(tokens: list[Token]) -> bool:
    """``vec4 f(sampler2D s, vec2 uv);``: a type, a name, a parenthesised list, nothing after."""
    words = [t for t in tokens if t.text not in PRECISION]
    for k in range(len(words) - 1):
        if words[k].text == "(":
            return (k >= 2 and words[k - 1].kind == "id" and words[k - 2].kind == "id"
                    and words[k - 2].text not in ("uniform", "=")
                    and matching(words, k) == len(words) - 2)
        if words[k].text in ("=", "{"):
            return False
    return False


@dataclass
class Decl:
    """A declaration taken apart: ``layout(...) qualifiers TYPE[array] declarator, ...;``, with the
    member list of a struct or block (``type.kind`` is then 'struct' or 'block')."""

    qualifiers: list[Token]
    layout: list[Token]
    type: Token
    type_array: list[Token]
    declarators: list[list[Token]]
    body: list[Token] | None       # struct or interface block members
    first: Token


def parse_decl(tokens: list[Token]) -> Decl | None:
    """The parts of a declaration item (None for one that is only qualifiers)."""
    if tokens and tokens[-1].text == ";":
        tokens = tokens[:-1]
    i, qualifiers, layout = 0, [], []
    while i < len(tokens) and tokens[i].kind == "id" and (tokens[i].text in QUALIFIERS or tokens[i].text == "layout"):
        if tokens[i].text == "layout":
            if i + 1 >= len(tokens) or tokens[i + 1].text != "(":
                raise ShaderError(f"{tokens[i].where()}: layout needs a '(' list")
            close = matching(tokens, i + 1)
            layout = tokens[i:close + 1]
            i = close + 1
            continue
        qualifiers.append(tokens[i])
        i += 1
    if i >= len(tokens):
        return None
    type_token = tokens[i]
    i += 1
    body = None
    if type_token.text == "struct":
        if i < len(tokens) and tokens[i].kind == "id":
            type_token = tokens[i].becomes(tokens[i].text)
            i += 1
        if i >= len(tokens) or tokens[i].text != "{":
            raise ShaderError(f"{type_token.where()}: a struct needs a {{ member list }}")
        close = matching(tokens, i)
        body = tokens[i + 1:close]
        i = close + 1
        type_token = type_token.becomes(type_token.text, "struct")
    elif i < len(tokens) and tokens[i].text == "{":
        close = matching(tokens, i)
        body = tokens[i + 1:close]
        i = close + 1
        type_token = type_token.becomes(type_token.text, "block")
    type_array: list[Token] = []
    if i < len(tokens) and tokens[i].text == "[":
        close = matching(tokens, i)
        type_array = tokens[i + 1:close]
        i = close + 1
    rest = tokens[i:]
    declarators = [part for part in split_top_level(rest) if part] if rest else []
    return Decl(qualifiers, layout, type_token, type_array, declarators, body, tokens[0])


def declarator(tokens: list[Token]) -> tuple[Token, list[Token] | None, list[Token]]:
    """(name, array size tokens or None, initialiser tokens) of one declarator."""
    name = tokens[0]
    if name.kind != "id":
        raise ShaderError(f"{name.where()}: expected a name, found {name.text!r}")
    array, i = None, 1
    if i < len(tokens) and tokens[i].text == "[":
        close = matching(tokens, i)
        array = tokens[i + 1:close]
        i = close + 1
    init: list[Token] = []
    if i < len(tokens):
        if tokens[i].text != "=":
            raise ShaderError(f"{tokens[i].where()}: unexpected {tokens[i].text!r} after {name.text!r}")
        init = tokens[i + 1:]
    return name, array, init


# The arithmetic a uniform's initialiser may hold, loosest-binding first.
ARITHMETIC = ({"+": operator.add, "-": operator.sub}, {"*": operator.mul, "/": operator.truediv})


def constant_value(tokens: list[Token], name: Token, structs: set[str]) -> object:
    """The numbers of a uniform's initialiser: a number (or arithmetic of numbers), true/false, or
    constructors of them."""
    text = " ".join(t.text for t in tokens)
    position = 0

    def fail() -> ShaderError:
        return ShaderError(f"{name.where()}: the initialiser of uniform {name.text!r} ({text}) must be numbers "
                           "(1.0 / 4.0 too), true/false or constructors of them (vec3(1.0, 0.5, 0.0)), not names of "
                           f"constants or macros; or leave it out and give --uniform {name.text}=VALUE")

    def parse(level: int = 0) -> object:
        """Sums of products of numbers (1.0 / 4.0), or one constructor: what a GLSL constant
        expression of literals is; arithmetic on constructors is not taken."""
        nonlocal position
        if level == len(ARITHMETIC):
            return term()
        value = parse(level + 1)
        while position < len(tokens) and tokens[position].text in ARITHMETIC[level]:
            apply = ARITHMETIC[level][tokens[position].text]
            position += 1
            right = parse(level + 1)
            if not (isinstance(value, float) and isinstance(right, float)) or (apply is operator.truediv and not right):
                raise fail()
            value = apply(value, right)
        return value

    def term() -> object:
        nonlocal position
        if position >= len(tokens):
            raise fail()
        t = tokens[position]
        sign = 1.0
        while t.text in ("-", "+"):
            sign = -sign if t.text == "-" else sign
            position += 1
            if position >= len(tokens):
                raise fail()
            t = tokens[position]
        if t.kind == "num":
            position += 1
            number = t.text.rstrip("fFuUlL")
            value = float(int(number, 0)) if re.match(r"^0[xX]", number) else float(number)
            return sign * value
        if t.text in ("true", "false"):
            position += 1
            return 1.0 if t.text == "true" else 0.0
        if t.text == "(":   # a parenthesised expression
            close = matching(tokens, position)
            position += 1
            value = parse()
            if position != close or not isinstance(value, float):
                raise fail()
            position = close + 1
            return sign * value
        if t.kind == "id" and position + 1 < len(tokens) and tokens[position + 1].text in ("(", "["):
            constructor = DOUBLE_TYPES.get(t.text, t.text)
            if basic(constructor) is None and constructor not in structs:
                raise fail()
            position += 1
            if tokens[position].text == "[":  # float[3](...)
                position = matching(tokens, position) + 1
                constructor += "[]"
            if position >= len(tokens) or tokens[position].text != "(":
                raise fail()
            close = matching(tokens, position)
            position += 1
            args = []
            while position < close:
                args.append(parse())
                if position < close and tokens[position].text == ",":
                    position += 1
                elif position != close:
                    raise fail()
            position = close + 1
            return {"constructor": constructor, "args": args, "sign": sign}
        raise fail()

    value = parse()
    if position != len(tokens):
        raise fail()
    return value
