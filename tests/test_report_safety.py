"""Hostile configuration content never becomes markup or pulls a file into the report: the
report is a document of plain text (report/document.py) that the templates escape for where
it goes (Markdown: report/text.py's filters; HTML: Jinja2's autoescape); report.html embeds
only the run's own figures. report.md is checked as a CommonMark (GFM tables) parser reads it."""

import base64
import html
import re
import zipfile
from pathlib import Path
from urllib.parse import unquote
from xml.etree import ElementTree

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from markdown_it import MarkdownIt

from og5_fmi.analysis.catalog import default_catalog_file
from og5_fmi.report import study_verdict, write_study
from og5_fmi.report.document import (
    Document,
    Figure,
    bullets,
    code,
    inline,
    paragraph,
    section,
    strong,
    table,
)
from og5_fmi.report.render import embeddable_figure, html_report, markdown_report
from og5_fmi.report.text import console_text, md_text, plot_text
from og5_fmi.study import load_config, run_study

PNG = b"\x89PNG\r\n\x1a\n" + b"figure bytes of this run"
#: A CommonMark parser with GFM tables and strikethrough: what a reader of report.md sees.
COMMONMARK = MarkdownIt("commonmark").enable("table").enable("strikethrough")
#: The elements the document model makes (HTML template and Markdown parsed alike).
OWN_TAGS = {"h1", "h2", "table", "thead", "tbody", "tr", "th", "td", "ul", "li", "p",
            "strong", "code"}


def _body(page: str) -> str:
    return page.split("<body>", 1)[1] if "<body>" in page else page


def _texts(page: str, tag: str) -> list[str]:
    """The text of every ``tag`` element of ``page`` (entities decoded)."""
    return [html.unescape(t) for t in
            re.findall(rf"<{tag}(?: class=\"\w+\")?>(.*?)</{tag}>", _body(page), re.S)]


def _sources(page: str) -> list[str]:
    """The paths of the images of ``page`` (a parser's HTML of Markdown: URL-encoded)."""
    return [unquote(html.unescape(p)) for p in re.findall(r'<img src="([^"]*)"', page)]


def _probe(s: str) -> Document:
    """``s`` in every place the report puts a name: a title, a heading, a header and a body
    cell, a list item, inside and at the start of a paragraph, bold and as code."""
    return Document(s, (section(2, s, [
        table([s, "b"], [[s, "x"], [strong(s), code(s)]]), bullets([s, inline("- ", strong(s))]),
        paragraph("see ", s, " here"), paragraph(s), paragraph(strong(s), " and ", code(s))]),))


def _check_probe(page: str, s: str, strip: bool) -> None:
    """``page`` (HTML, from the template or parsed from the Markdown) shows ``s`` as text
    in each place of :func:`_probe`, with no element of its own."""
    shown = console_text(s)

    def cut(texts):  # Markdown trims blanks at the ends of a heading, cell, paragraph, code
        return [t.strip() for t in texts] if strip else texts

    assert set(re.findall(r"<(\w+)", _body(page))) <= OWN_TAGS
    assert cut(_texts(page, "h2")) == cut([shown])
    assert cut(_texts(page, "th")) == cut([shown, "b"])
    assert cut(_texts(page, "td")[:2]) == cut([shown, "x"])
    assert cut(_texts(page, "li")[:1]) == cut([shown])
    assert [t.strip() for t in _texts(page, "strong")] == [shown.strip()] * 3
    assert [t.strip() for t in _texts(page, "code")] == [shown.strip()] * 2
    paras = _texts(page, "p")
    assert len(paras) == 3 and cut(paras[:2]) == cut([f"see {shown} here", shown])


@settings(max_examples=300, deadline=None)
@given(st.text().filter(lambda s: console_text(s).strip()))
def test_any_string_renders_as_its_own_text(s):
    """Whatever the string, report.html and report.md (as a CommonMark reader sees it) show
    exactly its text (one line), with no tag, link or image of its own, in a heading, a
    table cell, a list item and a paragraph, plain, bold and as code."""
    doc = _probe(s)
    md = markdown_report(doc)
    # a line break in a name starts no line of its own
    assert len(md.splitlines()) == 17 and md.endswith("`\n")
    _check_probe(html_report(doc, "."), s, strip=False)
    _check_probe(COMMONMARK.render(md), s, strip=True)


@pytest.mark.parametrize("s", ["<script>alert(1)</script>", "](../../etc/passwd)",
                               "![x](/etc/passwd)", "a|b", "**b** `c`", "x\n# h\n![a](b)",
                               "\\", "- item", "&lt;b&gt;", "$\\frac$", "\x1b[31mred",
                               "[x]: /etc/passwd", "[x]", "<1@example.com>", "_a_ ~b~",
                               "1. one", "> quote", "    code"])
def test_markup_characters_are_escaped(s):
    """Each markup character escaped where Markdown would read it, nothing else: brackets,
    parentheses and ``!`` stay as they are where they cannot form a link or image."""
    e = md_text(s, cell=True)
    for ch in "*`|$#~\\":
        assert len(re.findall(rf"(?<!\\)(?:\\\\)*{re.escape(ch)}", e.replace(
            "\\" + ch, ""))) == 0 or ch == "\\", (ch, e)
    assert not re.search(r"(?<!\\)<\S", e) and not re.search(r"(?<!\\)\]\(", e)
    assert "\\(" not in e and "\\)" not in e and "\\!" not in e
    page = COMMONMARK.render(markdown_report(_probe(s)))
    assert not re.search(r"<(a|img|script|em|del|h[3-6]|blockquote|ol|pre)\b", page)
    assert "\x1b" not in e and "\x1b" not in console_text(s)
    assert not re.search(r"(?<!\\)\$", plot_text(s))


