"""NC programs (G-code): reading, arcs, orientation, errors, sampling and timing."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from og5_fmi.analysis.gcode import (
    NCProgram,
    ab_axis,
    parse_gcode,
    program_samples,
    read_gcode,
)
from og5_fmi.analysis.gcode_timing import constant_feed_times
from og5_fmi.analysis.trajectory import CUBE_CENTRE, MotionLaw, paper_case
from og5_fmi.errors import GCodeError, Og5Error

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HEAD = "G21 G90 G17\nG0 X0 Y0 Z0\n"  # the start: (0, 0, 0)
C45 = 10 * math.sqrt(0.5)  # a 10 mm radius at 45 deg [mm]


def _prog(body: str, head: str = HEAD, **kw) -> NCProgram:
    return parse_gcode(head + body, **kw)


def _midpoint(prog: NCProgram) -> np.ndarray:
    """The last block's point at half its path length [mm] (4 intervals on it)."""
    last = prog.moves[-1]
    smp = program_samples(NCProgram((last,)), spacing=last.length / 4 * (1 + 1e-9))
    assert smp.s.size == 5
    return smp.p[2] * 1e3


def _error(text: str, **kw) -> str:
    with pytest.raises(GCodeError) as info:
        parse_gcode(text, **kw)
    msg = str(info.value)
    assert "\n" not in msg
    assert isinstance(info.value, Og5Error) and isinstance(info.value, ValueError)
    return msg


# ---------------------------------------------------------------- the examples

def test_traj1_example_is_the_papers_traj1_phi90():
    prog = read_gcode(EXAMPLES / "traj1.nc", origin=CUBE_CENTRE)
    smp = program_samples(prog)
    traj = paper_case("traj1-phi90", radius=0.2, speed=1.0, law=MotionLaw(kind="constant"))
    assert prog.length == pytest.approx(traj.length, abs=1e-12)
    ref = traj.sample(t=smp.s / traj.speed)
    assert np.abs(smp.p - ref.p).max() < 1e-9
    # The paper's tool angle turns uniformly about X: exactly one slerp (rounding only).
    assert np.abs(smp.v - ref.v).max() < 1e-12
    assert np.all(smp.feed == 1.0)  # F60000 mm/min = the paper's V
    assert prog.name == "traj1.nc" and len(prog.moves) == 1


def test_pocket_example_stays_in_the_box_and_uses_every_feature():
    prog = read_gcode(EXAMPLES / "pocket_arcs.nc", origin=CUBE_CENTRE)
    smp = program_samples(prog)
    assert np.abs(smp.p - np.asarray(CUBE_CENTRE)).max() <= 0.1
    arcs = [m for m in prog.moves if m.kind == "arc"]
    assert {m.plane for m in arcs} == {0, 1, 2}
    assert {m.clockwise for m in arcs} == {True, False}
    assert any(m.start[m.plane] != m.end[m.plane] for m in arcs)  # the helix
    assert any(m.kind == "rapid" for m in prog.moves)
    assert len({m.axis_end for m in prog.moves}) >= 3
    text = (EXAMPLES / "pocket_arcs.nc").read_text()
    assert all(w in text for w in ("G91", " R-", " R3", " I", " K", "G18", "G19", " B"))


# ---------------------------------------------------------------- arcs

# (plane, start, block, midpoint [mm], length [mm]) -- hand-computed quarter and long arcs.
QUARTER = 0.5 * math.pi * 10
ARCS = [
    ("G17", "X10 Y0 Z0", "G3 X0 Y10 I-10 J0", (C45, C45, 0), QUARTER),
    ("G17", "X10 Y0 Z0", "G2 X0 Y-10 I-10 J0", (C45, -C45, 0), QUARTER),
    ("G18", "X0 Y0 Z10", "G3 X10 Z0 I0 K-10", (C45, 0, C45), QUARTER),
    ("G18", "X0 Y0 Z10", "G2 X-10 Z0 K-10", (-C45, 0, C45), QUARTER),
    ("G19", "X0 Y10 Z0", "G3 Y0 Z10 J-10 K0", (0, C45, C45), QUARTER),
    ("G19", "X0 Y10 Z0", "G2 Y0 Z-10 J-10", (0, C45, -C45), QUARTER),
    ("G17", "X10 Y0 Z0", "G3 X0 Y10 R10", (C45, C45, 0), QUARTER),
    ("G17", "X10 Y0 Z0", "G3 X0 Y10 R-10", (10 + C45, 10 + C45, 0), 3 * QUARTER),
    ("G17", "X10 Y0 Z0", "G2 X0 Y10 R10", (10 - C45, 10 - C45, 0), QUARTER),
    ("G17", "X10 Y0 Z0", "G2 X0 Y10 R-10", (-C45, -C45, 0), 3 * QUARTER),
    ("G19", "X0 Y10 Z0", "G2 Y0 Z-10 R-10", (0, 10 + C45, -10 - C45), 3 * QUARTER),
    ("G18", "X0 Y0 Z10", "G3 X10 Z0 R10", (C45, 0, C45), QUARTER),
]


