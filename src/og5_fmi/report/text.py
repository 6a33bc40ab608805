"""User strings made safe for where the report puts them: Markdown, figure text, the console.

Names from a configuration or a catalogue (motors, cases, files) are data, never markup.
The report's Markdown template escapes every text it writes with :func:`md_text` (and the
start of a block with :func:`md_lead`, code with :func:`md_code`), only where Markdown would
read a character as markup, so ``report.md`` reads as it is written; the HTML template
escapes with Jinja2's autoescape. Figure text goes through :func:`plot_text` (no mathtext),
console text through :func:`console_text` (no escape sequences).
"""

from __future__ import annotations

import re

__all__ = ["console_text", "md_code", "md_lead", "md_target", "md_text", "plot_text"]

#: Characters that are markup anywhere in a line (code, emphasis, strikethrough, math,
#: headings): backslash-escaped.
_MD_SPECIAL = re.compile(r"([\\`*~$#])")
#: In a link's or image's text, brackets too (they would end it).
_MD_LINK = re.compile(r"([\\`*~$#\[\]])")
#: What is markup only before what follows: ``<`` opening raw HTML or an autolink (not
#: before a blank: ``< 5``), ``&`` an entity.
_MD_BEFORE = re.compile(r"<(?=\S)|&(?=[A-Za-z0-9#])")
#: ``](`` closing the text of a link or image (with no ``[`` at the start of a block,
#: :func:`md_lead`, there is no link definition for any other form of link).
_MD_CLOSE = re.compile(r"\](?=\()")
#: An underscore that can open or close emphasis: not between two letters or digits
#: (``holding_brake`` stays as it is; CommonMark never reads an intraword ``_`` as markup).
_MD_UNDERSCORE = re.compile(r"(?<![^\W_])_|_(?![^\W_])")
#: What is markup only at the start of a block: a list item (``-``, ``+``, ``1.``, ``1)``),
#: a thematic break (``---``), a quote, a link definition or task box (``[``).
_MD_LEADING = re.compile(r"^(-|\+(?=\s|$)|>|\[|\d{1,9}(?=[.)](?:\s|$)))")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def _printable(text: str) -> str:
    """``text`` on one line: line breaks and tabs as spaces, other control characters
    (terminal escape sequences, NUL) as U+FFFD."""
    return _CONTROL.sub(lambda m: " " if m.group() in "\t\n\r\x0b\x0c\u2028\u2029"
                        else "\ufffd", text)


def md_text(value: object, cell: bool = False, link: bool = False) -> str:
    """``value`` as literal Markdown text inside a line: on one line (a line break in a name
    must not start a heading, table or list), each character that would be markup there
    backslash-escaped (``|`` in a table ``cell``, brackets in a ``link``'s text), every
    other character as it is (parentheses, brackets, ``!``, ``-``)."""
    text = (_MD_LINK if link else _MD_SPECIAL).sub(r"\\\1", _printable(str(value)))
    text = _MD_BEFORE.sub(lambda m: "\\" + m.group(), text)
    text = text if link else _MD_CLOSE.sub(r"\\]", text)
    text = _MD_UNDERSCORE.sub(r"\\_", text)
    return text.replace("|", "\\|") if cell else text


def md_lead(line: str) -> str:
    """A rendered line that starts a block (a paragraph, a list item): leading blanks
    dropped (four would make it code), and its first character escaped if it would start a
    list, a thematic break or a quote there."""
    return _MD_LEADING.sub(lambda m: m.group() + "\\" if m.group()[0].isdigit()
                           else "\\" + m.group(), line.lstrip(" "), count=1)


def md_code(value: object, cell: bool = False) -> str:
    """``value`` as a Markdown code span, fenced by more backticks than it holds (backslash
    escapes do not work in code), ``|`` escaped in a table ``cell``."""
    text = _printable(str(value))
    text = text.replace("|", "\\|") if cell else text
    run = max((len(r) for r in re.findall("`+", text)), default=0)
    fence = "`" * (run + 1)
    pad = " " if text.startswith("`") or text.endswith("`") or (
        text.startswith(" ") and text.endswith(" ") and text.strip()) else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def md_target(path: str) -> str:
    """A relative path as a Markdown link destination inside ``<...>``: one line, ``\\``,
    ``<`` and ``>`` escaped (any other character is literal there)."""
    return re.sub(r"([\\<>])", r"\\\1", _printable(path))


def plot_text(value: object) -> str:
    """``value`` as literal matplotlib text: ``$`` escaped (no mathtext), one line, and a
    leading underscore guarded (matplotlib hides legend labels that start with one)."""
    text = _printable(str(value)).replace("$", r"\$")
    return "\u200b" + text if text.startswith("_") else text


def console_text(value: object) -> str:
    """``value`` for a terminal: one line, no control characters (no escape sequences)."""
    return _printable(str(value))
