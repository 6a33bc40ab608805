"""The report as a document: sections with headings, paragraphs, tables, lists and figures.

The report writers build a :class:`Document` from the results (every number formatted,
every name as it is: plain text, never markup); :mod:`og5_fmi.report.render` renders it
through the package's templates as Markdown (``report.md``) and as self-contained HTML
(``report.html``). Inline markup is a :class:`Span`'s style (bold, code), so a name from a
configuration can never become markup: the templates escape text for where it goes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, Union

__all__ = ["Block", "Bullets", "Document", "Figure", "Inline", "Paragraph", "Section", "Span",
           "Table", "bullets", "code", "inline", "paragraph", "plain", "section", "strong",
           "table"]


@dataclass(frozen=True)
class Span:
    """A run of text: plain, bold (``"strong"``) or code (``"code"``)."""

    text: str
    style: Literal["", "strong", "code"] = ""


#: A line of text: its spans in order.
Inline = tuple[Span, ...]

#: What a span or a cell may be given as: a string (plain text), a span or spans.
Parts = Union[str, Span, Sequence[Span]]  # noqa: UP007


def inline(*parts: Parts) -> Inline:
    """The spans of ``parts``: a string is plain text, a span itself, a sequence its spans."""
    out: list[Span] = []
    for p in parts:
        if isinstance(p, str):
            out.append(Span(p))
        elif isinstance(p, Span):
            out.append(p)
        else:
            out.extend(p)
    return tuple(s for s in out if s.text)


def strong(text: object) -> Span:
    """Bold text."""
    return Span(str(text), "strong")


def code(text: object) -> Span:
    """Text in a code face (a file, a key, a module)."""
    return Span(str(text), "code")


def plain(content: Inline) -> str:
    """The text of spans, without their styles."""
    return "".join(s.text for s in content)


@dataclass(frozen=True)
class Paragraph:
    """A paragraph (one line of spans)."""

    content: Inline
    kind: ClassVar[str] = "paragraph"


@dataclass(frozen=True)
class Bullets:
    """A bulleted list, an item a line of spans."""

    items: tuple[Inline, ...]
    kind: ClassVar[str] = "bullets"


@dataclass(frozen=True)
class Table:
    """A table: a header row and body rows, each cell a line of spans."""

    header: tuple[Inline, ...]
    rows: tuple[tuple[Inline, ...], ...]
    kind: ClassVar[str] = "table"


@dataclass(frozen=True)
class Figure:
    """A figure this run wrote, at ``path`` relative to the output folder."""

    alt: str
    path: str
    kind: ClassVar[str] = "figure"


@dataclass(frozen=True)
class Section:
    """A heading of ``level`` (2: a section of the report, 3 and 4 below it) and what it
    holds, subsections included."""

    level: int
    title: Inline
    blocks: tuple[Block, ...]
    kind: ClassVar[str] = "section"


#: What a section or the document holds.
Block = Union[Paragraph, Bullets, Table, Figure, Section]  # noqa: UP007


@dataclass(frozen=True)
class Document:
    """A report: its title and blocks (sections, mostly)."""

    title: str
    blocks: tuple[Block, ...]


def paragraph(*parts: Parts) -> Paragraph:
    """A paragraph of ``parts`` (see :func:`inline`)."""
    return Paragraph(inline(*parts))


def bullets(items: Iterable[Parts]) -> Bullets:
    """A list, one item per element (a string, a span or spans)."""
    return Bullets(tuple(inline(i) for i in items))


def table(header: Sequence[Parts], rows: Iterable[Sequence[Parts]]) -> Table:
    """A table from its header cells and rows of cells (see :func:`inline`)."""
    return Table(tuple(inline(h) for h in header),
                 tuple(tuple(inline(c) for c in row) for row in rows))


def section(level: int, title: Parts, blocks: Iterable[Block | None]) -> Section:
    """A section with its blocks (None left out: an optional block not there)."""
    return Section(level, inline(title), tuple(b for b in blocks if b is not None))