@pytest.mark.parametrize("plane, start, block, mid, length", ARCS)
def test_arc_midpoint_and_length(plane, start, block, mid, length):
    prog = parse_gcode(f"G21 G90 {plane} F600\nG0 {start}\n{block}")
    move = prog.moves[-1]
    assert move.kind == "arc" and move.clockwise == block.startswith("G2")
    assert move.plane == {"G17": 2, "G18": 1, "G19": 0}[plane]
    assert move.length * 1e3 == pytest.approx(length, rel=1e-12)
    assert _midpoint(prog) == pytest.approx(mid, abs=1e-9)
    smp = program_samples(prog, spacing=1e-4)
    radius = np.linalg.norm(smp.p - np.asarray(move.centre), axis=1)
    assert np.abs(radius * 1e3 - 10).max() < 1e-9  # on the circle, not on its chords


def test_full_circle_without_end_words():
    prog = _prog("G2 I5 F600")  # start = end: the full circle, clockwise
    assert prog.moves[0].length == pytest.approx(2 * math.pi * 0.005, rel=1e-12)
    assert _midpoint(prog) == pytest.approx((10, 0, 0), abs=1e-9)


def test_full_circle_helix_pitch():
    prog = _prog("G3 X10 Y0 Z5 I-10 J0 F600", head="G21 G90 G17\nG0 X10 Y0 Z0\n")
    move = prog.moves[0]
    assert move.length * 1e3 == pytest.approx(math.hypot(2 * math.pi * 10, 5), rel=1e-12)
    mid = _midpoint(prog)
    assert mid == pytest.approx((-10, 0, 2.5), abs=1e-9)  # half a turn, half the pitch
    smp = program_samples(prog, spacing=2e-4)
    z = smp.p[:, 2] * 1e3
    turned = np.unwrap(np.arctan2(smp.p[:, 1], smp.p[:, 0]))
    assert np.allclose(z, 5 * (turned - turned[0]) / (2 * math.pi), atol=1e-9)


def test_incremental_positions_and_always_incremental_centre():
    prog = _prog("G91 G1 X5 Y5 F600\nX5\nG90 G2 X20 Y5 I5 J0\nG91 G3 X-10 Y0 R5")
    ends = [tuple(np.round(np.array(m.end) * 1e3, 9)) for m in prog.moves]
    assert ends == [(5, 5, 0), (10, 5, 0), (20, 5, 0), (10, 5, 0)]
    # I is relative to the block's start even in G90: the centre is (15, 5) mm.
    assert prog.moves[2].centre == pytest.approx((0.015, 0.005, 0.0), abs=1e-15)
    assert prog.moves[3].length == pytest.approx(math.pi * 0.005, rel=1e-12)
    assert prog.moves[2].length == pytest.approx(math.pi * 0.005, rel=1e-12)


def test_inch_units_and_feed_conversion():
    prog = parse_gcode("G20 G90 G0 X0 Y0 Z0\nG1 X1 F10\nG21 G1 X50.8")
    assert prog.moves[0].end == pytest.approx((0.0254, 0.0, 0.0), abs=1e-15)
    assert prog.moves[0].feed == pytest.approx(10 * 0.0254 / 60, rel=1e-15)
    assert prog.moves[1].end[0] == pytest.approx(0.0508, abs=1e-15)
    # F keeps the value it was given in (10 in/min), not re-read in mm after G21.
    assert prog.moves[1].feed == prog.moves[0].feed
    assert _prog("G1 X1 F60000").moves[0].feed == pytest.approx(1.0, rel=1e-15)
    assert _prog("G1 X1 F1200").moves[0].feed == pytest.approx(0.02, rel=1e-15)


