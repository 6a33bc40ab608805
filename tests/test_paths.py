"""og5_fmi.paths, og5_fmi.fmi.source_files and fmus.build.default_fmu: where the package
data, the FMU sources and the built FMUs are."""

import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

import og5_fmi
from og5_fmi import paths
from og5_fmi.analysis.catalog import default_catalog_file, load_catalog
from og5_fmi.analysis.params import default_machine_file, load_machine
from og5_fmi.errors import Og5Error
from og5_fmi.fmi.description import rewrite_model_description
from og5_fmi.fmi.source_files import source_dir, source_file
from og5_fmi.fmus import build as fmubuild

ROOT = Path(__file__).resolve().parents[1]


def test_default_parameter_files_are_package_data():
    data = Path(og5_fmi.__file__).parent / "data"
    assert default_machine_file() == data / "orthoglide5.toml"
    assert default_catalog_file() == data / "motors.toml"
    assert load_machine().source.endswith("orthoglide5.toml")
    assert len(load_catalog().names()) > 0


def test_tests_run_from_a_checkout():
    assert paths.checkout_root() == ROOT
    assert source_dir() == ROOT / "fmu_src"
    assert source_file("og5_fmi2_shell.c") == ROOT / "fmu_src" / "og5_fmi2_shell.c"
    with pytest.raises(Og5Error, match="og5_nope.c"):
        source_file("og5_nope.c")


def test_fmu_dir_order(monkeypatch, tmp_path):
    monkeypatch.setenv("OG5_MODELS", str(tmp_path / "env"))
    assert paths.fmu_dir() == tmp_path / "env"
    monkeypatch.delenv("OG5_MODELS")
    assert paths.fmu_dir() == ROOT / "models"
    monkeypatch.setattr(paths, "checkout_root", lambda: None)  # as installed from a wheel
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert paths.fmu_dir() == tmp_path / "xdg" / "og5-fmi" / "fmus"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert paths.fmu_dir() == tmp_path / "home" / ".cache" / "og5-fmi" / "fmus"


def test_resource_path_needs_files_on_disk(monkeypatch, tmp_path):
    archive = tmp_path / "pkg.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("og5_fmi/data/x.toml", "")
    monkeypatch.setattr(paths, "files", lambda pkg: zipfile.Path(archive, "og5_fmi/"))
    with pytest.raises(Og5Error, match="not installed as files on disk"):
        paths.package_file("data", "x.toml")


