"""Words of an NC program block: the tokenizer of :mod:`og5_fmi.analysis.gcode`.

A word is an address (a letter, or ``A3=``, ``B3=``, ``C3=``) followed by a number
``[+-]digits[.digits]`` (no exponent: ``X1E4`` is not a number but two words); letters are
case-insensitive. Comments ``( ... )`` (not nested) and ``; ...`` are removed first. Only
the words :mod:`~og5_fmi.analysis.gcode` interprets are accepted; anything else is a
:class:`BlockError` naming the word.
"""

from __future__ import annotations

import math
import re

__all__ = ["BlockError", "tokenize"]

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)"
_WORD = re.compile(rf"\s*(A3=|B3=|C3=|[A-Z])\s*({_NUMBER})")
_LETTERS = set("GMNFXYZIJKRAB") | {"A3=", "B3=", "C3="}
_G_CODES = {0, 1, 2, 3, 17, 18, 19, 20, 21, 90, 91}
_G_GROUPS = ({0, 1, 2, 3}, {17, 18, 19}, {20, 21}, {90, 91})
_M_CODES = {2, 30}  # end of program: accepted, nothing to do
_ABSURD = 1e6  # |value| above this (mm, in, deg, mm/min) is a typo, not a program


class BlockError(Exception):
    """A block's fault, without the program and line (the reader adds them)."""


def _strip_comments(text: str) -> str:
    """The block with ``( ... )`` and ``; ...`` comments blanked out (a comment may hold
    ``;``); each comment becomes as many spaces, so columns stay those of the line."""
    out = []
    rest = text
    while rest:
        m = re.search(r"[(;)]", rest)
        if m is None:
            out.append(rest)
            break
        out.append(rest[:m.start()])
        if m.group() == ";":
            break
        if m.group() == ")":
            raise BlockError("')' without '('")
        close = rest.find(")", m.end())
        if close < 0:
            raise BlockError("comment '(' is not closed")
        out.append(" " * (close + 1 - m.start()))
        rest = rest[close + 1:]
    return "".join(out)


def _check_word(address: str, word: str, value: float) -> None:
    """Refuse unknown words, non-finite or absurd numbers and unsupported G/M codes."""
    if address not in _LETTERS:
        raise BlockError(f"unsupported word {word}")
    if not math.isfinite(value):
        raise BlockError(f"{word[:12]}... is not a finite number")
    if abs(value) > _ABSURD and address != "N":
        raise BlockError(f"{word}: |value| > {_ABSURD:g} is absurd")
    codes = {"G": _G_CODES, "M": _M_CODES}.get(address)
    if codes is not None and (value != int(value) or int(value) not in codes):
        raise BlockError(f"unsupported word {word}")


def tokenize(text: str) -> tuple[set[int], dict[str, float]]:
    """A block's G codes and its other words.

    Parameters
    ----------
    text : str
        One line of the program.

    Returns
    -------
    gs : set of int
        The G codes (each supported, at most one per modal group).
    words : dict
        ``{address: value}`` of the other words in program units (N and M dropped).

    Raises
    ------
    BlockError
        For an unknown word, an unsupported G or M code, a repeated word, conflicting G
        codes, a non-finite or absurd number or an unclosed comment.
    """
    body = _strip_comments(text).upper()
    gs: set[int] = set()
    words: dict[str, float] = {}
    pos = 0
    while body[pos:].strip():
        m = _WORD.match(body, pos)
        if m is None:
            # The column, not the text: the file may be anything given by mistake.
            col = pos + len(body[pos:]) - len(body[pos:].lstrip()) + 1
            raise BlockError(f"column {col}: not a G-code word (a letter and a number)")
        pos = m.end()
        address, value = m.group(1), float(m.group(2))
        _check_word(address, address + m.group(2), value)
        if address == "G":
            gs.add(int(value))
        elif address in words:
            raise BlockError(f"word {address} given twice")
        elif address not in ("N", "M"):
            words[address] = value
    for group in _G_GROUPS:
        if len(gs & group) > 1:
            raise BlockError("conflicting words " + " and ".join(f"G{g}" for g in
                                                                   sorted(gs & group)))
    return gs, words