def test_modal_state_carries_over_lines():
    prog = _prog("G1 X1 F600\nX2\nG0 X3\nY1\nG1 X4\nG18 G2 X6 Z0 R1\nX8 R1")
    kinds = [m.kind for m in prog.moves]
    assert kinds == ["linear", "linear", "rapid", "rapid", "linear", "arc", "arc"]
    assert [m.feed for m in prog.moves] == [0.01, 0.01, None, None, 0.01, 0.01, 0.01]
    assert [m.plane for m in prog.moves[-2:]] == [1, 1]
    assert [m.line for m in prog.moves] == [3, 4, 5, 6, 7, 8, 9]


def test_origin_and_start():
    prog = _prog("G1 X1 Y2 Z3 F600", origin=(1.0, 2.0, 3.0))
    assert prog.moves[0].start == (1.0, 2.0, 3.0)
    assert prog.moves[0].end == pytest.approx((1.001, 2.002, 3.003), abs=1e-15)
    prog = parse_gcode("G0 X10 Y0 Z0\nG1 X20 F600", start=(0.5, 0.5, 0.5))
    assert prog.moves[0].kind == "rapid" and prog.moves[0].start == (0.5, 0.5, 0.5)
    assert prog.moves[0].axis_start == (0.0, 0.0, -1.0)
    assert prog.moves[1].end == pytest.approx((0.02, 0.0, 0.0), abs=1e-15)


def test_comments_line_numbers_percent_and_end_of_program():
    text = ("%\n\n(header; with a semicolon)\nN10 G21 G90 (inline) G0 X0 Y0 Z0 ; tail\n"
            "n20 g1 x1 f600\nN30 M30\n%\n")
    prog = parse_gcode(text)
    assert len(prog.moves) == 1 and prog.moves[0].line == 5
    assert prog.source == text


# ---------------------------------------------------------------- orientation

def test_ab_angles_give_the_tool_axis():
    assert ab_axis(0, 0) == (0.0, 0.0, -1.0)
    assert ab_axis(90, 0) == pytest.approx((0, 1, 0), abs=1e-15)
    assert ab_axis(0, 90) == pytest.approx((-1, 0, 0), abs=1e-15)
    assert ab_axis(-90, 0) == pytest.approx((0, -1, 0), abs=1e-15)
    prog = _prog("G1 X1 A90 F600\nX2 B90")
    assert prog.moves[0].axis_end == pytest.approx((0, 1, 0), abs=1e-15)
    assert prog.moves[1].axis_end == pytest.approx(ab_axis(90, 90), abs=1e-15)


def test_slerp_midpoint_and_unit_axes():
    prog = _prog("G1 X10 A90 F600")
    smp = program_samples(prog, spacing=prog.length / 4 * (1 + 1e-9))
    assert smp.v[2] == pytest.approx((0, math.sqrt(0.5), -math.sqrt(0.5)), abs=1e-15)
    angles = np.arccos(np.clip(smp.v @ np.array([0.0, 0.0, -1.0]), -1, 1))
    assert np.allclose(angles, np.linspace(0, math.pi / 2, 5), atol=1e-12)  # uniform turn


def test_tool_vector_words_are_normalised():
    prog = _prog("G1 X1 A3=0 B3=3 C3=-4 F600\nX2 A30 B0")
    assert prog.moves[0].axis_end == pytest.approx((0, 0.6, -0.8), abs=1e-15)
    assert prog.moves[1].axis_end == pytest.approx(ab_axis(30, 0), abs=1e-15)


# ---------------------------------------------------------------- errors

