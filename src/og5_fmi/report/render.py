"""A report :class:`~og5_fmi.report.document.Document` as Markdown and as self-contained
HTML, through the package's Jinja2 templates (``templates/report.md.j2``,
``templates/report.html.j2``).

Markdown: every text escaped only where Markdown would read it as markup
(:mod:`og5_fmi.report.text`'s filters), so ``report.md`` reads as written. HTML: Jinja2's
autoescape, the verdict cells coloured (:func:`verdict_class`), and only the figures this
run wrote embedded (base64 PNG), each resolved inside the output folder
(:func:`embeddable_figure`): a path in a document never makes this read another file.
"""

from __future__ import annotations

import base64
import os
from collections.abc import Callable, Collection
from functools import cache
from pathlib import Path

from og5_fmi.report.document import Document, Inline, plain
from og5_fmi.report.text import console_text, md_code, md_lead, md_target, md_text

__all__ = ["embeddable_figure", "html_report", "markdown_report", "md_inline", "verdict_class"]


def md_inline(content: Inline, cell: bool = False) -> str:
    """Spans as Markdown (in a table ``cell`` or not): text escaped
    (:func:`~og5_fmi.report.text.md_text`; neighbouring plain spans as one text, so no markup
    forms across them), bold as ``**...**``, code as a code span."""
    out: list[str] = []
    text: list[str] = []  # the plain spans since the last styled one
    for s in content:
        if not s.style:
            text.append(s.text)
            continue
        out.append(md_text("".join(text), cell))
        text = []
        out.append(_md_strong(s.text, cell) if s.style == "strong" else md_code(s.text, cell))
    return "".join([*out, md_text("".join(text), cell)])


def _md_strong(text: str, cell: bool) -> str:
    """Bold text, its blanks at either end outside the ``**`` (which must touch the text)."""
    text = console_text(text)  # one line: a line break is a blank
    core = text.strip()
    if not core:
        return md_text(text, cell)
    head, tail = text[:len(text) - len(text.lstrip())], text[len(text.rstrip()):]
    return f"{head}**{md_text(core, cell)}**{tail}"


def _md_cell(content: Inline) -> str:
    return md_inline(content, cell=True)


def _md_alt(text: str) -> str:
    return md_text(text, link=True)


def verdict_class(cell: Inline | str) -> str | None:
    """The colour class of a table cell holding a verdict: ``"ok"`` (passes), ``"warn"``
    (passes with a low reserve), ``"fail"`` (fails), None for any other cell."""
    text = (cell if isinstance(cell, str) else plain(cell)).strip().lower()
    if text.startswith("ok") or text == "yes":
        return "warn" if "low reserve" in text else "ok"
    if text.startswith(("fail", "fails")) or text in ("no", "not suitable"):
        return "fail"
    return None


def embeddable_figure(base: str | os.PathLike, rel: str) -> Path | None:
    """``base / rel`` if it is a regular file inside ``base`` reached without a symbolic
    link, ``..`` or an absolute path; None otherwise."""
    parts = Path(rel).parts
    if not parts or Path(rel).is_absolute() or ".." in parts:
        return None
    root = Path(base).resolve()
    path = root.joinpath(*parts)
    probe = root
    for part in parts:
        probe = probe / part
        if probe.is_symlink():
            return None
    if not path.is_file() or not path.resolve().is_relative_to(root):
        return None
    return path


@cache
def _environment(html: bool):
    """The Jinja2 environment of one output: HTML with autoescape, Markdown with the
    Markdown filters (and no HTML escaping: Markdown is not HTML)."""
    import jinja2  # not at import: keeps `og5 table1` light

    env = jinja2.Environment(loader=jinja2.PackageLoader("og5_fmi.report", "templates"),
                             autoescape=html, undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters.update(text=console_text, verdict=verdict_class)
    if not html:
        env.filters.update(inline=md_inline, cell=_md_cell, lead=md_lead, md=md_text,
                           alt=_md_alt, target=md_target)
    return env


def markdown_report(doc: Document) -> str:
    """``doc`` as Markdown (``templates/report.md.j2``)."""
    return _environment(False).get_template("report.md.j2").render(doc=doc)


def _embedder(base: str | os.PathLike, figures: Collection[str]) -> Callable[[str], str | None]:
    allowed = set(figures)

    def embed(rel: str) -> str | None:
        path = embeddable_figure(base, rel) if rel in allowed else None
        if path is None:
            return None
        return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()

    return embed


def html_report(doc: Document, base: str | os.PathLike, figures: Collection[str] = ()) -> str:
    """``doc`` as one self-contained HTML page (``templates/report.html.j2``).

    Parameters
    ----------
    doc : Document
        The report.
    base : path
        Folder the figure paths are relative to.
    figures : collection of str
        The relative paths of the figures the writer produced in this run: only these are
        embedded (and only inside ``base``); any other figure becomes a note.
    """
    return _environment(True).get_template("report.html.j2").render(
        doc=doc, embed=_embedder(base, figures))