def test_html_embeds_only_listed_figures_inside_the_folder(tmp_path):
    base = tmp_path / "out"
    (base / "figures").mkdir(parents=True)
    (base / "figures" / "own.png").write_bytes(PNG)
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"SECRET-CONTENT-1234567890")
    (base / "figures" / "link.png").symlink_to(secret)
    (base / "figures" / "unlisted.png").write_bytes(b"UNLISTED-CONTENT")
    (base / "linkdir").symlink_to(tmp_path)
    targets = ["figures/own.png", "../secret.png", str(secret), "figures/link.png",
               "linkdir/secret.png", "figures/unlisted.png", "figures/../../secret.png"]
    doc = Document("figures", tuple(Figure(t, t) for t in targets))
    page = html_report(doc, base, figures=targets[:-2] + [targets[-1]])
    assert page.count("<img ") == 1
    assert base64.b64encode(PNG).decode() in page
    for foreign in (secret.read_bytes(), b"UNLISTED-CONTENT"):
        assert base64.b64encode(foreign).decode() not in page
        assert foreign.decode() not in page
    assert page.count("[figure not embedded: ") == len(targets) - 1
    assert embeddable_figure(base, "figures/own.png") == (base / "figures/own.png").resolve()
    for t in targets[1:5] + [targets[-1], "", "/"]:
        assert embeddable_figure(base, t) is None
    md = COMMONMARK.render(markdown_report(doc))  # the Markdown links each figure, as text
    assert _sources(md) == targets


def _hostile_catalog(tmp_path, prismatic: str, wrist: str) -> Path:
    text = default_catalog_file().read_text()
    text = text.replace('[prismatic."NX430 EAF"]', f"[prismatic.{prismatic}]")
    text = text.replace('[wrist."FFA 20-80"]', f"[wrist.{wrist}]")
    path = tmp_path / "cat.toml"
    path.write_text(text)
    return path


def test_hostile_names_reach_the_report_as_text_only(tmp_path, fmus):
    """Motor names (a shared catalogue) and case names (a shared study file) full of
    Markdown, HTML, mathtext, terminal escapes and image links to local files: escaped in
    report.md and report.html, no foreign file's content in report.html."""
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"SECRET-LOCAL-FILE-0123456789abcdef")
    prismatic = (f"<script>alert(1)</script> ![leak]({secret}) ](../../etc/passwd) "
                 "**b** | c $\\frac$")
    wrist = "W <img src=x onerror=alert(1)> ![leak](../secret.png) # h \x1b[31m"
    wrist_toml = '"' + wrist.replace("\x1b", "\\u001b") + '"'
    cat = _hostile_catalog(tmp_path, f"'{prismatic}'", wrist_toml)
    case = "![leak](secret.png) <b>c <img src=y onerror=alert(2)> **x** ](..)"
    cfg = tmp_path / "study.toml"
    cfg.write_text("[uncertainty]\nsamples = 0\n"
                   "[study]\ndt = 1e-3\ndwell = 0.2\nmonolithic = false\nselect = false\n"
                   f'[catalog]\nfile = "{cat.name}"\n'
                   f"[motors]\nprismatic = '{prismatic}'\nwrist = {wrist_toml}\n"
                   f"[[case]]\nname = '{case}'\npaper = \"traj1-phi45\"\nradius = 0.1\n")
    result = run_study(load_config(cfg), progress=False, fmu=fmus["Og5InverseDynamics"])
    assert result.summary["paper_choice"]["prismatic"] == prismatic  # the data stay raw
    out = tmp_path / "out"
    ssp = {f"{n}.fmu": fmus[n]
           for n in ("Og5TrajectoryNative", "Og5InverseDynamicsJoint", "Og5Drive")}
    write_study(result, out, fmus=ssp)
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for raw in (prismatic, wrist, case):
        assert raw not in md
        assert md_text(raw, cell=True) in md  # in a table
        assert html.escape(console_text(raw)) in page  # shown as text
    assert "\\(" not in md  # reads as written: nothing escaped that Markdown would not read
    assert "<script" not in page.lower() and "<b>" not in page
    assert '<img src="x' not in page and "<strong>x</strong>" not in page
    own = result.summary.figures.files()
    assert page.count("<img ") == len(own) >= 5
    read = COMMONMARK.render(md)  # report.md as a reader sees it: its own figures, no markup
    assert sorted(_sources(read)) == sorted(own)
    assert not re.search(r"<(a|script|b|em)\b", read) and "<img src=x" not in read
    for raw in (prismatic, case):
        assert html.escape(console_text(raw)) in read
    for rel in own:
        assert base64.b64encode((out / rel).read_bytes()).decode() in page
    assert base64.b64encode(secret.read_bytes()).decode() not in page
    assert "SECRET-LOCAL-FILE" not in page
    assert "root:" not in page  # nothing of /etc/passwd
    with zipfile.ZipFile(out / "og5_closed_loop.ssp") as z:  # well-formed XML still
        xml = [z.read(n) for n in z.namelist() if n.endswith((".ssd", ".ssv"))]
    assert len(xml) >= 2
    for data in xml:
        ElementTree.fromstring(data)
    verdict = study_verdict(result.summary, out)
    assert "\x1b" not in verdict and console_text(wrist) in verdict
