"""Values and text shown in messages: bounded in size and safe for a terminal.

A message may quote what a user wrote: a key of a task file, a value, an expression, a file
name. Such text is shown escaped (no raw newline that would forge a message line, no ANSI
escape, no bidirectional or other invisible control character) and cut to a bounded length;
a value is rendered without walking all of it (a YAML document whose aliases expand to
billions of items renders in microseconds).
"""

from __future__ import annotations

import reprlib
from typing import Any

#: Longest rendering of a value in a message (characters).
MAX_SHOWN = 80

#: Longest line of a message (characters); the rest is cut with a note.
MAX_LINE = 1000

_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxdict = 4
_REPR.maxlist = 6
_REPR.maxtuple = 6
_REPR.maxset = 6
_REPR.maxstring = MAX_SHOWN
_REPR.maxlong = 40
_REPR.maxother = MAX_SHOWN


def cut(text: str, limit: int = MAX_SHOWN) -> str:
    """``text`` cut to ``limit`` characters (the last three ``...`` when cut)."""
    return text if len(text) <= limit else text[: max(limit - 3, 0)] + "..."


def shown(value: Any, limit: int = MAX_SHOWN) -> str:
    """A bounded, escaped rendering of ``value`` (``repr`` style; a mapping by its keys).

    Never renders more than a few levels or items of a container, nor more than ``limit``
    characters; strings are quoted with their control characters escaped.
    """
    if isinstance(value, dict):  # a mapping: its keys are what a reader needs
        keys = list(_first(value, _REPR.maxdict + 1))
        items = [f"{_REPR.repr(k)}: …" for k in keys[: _REPR.maxdict]]
        if len(keys) > _REPR.maxdict:
            items.append("...")
        text = "{" + ", ".join(items) + "}"
    else:
        try:
            text = _REPR.repr(value)
        except Exception:  # a value whose repr fails: its type is enough
            text = f"<{type(value).__name__}>"
    return cut(printable(text), limit)


def _first(mapping: dict, n: int):
    for k, key in enumerate(mapping):
        if k >= n:
            return
        yield key


def printable(text: str) -> str:
    """``text`` with every control, format (bidirectional, zero-width), surrogate, private-use
    or unassigned character escaped as ``\\xNN``/``\\uNNNN``, and line and paragraph
    separators too; newlines included (a single line)."""
    out = []
    for ch in text:
        if ch.isprintable() and ch not in "\u2028\u2029":
            out.append(ch)
        elif ch == "\t":
            out.append(" ")
        else:
            out.append(_escape(ch))
    return "".join(out)


def printable_lines(text: str, max_line: int = MAX_LINE) -> str:
    """``text`` made safe line by line (``printable``), each line cut to ``max_line``."""
    return "\n".join(cut(printable(line), max_line) for line in text.split("\n"))


def _escape(ch: str) -> str:
    code = ord(ch)
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def is_plain_key(text: str) -> bool:
    """Whether a key can be shown as it is in a key path (ASCII letters, digits, ``_``,
    ``-``, ``*``; at most ``MAX_SHOWN`` characters)."""
    return 0 < len(text) <= MAX_SHOWN and all(
        ch.isascii() and (ch.isalnum() or ch in "_-*") for ch in text
    )
