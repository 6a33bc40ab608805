"""The documentation: the README stays a front door and ``docs/`` builds into a site.

- ``mkdocs build --strict`` of ``mkdocs.yml`` succeeds (a broken link or anchor between
  pages, a page left out of the nav or a link out of ``docs/`` is a warning, and strict
  turns every warning into an error; the failure shows mkdocs' own output);
- every ``docs/*.md`` page is in the nav, and the nav names no page that is missing;
- the README is at most 150 lines, and links to every docs page, each link to a file that
  exists;
- no user doc (the README, ``docs/``) gives timings or probe counts from the machine the
  figures were taken on: those belong in ``BENCHMARKS.md`` and the tests.
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
MAX_README_LINES = 150

#: Phrases that give this machine's timings or probe counts (matched with the text's
#: whitespace joined, so a phrase broken over two lines still counts).
MACHINE_FIGURES = {
    "this machine": r"\bon (this|the shared|the project's) (\d+-core )?(machine|VM)\b",
    "n-core machine": r"\b\d+-core (machine|VM)\b",
    "wall time": r"\b\d+(\.\d+)? ?(s|ms|min) wall\b",
    "on n cores": r"\bin ~?\d+(\.\d+)? ?(s|ms|min) on \d+ cores?\b",
    "per core": r"\b\d+(\.\d+)?(-\d+(\.\d+)?)? ?(s|ms|us) (a \w+ )?per core\b",
    "x real time": r"\b\d+(\.\d+)?x\b[^.]{0,40}\breal time\b",
    "load average": r"\(load (average )?~?\d",
    "approximate run time": r"\(~\d+(\.\d+)? ?(s|min|h)\b",
    "probe counts": r"\bprobe counts?\b",
    "inputs tried": r"\b\d[\d,]* hostile inputs\b",
}


def nav_pages(nav) -> list[str]:
    """Every page file named in an mkdocs nav (nested lists of dicts and strings)."""
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, dict):
        return [p for v in nav.values() for p in nav_pages(v)]
    return [p for item in nav for p in nav_pages(item)]


def mkdocs_config() -> dict:
    yaml = pytest.importorskip("yaml")  # mkdocs' own dependency

    class Loader(yaml.SafeLoader):
        """mkdocs.yml may carry mkdocs' ``!ENV`` and ``!relative`` tags."""

    Loader.add_multi_constructor("!", lambda loader, tag, node: None)
    return yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=Loader)


def user_docs() -> list[Path]:
    return [README, *sorted(DOCS.glob("*.md"))]


def test_docs_site_builds_strictly(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site"),
         "-f", "mkdocs.yml"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, (
        f"mkdocs build --strict failed ({res.returncode}):\n{res.stdout}\n{res.stderr}")
    assert (tmp_path / "site" / "index.html").is_file()


def test_mkdocs_config_is_strict_and_checks_links():
    cfg = mkdocs_config()
    assert cfg["docs_dir"] == "docs" and cfg["strict"] is True
    checks = cfg["validation"]
    for key in ("omitted_files", "absolute_links", "unrecognized_links", "anchors"):
        assert checks[key] == "warn", key


def test_every_docs_page_is_in_the_nav():
    listed = nav_pages(mkdocs_config()["nav"])
    pages = sorted(p.name for p in DOCS.glob("*.md"))
    assert sorted(set(pages) - set(listed)) == [], "pages left out of mkdocs.yml's nav"
    assert sorted(set(listed) - set(pages)) == [], "nav names pages that do not exist"
    assert len(listed) == len(set(listed)), "a page is in the nav twice"


def test_readme_is_short():
    n = len(README.read_text().splitlines())
    assert n <= MAX_README_LINES, f"README.md has {n} lines (at most {MAX_README_LINES})"


def readme_links() -> list[str]:
    """The relative link targets of the README, without their anchors."""
    targets = re.findall(r"\]\(([^)\s]+)\)", README.read_text())
    return [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:", t)]


def test_readme_links_resolve_and_reach_every_docs_page():
    links = readme_links()
    missing = [t for t in links if not (ROOT / t).exists()]
    assert missing == [], f"README links to files that do not exist: {missing}"
    linked = {(ROOT / t).resolve() for t in links}
    unlinked = [p.name for p in sorted(DOCS.glob("*.md")) if p.resolve() not in linked]
    assert unlinked == [], f"README does not link to these docs pages: {unlinked}"


@pytest.mark.parametrize("doc", user_docs(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_machine_timings_in_user_docs(doc):
    text = " ".join(doc.read_text().split())
    found = [f"{what}: {m.group(0)!r}" for what, pattern in MACHINE_FIGURES.items()
             for m in re.finditer(pattern, text)]
    assert found == [], (f"{doc.name} gives machine timings or probe counts (they belong in "
                         f"BENCHMARKS.md): {found}")


@pytest.mark.parametrize("sample", [
    "takes 19 s wall on this 2-core machine (load ~2.5)",
    "1e4 placements of a 2000-sample path in ~9 s on 2 cores",
    "a point costs 0.3-1 s per core on the shared 2-core machine",
    "20x (pythonfmu FMU) to 34x (native FMU) faster than real time",
    "run the main job into out/ (~30 s, with 2 x 200 draws)",
    "the whole suite (~8 min)",
    "Probe counts of one run: 2,372 hostile inputs and parameters tried",
])
def test_machine_timing_patterns_catch_what_they_are_for(sample):
    assert any(re.search(p, sample) for p in MACHINE_FIGURES.values()), sample


@pytest.mark.parametrize("sample", [
    "the overload time is 10 s (Moog G392's published 2 x rated for 10 s)",
    "on the paper's Traj II the shipped motors hold 1.17 s",
    "the whole loop runs in C on all cores",
    "well under real time in each master",
])
def test_machine_timing_patterns_leave_physics_alone(sample):
    assert not any(re.search(p, sample) for p in MACHINE_FIGURES.values()), sample
