"""Limits and file checks of og5_fmi.schema, and the study's check at the run's resolution:
sizes refused before work, files that are not regular files refused in one message, a pose
out of reach between coarse samples caught on the co-simulation grid."""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from og5_fmi.analysis.dynamics import check_task_samples
from og5_fmi.analysis.trajectory import case_trajectory
from og5_fmi.cli import main, one_line
from og5_fmi.errors import Og5Error, UnreachablePoseError
from og5_fmi.schema import (
    MAX_COSIM_STEPS,
    MAX_INTEGER,
    MAX_MAGNITUDE,
    ConfigError,
    Field,
    check_file,
    check_limit,
    read_toml,
)
from og5_fmi.study import StudyConfigError, check_trajectory


@pytest.mark.parametrize("kind, value, needle", [
    (float, MAX_MAGNITUDE * 1.0000001, "exceeds the limit of 1e+12 in magnitude"),
    (float, -10**400, "exceeds the limit of 1e+12 in magnitude"),
    (int, MAX_INTEGER + 1, "exceeds the limit of 9,007,199,254,740,992 (2^53)"),
    (int, -(10**5000), "x = -an integer of 16610 bits: exceeds the limit"),
    (int, True, "must be an integer"),
    (int, 3.0, "must be an integer"),
    (float, "1.5", "must be a number"),
    (bool, "false", "must be true or false"),
    (bool, 0, "must be true or false"),
], ids=lambda v: "huge" if isinstance(v, int) and abs(v) > 10**30 else None)
def test_numbers_beyond_the_limits_and_wrong_types_are_refused(kind, value, needle):
    with pytest.raises(ConfigError) as exc:
        Field("x", kind).convert(value, "f.toml [t]", ConfigError)
    assert needle in str(exc.value)


def test_limits_are_inclusive_and_field_bounds_come_first():
    assert Field("x", float).convert(-MAX_MAGNITUDE, "w", ConfigError) == -1e12
    assert Field("n", int).convert(MAX_INTEGER, "w", ConfigError) == 2**53
    with pytest.raises(ConfigError, match=r"n = 2000000: must be an integer >= 1 and <= 10"):
        Field("n", int, ge=1, le=10).convert(2_000_000, "w", ConfigError)


def test_check_limit_refuses_nan_and_names_the_limit():
    check_limit(5, 5, "steps")
    for bad in (6, math.nan, math.inf):
        with pytest.raises(ConfigError, match="steps: .* exceeds the limit of 5"):
            check_limit(bad, 5, "steps")