BAD = [
    ("T1", 3, "unsupported word T1"),
    ("M3", 3, "unsupported word M3"),
    ("G5 X1", 3, "unsupported word G5"),
    ("G1 X1 Q2 F600", 3, "unsupported word Q"),
    ("G1 X1 @", 3, "column 7: not a G-code word"),
    ("G1 (ok) X1 F600 ;c\n G1 X2 (a) @", 4, "column 12: not a G-code word"),
    ("G2 X10 Y0 F600", 3, "without a centre"),
    ("G2 X10 Y0 I3 J0 F600", 3, "inconsistent radius"),
    ("G2 X10 Y0 R4.9 F600", 3, "too small for the chord"),
    ("G2 X0 Y0 R4.9 F600", 3, "distinct start and end"),
    ("G2 X10 Y0 I5 R5 F600", 3, "both R and I/J/K"),
    ("G17 G3 X10 Y0 I5 K1 F600", 3, "K is off the G17 plane"),
    ("G1 X1", 3, "before any feed"),
    ("G1 X1 F0", 3, "feed F0 must be > 0"),
    ("G1 X1 F-5", 3, "must be > 0"),
    ("G1 X" + "9" * 400 + " F600", 3, "not a finite number"),
    ("G1 X2000000 F600", 3, "absurd"),
    ("G1 X1 X2 F600", 3, "given twice"),
    ("G1 G2 X1 F600", 3, "conflicting words G1 and G2"),
    ("G1 A10 F600", 3, "only turns the tool"),
    ("G1 X1 A10 A3=1 B3=0 C3=0 F600", 3, "in one block"),
    ("G1 X1 A3=1 B3=0 F600", 3, "needs A3=, B3= and C3="),
    ("G1 X1 A3=0 B3=0 C3=0 F600", 3, "is zero"),
    ("G1 X1 B180 F600", 3, "reverses"),
    ("G1 X1 (open comment F600", 3, "not closed"),
]


@pytest.mark.parametrize("body, line, fault", BAD)
def test_bad_block_is_one_line_naming_the_line(body, line, fault):
    msg = _error(HEAD + body)
    assert msg.startswith(f"program line {line}: ")
    assert fault in msg


@pytest.mark.parametrize("text, fault", [
    ("G1 X1 Y1 Z1 F600\nG91 X0", "line 2: the program ends without a move"),
    ("G21\nF600\nX1 Y0 Z0", "line 3: a position or tool axis without G0/G1/G2/G3"),
    ("", "line 1: the program ends without a move"),
    ("(nothing)\n%\n", "line 2: the program ends without a move"),
    ("G91 G0 X0 Y0 Z0", "line 1: the first position needs X, Y and Z"),
    ("G0 X0 Y0", "line 1: the first position needs X, Y and Z"),
    ("F600\nG2 X0 Y0 Z0 I1", "line 2: G2 needs a known start"),
])
def test_bad_program_is_one_line(text, fault):
    assert fault in _error(text)


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.nc"
    bad.write_text(HEAD + "M3\n", encoding="utf-8")
    with pytest.raises(GCodeError, match=r"^bad\.nc line 3: unsupported word M3$"):
        read_gcode(bad)
    with pytest.raises(GCodeError, match=r"^nope\.nc: cannot read") as info:
        read_gcode(tmp_path / "nope.nc")
    assert "\n" not in str(info.value)


def test_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.nc"
    path.write_bytes(b"\xef\xbb\xbf" + (HEAD + "G1 X1 F600\n").encode())
    prog = read_gcode(path)
    assert prog.name == "bom.nc" and len(prog.moves) == 1


# ---------------------------------------------------------------- sampling and timing

