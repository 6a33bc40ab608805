"""Config-mutation tests: every mutation of the example configs is either
accepted or refused by the CLI with exactly one line and exit 2: no traceback, nothing
written to ``--out``.

The mutations (tests/config_mutations.py) break one thing each in ``examples/study.toml``
and ``examples/sweep.toml``: wrong types, numbers and booleans as strings, NaN and
infinities, negative, zero, fractional, huge numbers and integers, NUL and over-long
strings, a key removed, an unknown or misspelt key at every level, bad machine overrides,
and for every file-valued key a missing file, a folder, a binary or truncated file, a
FIFO, a NUL in the name and names too long.

To stay fast, a mutation the CLI accepts is not run to the end: ``run_study`` and
``run_sweep`` are replaced by what they do before any work (``prepare``: the machine with
its overrides, the catalogue, the motors, every trajectory at the run's resolution and its
step limit; ``RunOptions.checked`` and ``load_context`` for the sweep). A mutation passing
those counts as accepted; everything a full run checks before starting work has run.
"""

from __future__ import annotations

import contextlib
import tomllib
from pathlib import Path

import pytest
from config_mutations import dumps, file_mutations, mutations

import og5_fmi.study as study_pkg
import og5_fmi.sweep as sweep_pkg
from og5_fmi.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: Kinds of mutation that must always be refused (the label's last part).
MUST_REFUSE = {"table", "array", "str", "bool", "nan", "inf", "-inf", "huge-int", "big-int",
               "huge", "nul", "long", "long-300", "ctrl", "not a table", "unknown key",
               "unknown section", "misspelt section", "mixed", "missing", "folder", "binary",
               "truncated", "fifo", "long-name", "too-long", "long-path"}


class _Accepted(Exception):
    """Raised by the stubs: the config passed every check made before work starts."""


def _stub_study(config, progress=True, fmu=None):
    study_pkg.prepare(config, fmu)
    raise _Accepted


def _stub_sweep(config, store, *, workers=2, chunk_size=64, **kw):
    sweep_pkg.RunOptions.checked(workers, chunk_size, config.n_samples)
    sweep_pkg.load_context(config.to_json())
    raise _Accepted


def _must_refuse(label: str) -> bool:
    kind = label.rsplit(": ", 1)[-1]
    return kind in MUST_REFUSE or kind.startswith("misspelt key")


def _run_all(command: str, cases, tmp_path, extra=()) -> tuple[int, int, list[str]]:
    """Run every mutation through the CLI; (refused, accepted, problems)."""
    refused = accepted = 0
    problems = []
    for i, (label, doc) in enumerate(cases):
        cfg = tmp_path / f"m{i}.toml"
        cfg.write_text(dumps(doc))
        out = tmp_path / f"out{i}"
        err = tmp_path / f"err{i}.txt"
        args = [command, "--config", str(cfg), "--out", str(out), "--no-progress", *extra]
        try:
            with open(err, "w") as fh, contextlib.redirect_stderr(fh):
                rc = main(args)
        except _Accepted:
            accepted += 1
            if _must_refuse(label):
                problems.append(f"{label}: accepted")
            continue
        except BaseException as exc:  # a traceback in the real CLI
            problems.append(f"{label}: {type(exc).__name__}: {str(exc)[:200]}")
            continue
        lines = err.read_text().splitlines()
        if rc != 2 or len(lines) != 1 or not lines[0].startswith("og5: error: "):
            problems.append(f"{label}: exit {rc}, stderr {lines[:3]}")
        elif out.exists():
            problems.append(f"{label}: wrote {sorted(p.name for p in out.iterdir())}")
        else:
            refused += 1
    return refused, accepted, problems


def test_every_study_config_mutation_is_accepted_or_one_line_exit_2(tmp_path, monkeypatch):
    monkeypatch.setattr(study_pkg, "run_study", _stub_study)
    doc = tomllib.loads((EXAMPLES / "study.toml").read_text())
    cases = list(mutations(doc))
    over = {**doc, "machine": {"overrides": {"inertia": {"terminal": {"m": {"value": 7.0}},
                                                         "m_platform": {"value": 9.5}}}}}
    cases += [(f"overrides {label}", d) for label, d in mutations(over)
              if label.startswith("machine.overrides")]
    files = tmp_path / "files"
    files.mkdir()
    cases += list(file_mutations(doc, ("machine", "file"), files, "machine.file"))
    cases += list(file_mutations(doc, ("catalog", "file"), files, "catalog.file"))
    csv_doc = {**doc, "case": [{"name": "pocket", "csv": "pocket.csv"}]}
    cases += list(file_mutations(csv_doc, ("case", 0, "csv"), files, "case.csv"))
    fmu = tmp_path / "stand-in.fmu"  # prepare checks that the FMU exists, nothing more
    fmu.write_bytes(b"PK")
    refused, accepted, problems = _run_all("study", cases, tmp_path, ("--fmu", str(fmu)))
    assert not problems, "\n".join(problems)
    assert len(cases) > 300 and refused > 250 and accepted > 10  # the test tests something


def test_every_sweep_config_mutation_is_accepted_or_one_line_exit_2(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_pkg, "run_sweep", _stub_sweep)
    doc = tomllib.loads((EXAMPLES / "sweep.toml").read_text())
    files = tmp_path / "files"
    files.mkdir()
    cases = list(mutations(doc))
    cases += list(file_mutations(doc, ("files", "machine"), files, "files.machine"))
    cases += list(file_mutations(doc, ("files", "catalog"), files, "files.catalog"))
    refused, accepted, problems = _run_all("sweep", cases, tmp_path)
    assert not problems, "\n".join(problems)
    assert len(cases) > 350 and refused > 300 and accepted > 10


@pytest.mark.parametrize("mutation, needle", [
    ({"study": {"select": "false"}}, "select = 'false': must be true or false"),
    ({"study": {"dt": 1e-9}}, "co-simulation steps: 5.689e+08 exceeds the limit of 200,000"),
    ({"case": [{"name": "slow", "paper": "traj1-phi90", "speed": 1e-6}]},
     "exceeds the limit of 200,000 per case"),
    ({"case": [{"name": f"c{i}", "paper": "traj1-phi90"} for i in range(51)]},
     "[[case]] tables: 51 exceeds the limit of 50"),
    ({"machine": {"overrides": {"inertia": {"m_platfrom": {"value": 9.0}}}}},
     "unknown key 'm_platfrom'; did you mean 'm_platform'?"),
    ({"machine": {"overrides": {"inertai": {}}}}, "did you mean 'inertia'?"),
    ({"margins": {"inertia_ratio_limit": 10**400}}, "exceeds the limit of 1e+12"),
])
def test_study_refusals_name_the_key_and_the_limit(tmp_path, monkeypatch, capsys, mutation,
                                                   needle):
    monkeypatch.setattr(study_pkg, "run_study", _stub_study)
    cfg = tmp_path / "s.toml"
    doc = {"case": [{"name": "fast", "paper": "traj1-phi45", "speed": 1.5, "law": "smooth",
                     "accel": 15.0, "jerk": 300.0}], **mutation}
    cfg.write_text(dumps(doc))
    fmu = tmp_path / "stand-in.fmu"
    fmu.write_bytes(b"PK")
    rc = main(["study", "--config", str(cfg), "--out", str(tmp_path / "out"), "--no-progress",
               "--fmu", str(fmu)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("mutation, needle", [
    ({"objectives": {"require_sized": "false"}}, "require_sized = 'false': must be true"),
    ({"placement": {"x": {"min": -0.1, "max": 0.1, "n": 465},
                    "y": {"min": -0.1, "max": 0.1, "n": 465},
                    "z": {"min": -0.1, "max": 0.1, "n": 465}}},
     "points of the sweep (placements x designs): 100544625 exceeds the limit of 1,000,000"),
    ({"placement": {"x": {"min": -0.1, "max": 0.1, "n": 10**8}}},
     "n = 100000000: must be an integer >= 1 and <= 1e+06"),
    ({"trajectory": {"samples": 10**7}}, "samples = 10000000: must be an integer >= 2 and"),
    ({"trajectory": {"samples": 100000}, "run": {"chunk_size": 64}},
     "chunk_size 64 x samples 100000 (samples per task): 6400000 exceeds the limit"),
    ({"placement": {"mode": "random", "n": 10, "seed": -1}}, "seed = -1: must be an integer"),
    ({"run": {"workers": -1}}, "workers = -1: must be an integer >= 0"),
    ({"run": {"workers": True}}, "workers = True: must be an integer"),
    ({"run": {"worker": 2}}, "unknown key 'worker'; did you mean 'workers'?"),
    ({"trajectory": {"samples": 2000.0}}, "samples = 2000.0: must be an integer"),
    ({"placement": {"x": {"min": "nan", "max": 0.1, "n": 3}}}, "min = 'nan' m: must be a"),
    ({"placement": {"x": {"min": float("nan"), "max": 0.1, "n": 3}}}, "min = nan m: must be"),
])
def test_sweep_refusals_name_the_key_and_the_limit(tmp_path, monkeypatch, capsys, mutation,
                                                   needle):
    monkeypatch.setattr(sweep_pkg, "run_sweep", _stub_sweep)
    cfg = tmp_path / "s.toml"
    cfg.write_text(dumps(mutation))
    rc = main(["sweep", "--config", str(cfg), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("options, needle", [
    (["--workers", "-1"], "workers = -1: must be an integer >= 0 and <= 256"),
    (["--workers", "100000"], "workers = 100000: must be an integer >= 0 and <= 256"),
    (["--chunk-size", "0"], "chunk_size = 0: must be an integer >= 1"),
])
def test_sweep_command_line_run_options_are_checked_before_work(tmp_path, capsys, options,
                                                                needle):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[trajectory]\nsamples = 50\n")
    rc = main(["sweep", "--config", str(cfg), "--out", str(tmp_path / "out"), "--no-progress",
               *options])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "out").exists()
