"""Hostile configuration content never becomes markup or pulls a file into the report: user
strings are escaped once (report/text.py), report.html embeds only the run's own figures."""

import base64
import html
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from og5_fmi.analysis.catalog import default_catalog_file
from og5_fmi.report import markdown_to_html, study_verdict, write_study
from og5_fmi.report.html import embeddable_figure
from og5_fmi.report.study import figure_files
from og5_fmi.report.text import console_text, md_text, plot_text
from og5_fmi.study import load_config, run_study

PNG = b"\x89PNG\r\n\x1a\n" + b"figure bytes of this run"


def _body(page: str) -> str:
    return page.split("<body>", 1)[1]


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_any_escaped_string_renders_as_its_own_text(s):
    """Whatever the string, the HTML shows exactly its text (one line), with no tag, link
    or image of its own, in a heading, a table cell, a list item and a paragraph."""
    e = md_text(s)
    assert "\n" not in e and "\r" not in e
    md = f"# {e}\n\n| a | b |\n|---|---|\n| {e} | x |\n\n- {e}\n\nsee {e} here\n"
    body = _body(markdown_to_html(md, "."))
    shown = console_text(s)
    tags = re.findall(r"<(/?\w+)", body)
    assert set(tags) <= {"h1", "/h1", "table", "/table", "tr", "/tr", "th", "/th", "td",
                         "/td", "ul", "/ul", "li", "/li", "p", "/p", "/body", "/html"}
    h1 = re.search(r"<h1>(.*?)</h1>", body, re.S).group(1)
    assert html.unescape(h1) == shown.strip()
    cells = re.findall(r"<td(?: class='\w+')?>(.*?)</td>", body, re.S)
    assert [html.unescape(c) for c in cells] == [shown.strip(), "x"]
    assert html.unescape(re.search(r"<li>(.*?)</li>", body, re.S).group(1)) == shown


@pytest.mark.parametrize("s", ["<script>alert(1)</script>", "](../../etc/passwd)",
                               "![x](/etc/passwd)", "a|b", "**b** `c`", "x\n# h\n![a](b)",
                               "\\", "- item", "&lt;b&gt;", "$\\frac$", "\x1b[31mred"])
def test_markup_characters_are_escaped(s):
    e = md_text(s)
    for ch in "<>[]()|*`!#&$":
        assert e.count(ch) == e.count("\\" + ch) or ch not in e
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
    md = "\n".join(f"![{t}](<{md_text(t)}>)\n" for t in targets)
    md += f"\n![raw]({secret})\n![raw](../secret.png)\n"
    page = markdown_to_html(md, base, figures=targets[:-2] + [targets[-1]])
    assert page.count("<img ") == 1
    assert base64.b64encode(PNG).decode() in page
    for foreign in (secret.read_bytes(), b"UNLISTED-CONTENT"):
        assert base64.b64encode(foreign).decode() not in page
        assert foreign.decode() not in page
    assert embeddable_figure(base, "figures/own.png") == (base / "figures/own.png").resolve()
    for t in targets[1:5] + [targets[-1], "", "/"]:
        assert embeddable_figure(base, t) is None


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
        assert md_text(raw) in md
        assert html.escape(console_text(raw)) in page  # shown as text
    assert "<script" not in page.lower() and "<b>" not in page
    assert "<img src=" not in page and "<strong>x</strong>" not in page
    own = figure_files(result.summary["figures"])
    assert page.count("<img ") == len(own) >= 5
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