def test_check_file_refuses_what_is_not_a_small_regular_file(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    big.write_bytes(b"a = 1\n" * 100)
    cases = [(tmp_path / "nope.toml", "x not found"), (tmp_path, "is a folder, not a file"),
             (fifo, "is not a regular file"), ("/dev/zero", "is not a regular file"),
             ("a\0b", "cannot be opened"), ("n" * 300, "cannot be opened: File name too long")]
    for path, needle in cases:
        with pytest.raises(ConfigError, match=needle):
            check_file(path, "x")
    with pytest.raises(ConfigError, match="is 600 bytes, more than the limit of 599"):
        check_file(big, "x", max_bytes=599)
    assert check_file(big, "x") == big


def test_read_toml_never_blocks_on_a_pipe_and_names_a_huge_integer(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="not a regular file"):
        read_toml(fifo, "study config")
    assert time.perf_counter() - t0 < 5
    huge = tmp_path / "huge.toml"
    huge.write_text("a = " + "9" * 5000 + "\n")
    with pytest.raises(ConfigError, match="cannot be read: Exceeds the limit"):
        read_toml(huge, "study config")


def test_cli_error_is_always_one_line(capsys, monkeypatch):
    assert one_line(Og5Error("a\nb\tc")) == "a b c"
    assert len(one_line(Og5Error("x" * 5000))) == 2000
    import og5_fmi.cli as cli

    def boom(args):
        raise Og5Error("first\nsecond\n")

    monkeypatch.setattr(cli, "cmd_table1", boom)
    monkeypatch.setattr(cli, "build_parser", _parser_with(boom))
    assert main(["table1"]) == 2
    assert capsys.readouterr().err == "og5: error: first second\n"


def _parser_with(func):
    import argparse

    def build():
        ap = argparse.ArgumentParser()
        ap.add_subparsers().add_parser("table1").set_defaults(func=func)
        return ap

    return build


# ------------------------------------------------------- the study at the run's resolution

@dataclasses.dataclass
class _Dented:
    """A trajectory whose point P leaves the workspace for less than ``width`` seconds
    around ``t_bad`` (between the samples of a coarse check, on the 1 ms grid)."""

    base: object
    t_bad: float
    width: float

    @property
    def duration(self):
        return self.base.duration

    def times(self, n=None, dt=None):
        return self.base.times(n, dt)

    def sample(self, t=None, n=None, dt=None):
        s = self.base.sample(t=t, n=n, dt=dt)
        hit = np.abs(s.t - self.t_bad) < self.width
        p = s.p.copy()
        p[hit] += np.array([0.0, 0.0, 5.0])  # 5 m up: out of reach of every leg
        return dataclasses.replace(s, p=p)


def test_pose_out_of_reach_between_coarse_samples_is_caught_on_the_step_grid(machine):
    base = case_trajectory("traj1-phi90", centre=machine.geometry.dr)
    dt = 1e-3
    coarse = np.linspace(0.0, base.duration, 801)  # the old pre-check's samples
    k = next(k for k in range(100, 600) if np.min(np.abs(coarse - k * dt)) > 0.3 * dt)
    tr = _Dented(base, k * dt, 0.25 * dt)  # a step of the co-simulation grid, dented
    check_task_samples(tr.sample(n=801), machine)  # the coarse check misses it
    with pytest.raises(UnreachablePoseError, match=rf"at sample {k} \(t = {k * dt:.6g} s\)"):
        check_trajectory(tr, machine, dt)
    check_trajectory(base, machine, dt)  # the undented path passes


def test_step_limit_is_checked_before_any_sampling(machine):
    base = case_trajectory("traj1-phi90", centre=machine.geometry.dr)

    class Unsampleable(_Dented):
        def sample(self, *a, **k):
            raise AssertionError("sampled before the step limit")

    dt = base.duration / (MAX_COSIM_STEPS * 1.5)
    with pytest.raises(StudyConfigError, match="exceeds the limit of 200,000 per case"):
        check_trajectory(Unsampleable(base, 0.0, 0.0), machine, dt)


def test_cosimulation_and_monolithic_step_on_the_checked_grid(machine, monkeypatch):
    """The loops take their times from ``trajectory.times(dt=dt)``, the grid
    :func:`check_trajectory` checks (so the check is at the run's resolution)."""
    import og5_fmi.cosim.master as master
    import og5_fmi.cosim.monolithic as mono
    import og5_fmi.cosim.sources as sources

    class Seen(Exception):
        pass

    seen = {}

    def spy_source(trajectory, times, geometry):
        seen["cosim"] = np.asarray(times)
        raise Seen

    class Spy:
        duration = 0.5

        def times(self, n=None, dt=None):
            seen["asked"] = dt
            return np.arange(0, 0.5 + 1e-12, dt)

        def sample(self, t=None, n=None, dt=None):
            seen["mono"] = np.asarray(t)
            raise Seen

    monkeypatch.setattr(sources, "ArraySource", spy_source)  # what reference_source builds
    with pytest.raises(Seen):
        master.run_cosim(Spy(), machine, dt=2e-3, fmu_path="unused.fmu")
    assert seen["asked"] == 2e-3
    np.testing.assert_array_equal(seen["cosim"], Spy().times(dt=2e-3))
    with pytest.raises(Seen):
        mono.run_monolithic(Spy(), machine, dt=2e-3)
    np.testing.assert_array_equal(seen["mono"], Spy().times(dt=2e-3))


@pytest.mark.parametrize("name, ok", [
    ("circle 30°", True), ("é" * 60, True), ("é" * 61, False), ("a" * 121, False),
    ("a/b", False), ("a\\b", False), ("a\nb", False), ("tab\there", False), (".", False),
    ("..", False), ("", False), ("a\x7fb", False),
])
def test_case_names_must_fit_in_file_names(name, ok):
    from og5_fmi.study import config_from_dict

    doc = {"case": [{"name": name, "paper": "traj1-phi90"}]}
    if ok:
        assert config_from_dict(doc).cases[0].name == name
    else:
        with pytest.raises(StudyConfigError, match="must be a non-empty file-safe string"):
            config_from_dict(doc)


@pytest.mark.parametrize("command", ["table1", "kinematics", "dynamics"])
def test_cli_sample_counts_are_limited_before_work(command, capsys):
    for bad in ("1", "100000000"):
        assert main([command, "--samples", bad]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"og5: error: og5 {command}: --samples = {bad}: must be an "
                              "integer >= 2 and <= 100000") and err.count("\n") == 1, err


_ANY = st.recursive(
    st.none() | st.booleans() | st.integers() | st.integers(min_value=10**20)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=50),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                                 max_size=3),
    max_leaves=5)


@settings(max_examples=300, deadline=None)
@given(kind=st.sampled_from([float, int, bool, str, dict, list]), value=_ANY,
       bounds=st.sampled_from([{}, {"gt": 0.0}, {"ge": 0, "le": 10}]))
def test_any_value_is_either_a_checked_value_or_a_config_error(kind, value, bounds):
    field = Field("k", kind, **(bounds if kind in (int, float) else {}))
    try:
        got = field.convert(value, "w", ConfigError)
    except ConfigError as exc:
        assert str(exc).startswith("w: k = ")
        return
    if kind is float:
        assert type(got) is float and math.isfinite(got) and abs(got) <= MAX_MAGNITUDE
    elif kind is int:
        assert type(got) is int and abs(got) <= MAX_INTEGER
    else:
        assert isinstance(got, kind) and not (kind is int and isinstance(got, bool))
    if kind is str:
        assert "\0" not in got