def test_default_fmu_is_built_on_first_use_then_reused(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("OG5_MODELS", str(tmp_path / "fmus"))
    path = fmubuild.default_fmu("Og5Trajectory")
    assert path == tmp_path / "fmus" / "Og5Trajectory.fmu" and path.is_file()
    err = capsys.readouterr().err
    assert err == f"og5: building Og5Trajectory.fmu into {tmp_path / 'fmus'} (first use)\n"
    stamp = path.stat().st_mtime_ns
    assert fmubuild.default_fmu("Og5Trajectory") == path
    assert capsys.readouterr().err == "" and path.stat().st_mtime_ns == stamp


def test_default_fmu_rebuilds_an_fmu_of_another_version(monkeypatch, tmp_path, capsys, fmus):
    target = tmp_path / "Og5Trajectory.fmu"
    shutil.copy(fmus["Og5Trajectory"], target)

    def old(xml: bytes) -> bytes:
        root = ET.fromstring(xml)
        root.set("version", "0.0.0")
        return ET.tostring(root, encoding="UTF-8", xml_declaration=True)

    rewrite_model_description(target, old)
    assert fmubuild.fmu_version(target) == "0.0.0"
    monkeypatch.setenv("OG5_MODELS", str(tmp_path))
    assert fmubuild.default_fmu("Og5Trajectory") == target
    assert "(built by og5-fmi 0.0.0)" in capsys.readouterr().err
    assert fmubuild.fmu_version(target) == og5_fmi.__version__


def _restamped(src: Path, dest: Path, stamp: str | None) -> None:
    """``src`` copied to ``dest`` with its build stamp ``stamp`` (None: without one)."""
    from og5_fmi.fmi.source_files import BUILD_STAMP

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for item in zin.infolist():
            if item.filename != BUILD_STAMP:
                zout.writestr(item, zin.read(item.filename))
        if stamp is not None:
            zout.writestr(BUILD_STAMP, stamp)


@pytest.mark.parametrize("stamp, why", [("og5-fmi sources 0123abcd\n", "built from other sources"),
                                        (None, "no build stamp")])
def test_default_fmu_rebuilds_a_native_fmu_built_from_other_sources(monkeypatch, tmp_path,
                                                                     capsys, fmus, stamp, why):
    """The same version built from other sources (a stale models/ of a checkout): rebuilt."""
    from og5_fmi.fmi.source_files import BUILD_STAMP, sources_digest

    target = tmp_path / "Og5Drive.fmu"
    _restamped(fmus["Og5Drive"], target, stamp)
    monkeypatch.setenv("OG5_MODELS", str(tmp_path))
    assert fmubuild.default_fmu("Og5Drive") == target
    assert f"og5: building Og5Drive.fmu into {tmp_path} ({why})" in capsys.readouterr().err
    with zipfile.ZipFile(target) as z:
        assert z.read(BUILD_STAMP).decode().split() == ["og5-fmi", "sources", sources_digest()]
    before = target.stat().st_mtime_ns
    assert fmubuild.default_fmu("Og5Drive") == target  # now current: kept
    assert capsys.readouterr().err == "" and target.stat().st_mtime_ns == before


def test_sources_digest_follows_the_sources(monkeypatch, tmp_path):
    """The digest covers the FMU sources' folder: one byte changed there changes it."""
    from og5_fmi.fmi import source_files

    copy = tmp_path / "fmu_src"
    shutil.copytree(source_files.source_dir(), copy)
    monkeypatch.setattr(source_files, "source_dir", lambda: copy)
    source_files.sources_digest.cache_clear()
    try:
        first = source_files.sources_digest()
        shell = copy / "og5_shell_core.c"
        shell.write_bytes(shell.read_bytes() + b"\n")
        source_files.sources_digest.cache_clear()
        assert source_files.sources_digest() != first
    finally:
        source_files.sources_digest.cache_clear()


def test_default_fmu_unknown_name():
    with pytest.raises(Og5Error, match="unknown FMU 'Og5Nope'"):
        fmubuild.default_fmu("Og5Nope")


def test_cache_entries_in_use_stay_and_old_ones_of_their_kind_go(tmp_path):
    """A cache entry found is marked used; building a new one removes the entries of its
    kind beside it that nothing built or used for CACHE_MAX_AGE, and nothing else."""
    import os
    import time

    from og5_fmi.paths import CACHE_MAX_AGE, cache_entry

    lib = tmp_path / "lib"
    (lib / "objects").mkdir(parents=True)
    old = time.time() - CACHE_MAX_AGE - 60
    key = "0123456789abcdef"
    files = {n: lib / "objects" / n for n in (f"new-{key}1.o", f"new-{key}2.o", "new-3.o",
                                              "keep.c", f"other-{key}.o", f"in_use-{key}.o")}
    for f in files.values():
        f.write_bytes(b"x")
        os.utime(f, (old, old))
    stale_lib, other = lib / ("ab" * 10), lib / "closed_loop"
    stale_lib.mkdir()
    other.mkdir()
    for d in (stale_lib, other, lib / "objects"):
        os.utime(d, (old, old))
    assert cache_entry(files[f"in_use-{key}.o"])  # found: used now
    assert not cache_entry(lib / "objects" / f"new-{key}4.o")  # to build: old new-*.o go
    assert sorted(p.name for p in (lib / "objects").iterdir()) == [
        f"in_use-{key}.o", "keep.c", "new-3.o", f"other-{key}.o"]
    assert not cache_entry(lib / ("cd" * 10))  # a library folder: old hex folders go
    assert sorted(p.name for p in lib.iterdir()) == ["closed_loop", "objects"]
    fresh = lib / "objects" / f"in_use-{key}.o"
    assert time.time() - fresh.stat().st_mtime < 60