def _check_samples(prog: NCProgram, spacing: float) -> None:
    smp = program_samples(prog, spacing)
    n = smp.s.size
    assert smp.p.shape == smp.v.shape == (n, 3) and smp.feed.shape == smp.line.shape == (n,)
    assert smp.s[0] == 0 and np.all(np.diff(smp.s) > 0)
    assert np.diff(smp.s).max() <= spacing * (1 + 1e-9)
    # Points at most the path distance apart (a chord is shorter than its arc).
    assert np.all(np.linalg.norm(np.diff(smp.p, axis=0), axis=1) <= np.diff(smp.s) + 1e-12)
    assert np.abs(np.linalg.norm(smp.v, axis=1) - 1).max() < 1e-12
    ends = np.cumsum([m.length for m in prog.moves])
    for m, s_end in zip(prog.moves, ends, strict=True):
        k = int(np.flatnonzero(np.isclose(smp.s, s_end, rtol=0, atol=1e-15))[0])
        assert tuple(smp.p[k]) == m.end and smp.line[k] == m.line
        assert np.count_nonzero(smp.line == m.line) >= 1 + (m is prog.moves[0])
    assert smp.s[-1] == pytest.approx(prog.length, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(radius=st.floats(1, 50), plane=st.sampled_from(["G17", "G18", "G19"]),
       cw=st.booleans(), dz=st.floats(-20, 20), spacing=st.floats(1e-4, 2e-2),
       tilt=st.floats(-80, 80))
def test_samples_properties(radius, plane, cw, dz, spacing, tilt):
    n = {"G17": 2, "G18": 1, "G19": 0}[plane]
    u, w = {2: (0, 1), 1: (2, 0), 0: (1, 2)}[n]
    xyz = "XYZ"
    start = f"{xyz[u]}{radius:.4f} {xyz[w]}0 {xyz[n]}0"
    arc = f"G{2 if cw else 3} {xyz[u]}{radius:.4f} {xyz[w]}0 {xyz[n]}{dz:.4f} " \
          f"{'IJK'[u]}{-radius:.4f} A{tilt:.3f}"
    prog = parse_gcode(f"G21 G90 {plane} F600\nG0 {start}\n{arc}\nG1 {xyz[u]}0 B10\n"
                       f"G0 {xyz[n]}0.001")
    _check_samples(prog, spacing)


def test_pocket_samples_properties():
    _check_samples(read_gcode(EXAMPLES / "pocket_arcs.nc", origin=CUBE_CENTRE), 1e-3)


def test_spacing_is_checked():
    with pytest.raises(GCodeError, match="spacing"):
        program_samples(_prog("G1 X1 F600"), spacing=0.0)


@pytest.mark.parametrize("length, feed, accel, spacing, exact", [
    (0.5, 1.0, 10.0, 1e-3, 0.5 / 1.0 + 1.0 / 10.0),  # trapezoid, ramps on the grid
    (0.5, 1.0, 10.0, 7e-4, 0.5 / 1.0 + 1.0 / 10.0),  # trapezoid, ramps off the grid
    (0.05, 1.0, 10.0, 1e-4, 2 * math.sqrt(0.05 / 10.0)),  # triangle: L < V^2 / a
    (0.0005, 1.0, 10.0, 1e-3, 2 * math.sqrt(0.0005 / 10.0)),  # one interval, rest to rest
])
def test_straight_line_time_is_analytic(length, feed, accel, spacing, exact):
    prog = _prog(f"G1 X{length * 1e3:g} F{feed * 60000:g}")
    t = constant_feed_times(program_samples(prog, spacing), accel)
    # On the grid the profile is exact; off it the ramp's last interval is a blend.
    tol = 1e-9 if spacing == 1e-3 or length < 0.1 else spacing / feed * 0.01
    assert t[-1] == pytest.approx(exact, abs=tol)


def _interval_speeds(smp, t):
    """Mean speed per interval (the speed at its time midpoint under constant
    acceleration) and the acceleration between midpoints."""
    vm = np.diff(smp.s) / np.diff(t)
    mid = 0.5 * (t[:-1] + t[1:])
    return vm, np.diff(vm) / np.diff(mid)


@settings(max_examples=30, deadline=None)
@given(feeds=st.lists(st.floats(100, 60000), min_size=1, max_size=5),
       accel=st.floats(0.5, 50), rapid=st.booleans())
def test_constant_feed_times_respect_feed_and_accel(feeds, accel, rapid):
    body = "".join(f"G1 X{10 * (i + 1)} F{f:.1f}\n" for i, f in enumerate(feeds))
    if rapid:
        body += "G0 Y20\nG1 X0 F3000\n"
    prog = _prog(body)
    smp = program_samples(prog, 5e-4)
    t = constant_feed_times(smp, accel, rapid_feed=0.5)
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    vm, am = _interval_speeds(smp, t)
    cap = np.where(np.isinf(smp.feed), 0.5, smp.feed)
    block_feed = np.maximum(cap[:-1], cap[1:])  # an interval's own block's feed
    assert np.all(vm <= block_feed * (1 + 1e-9))
    assert np.abs(am).max() <= accel * (1 + 1e-6)
    assert t[-1] >= prog.length / max(max(feeds) / 60000, 0.5 if rapid else 0)


def test_feed_decrease_is_approached_in_time():
    prog = _prog("G1 X100 F60000\nX101 F600")  # 1 m/s down to 0.01 m/s
    smp = program_samples(prog, 1e-4)
    t = constant_feed_times(smp, 10.0)
    vm, _ = _interval_speeds(smp, t)
    slow = smp.line[1:] == 4
    assert vm[slow].max() <= 0.01 * (1 + 1e-9)
    assert vm.max() > 0.9  # the fast block does reach its feed


def test_timing_arguments_are_checked():
    smp = program_samples(_prog("G1 X1 F600"))
    for kw in ({"accel": 0.0}, {"accel": math.inf}, {"accel": 1.0, "rapid_feed": -1.0}):
        with pytest.raises(GCodeError):
            constant_feed_times(smp, **kw)
