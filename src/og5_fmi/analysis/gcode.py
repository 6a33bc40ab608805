"""NC programs (G-code) of a 5-axis machine read into a sampled tool path.

A program is read block by block into :class:`Move` s (rapid, linear, arc or helix, each
with a start and end tool axis) and sampled by :func:`program_samples` into positions and
unit tool axes along the path, with the programmed feed as an upper bound;
:func:`constant_feed_times` times the samples at that feed under an acceleration limit.

Reading. Own tokenizer (:mod:`og5_fmi.analysis.gcode_words`, a separate module only to
keep this one under the 500-line cap), not ``gcodeparser``: gcodeparser 0.3 silently drops
words it does not know (the Siemens tool vector ``A3= B3= C3=``, a whole line of them),
loses inline ``( ... )`` comments, numbers lines from 0 among its parsed commands only, and
splits ``X1e400`` into ``X1 E400``; an unknown word must be an error naming the line, not
vanish. Comments ``( ... )`` and ``; ...``, ``N`` numbers, ``%`` lines and blank lines are
skipped; M2/M30 (end of program) are accepted and ignored (later lines are still read).
Errors name the physical line (1-based) of the text, not the N word.

Supported: G0, G1, G2/G3 (clockwise / counter-clockwise seen from the plane's positive
normal; centre by I J K offsets from the start point, always incremental, or by R: R > 0
the short arc, R < 0 the long one; IJK with start = end is a full circle), G17/G18/G19
(planes XY, ZX, YZ; the normal coordinate may change linearly: a helix; an offset along
the normal is refused), G20/G21 (inch/mm), G90/G91 (absolute/incremental X Y Z; A and B
are always absolute), F (feed per minute, modal, in the units active when it is read).
Numbers must be finite with |value| <= 1e6 in the program's units.

Units: everything returned is SI (m, m/s, rad); F mm/min becomes F / 60000 m/s.

Start and origin. ``origin`` (m) is a work offset added to every absolute position. The
machine has no zero, so without ``start`` the first G0/G1 only positions the tool: it must
give X, Y and Z in G90 and becomes the path's start (no move is made, its A/B set the start
axis). With ``start`` (m, machine frame, origin not added) that block is a move from
``start`` and the start axis is the home axis (0, 0, -1).

Orientation. A, B in degrees give the tool axis ``v = Ry(B) Rx(A) (0, 0, -1)``, i.e.
``v = (-sin B cos A, sin A, -cos B cos A)``; ``A3= B3= C3=`` give it as a vector
(normalised). Along a block the axis turns by slerp from its start to its end value in the
block's path fraction. A block that only turns the tool is refused; a block that neither
moves nor turns does nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from og5_fmi.analysis.gcode_words import BlockError, tokenize
from og5_fmi.errors import GCodeError

__all__ = ["Move", "NCProgram", "PathSamples", "ab_axis", "parse_gcode", "program_samples",
           "read_gcode"]

_PLANE = {17: 2, 18: 1, 19: 0}  # G code -> normal axis index
_IN_PLANE = {2: (0, 1), 1: (2, 0), 0: (1, 2)}  # normal -> (u, w), (u, w, n) right-handed
_UNIT = {20: 25.4e-3, 21: 1e-3}  # metres per program unit
_HOME = (0.0, 0.0, -1.0)
_RADIUS_TOL = 1e-6


@dataclass(frozen=True)
class Move:
    """One block's motion.

    Attributes
    ----------
    kind : {"rapid", "linear", "arc"}
    line : int
        Line of the block in the program text (1-based).
    start, end : tuple of 3 float
        End points [m].
    centre : tuple of 3 float or None
        Arc centre [m], at the start's normal coordinate; None for straight moves.
    plane : int
        Index of the arc plane's normal (2: G17 XY, 1: G18 ZX, 0: G19 YZ).
    clockwise : bool
        G2 (True) or G3, seen from the plane's positive normal.
    feed : float or None
        Programmed feed [m/s]; None for a rapid.
    axis_start, axis_end : tuple of 3 float
        Unit tool axis at the block's start and end [1].
    length : float
        Path length of the block (line, arc or helix) [m].
    """

    kind: str
    line: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    centre: tuple[float, float, float] | None
    plane: int
    clockwise: bool
    feed: float | None
    axis_start: tuple[float, float, float]
    axis_end: tuple[float, float, float]
    length: float


@dataclass(frozen=True)
class NCProgram:
    """A read NC program: its moves in order, its name and its text (``source``)."""

    moves: tuple[Move, ...]
    name: str = "program"
    source: str = ""

    @property
    def length(self) -> float:
        """Total path length of the moves [m]."""
        return float(sum(m.length for m in self.moves))


@dataclass(frozen=True)
class PathSamples:
    """A program sampled along its path.

    Attributes
    ----------
    s : ndarray, shape (N,)
        Cumulative path length, strictly increasing from 0 [m].
    p : ndarray, shape (N, 3)
        Tool point [m].
    v : ndarray, shape (N, 3)
        Unit tool axis [1].
    feed : ndarray, shape (N,)
        Programmed feed as an upper bound [m/s]: ``inf`` on rapids, the lower of the two
        blocks' feeds at a block junction.
    line : ndarray of int, shape (N,)
        Line of the block a sample belongs to (a junction belongs to the ending block).
    name : str
    """

    s: np.ndarray
    p: np.ndarray
    v: np.ndarray
    feed: np.ndarray
    line: np.ndarray
    name: str = "program"


@dataclass(frozen=True)
class _State:
    """Modal state between blocks: position [m] (None: not yet known), tool axis, A/B [deg]
    (None after a tool vector), motion G code, plane normal, metres per unit, G90, feed."""

    pos: tuple[float, float, float] | None = None
    axis: tuple[float, float, float] = _HOME
    ab: tuple[float, float] | None = (0.0, 0.0)
    motion: int | None = None
    plane: int = 2
    unit: float = 1e-3
    absolute: bool = True
    feed: float | None = None


def _modal(gs: set[int], words: dict[str, float], st: _State) -> _State:
    """The state after the block's G codes and F (units first: F is read in them)."""
    changes: dict = {}
    for g in gs:
        if g in _UNIT:
            changes["unit"] = _UNIT[g]
        elif g in _PLANE:
            changes["plane"] = _PLANE[g]
        elif g in (90, 91):
            changes["absolute"] = g == 90
        else:
            changes["motion"] = g
    st = replace(st, **changes)
    if "F" in words:
        if not words["F"] > 0:
            raise BlockError(f"feed F{words['F']:g} must be > 0")
        st = replace(st, feed=words["F"] * st.unit / 60.0)
    return st


def _target(words: dict[str, float], st: _State, origin: tuple) -> tuple | None:
    """The block's end position [m] (the current one if it names no X, Y, Z)."""
    if not any(k in words for k in "XYZ"):
        return st.pos
    if st.pos is None and not (st.absolute and all(k in words for k in "XYZ")):
        raise BlockError("the first position needs X, Y and Z in G90 (or pass start)")
    out = []
    for i, k in enumerate("XYZ"):
        if k not in words:
            out.append(st.pos[i])
        elif st.absolute:
            out.append(words[k] * st.unit + origin[i])
        else:
            out.append(st.pos[i] + words[k] * st.unit)
    return tuple(out)


def ab_axis(a_deg: float, b_deg: float) -> tuple[float, float, float]:
    """Tool axis ``Ry(B) Rx(A) (0, 0, -1)`` of the angles A, B [deg] (unit 3-vector)."""
    a, b = math.radians(a_deg), math.radians(b_deg)
    return (-math.sin(b) * math.cos(a), math.sin(a), -math.cos(b) * math.cos(a))


def _orientation(words: dict[str, float], st: _State) -> tuple[tuple, tuple | None]:
    """The block's end tool axis and A/B state (from A/B, a tool vector, or unchanged)."""
    vec = [k for k in ("A3=", "B3=", "C3=") if k in words]
    ab = [k for k in "AB" if k in words]
    if vec and ab:
        raise BlockError("A/B and a tool vector A3= B3= C3= in one block")
    if vec:
        if len(vec) < 3:
            raise BlockError("a tool vector needs A3=, B3= and C3=")
        w = np.array([words[k] for k in ("A3=", "B3=", "C3=")])
        n = float(np.linalg.norm(w))
        if not n > 0:
            raise BlockError("the tool vector A3= B3= C3= is zero")
        return tuple(float(x) for x in w / n), None
    if ab:
        if st.ab is None and len(ab) < 2:
            raise BlockError("after a tool vector give both A and B")
        a = words.get("A", st.ab[0] if st.ab else 0.0)
        b = words.get("B", st.ab[1] if st.ab else 0.0)
        return ab_axis(a, b), (a, b)
    return st.axis, st.ab


def _r_centre(s, e, radius: float, u: int, w: int, clockwise: bool) -> np.ndarray:
    """Centre of an R arc from ``s`` to ``e`` (R > 0 short arc, R < 0 long arc) [m]."""
    chord = math.hypot(e[u] - s[u], e[w] - s[w])
    if chord == 0:
        raise BlockError("an R arc needs distinct start and end points")
    if chord > 2 * abs(radius) * (1 + _RADIUS_TOL):
        raise BlockError(f"R{radius * 1e3:g} mm is too small for the chord "
                          f"{chord * 1e3:.6g} mm")
    h = math.sqrt(max(radius * radius - 0.25 * chord * chord, 0.0))
    left = (-(e[w] - s[w]) / chord, (e[u] - s[u]) / chord)  # chord turned by +90 deg
    # A CCW short arc has its centre on the chord's left; CW or long arcs flip the side.
    side = (-1.0 if clockwise else 1.0) * (1.0 if radius > 0 else -1.0)
    c = np.array(s, dtype=float)
    c[u] = 0.5 * (s[u] + e[u]) + side * h * left[0]
    c[w] = 0.5 * (s[w] + e[w]) + side * h * left[1]
    return c


def _arc_sweep(s, e, c, n: int, clockwise: bool) -> tuple[float, float, float, float]:
    """Start angle, signed sweep [rad] and start/end radii [m] of an arc about ``c``."""
    u, w = _IN_PLANE[n]
    r0 = math.hypot(s[u] - c[u], s[w] - c[w])
    r1 = math.hypot(e[u] - c[u], e[w] - c[w])
    th0 = math.atan2(s[w] - c[w], s[u] - c[u])
    if math.hypot(e[u] - s[u], e[w] - s[w]) <= 1e-9 * r0:
        return th0, (-2 * math.pi if clockwise else 2 * math.pi), r0, r1  # full circle
    d = (math.atan2(e[w] - c[w], e[u] - c[u]) - th0) % (2 * math.pi)
    return th0, (d - 2 * math.pi if clockwise else d), r0, r1


def _arc(s, e, words: dict[str, float], st: _State) -> tuple[tuple, float]:
    """Centre [m] and length [m] of the G2/G3 block from ``s`` to ``e``."""
    n, clockwise = st.plane, st.motion == 2
    u, w = _IN_PLANE[n]
    name = f"G{st.motion}"
    if "R" in words:
        if any(k in words for k in "IJK"):
            raise BlockError(f"{name} with both R and I/J/K")
        c = _r_centre(s, e, words["R"] * st.unit, u, w, clockwise)
    else:
        if not any("IJK"[k] in words for k in (u, w)):
            raise BlockError(f"{name} without a centre (I/J/K or R)")
        if words.get("IJK"[n], 0.0) != 0.0:
            raise BlockError(f"{'IJK'[n]} is off the G{[19, 18, 17][n]} plane")
        c = np.array(s, dtype=float)
        for k in (u, w):
            c[k] += words.get("IJK"[k], 0.0) * st.unit
    _, sweep, r0, r1 = _arc_sweep(s, e, c, n, clockwise)
    if not r0 > 0 or abs(r0 - r1) > _RADIUS_TOL * max(r0, r1):
        raise BlockError(f"inconsistent radius: {r0 * 1e3:.9g} mm at the start, "
                          f"{r1 * 1e3:.9g} mm at the end")
    length = math.hypot(0.5 * (r0 + r1) * sweep, e[n] - s[n])
    return tuple(float(x) for x in c), length


def _block(gs, words, st: _State, line: int, origin) -> tuple[_State, Move | None]:
    """Apply one tokenized block: the new state and the move it makes (or None)."""
    st = _modal(gs, words, st)
    end = _target(words, st, origin)
    axis, ab = _orientation(words, st)
    if sum(a * b for a, b in zip(axis, st.axis, strict=True)) < -1 + 1e-12:
        raise BlockError("the tool axis reverses in one block (no unique way to turn it)")
    # An arc block with a centre moves even back to its start: the full circle.
    arc = st.motion in (2, 3) and any(k in words for k in "IJKR")
    moved = end != st.pos or axis != st.axis or arc
    if not moved:
        return replace(st, ab=ab), None
    if st.motion is None:
        raise BlockError("a position or tool axis without G0/G1/G2/G3")
    if st.motion != 0 and st.feed is None:
        raise BlockError(f"G{st.motion} before any feed F")
    new = replace(st, pos=end, axis=axis, ab=ab)
    if st.pos is None:  # the first position is the path's start (module docstring)
        if st.motion > 1:
            raise BlockError(f"G{st.motion} needs a known start: program a G0/G1 first")
        return new, None
    centre = None
    if st.motion > 1:
        centre, length = _arc(st.pos, end, words, st)
    else:
        length = math.dist(st.pos, end)
    if length == 0:
        raise BlockError("a move that only turns the tool is not supported")
    kind = ("rapid", "linear", "arc", "arc")[st.motion]
    move = Move(kind, line, st.pos, end, centre, st.plane, st.motion == 2,
                None if st.motion == 0 else st.feed, st.axis, axis, length)
    return new, move


def parse_gcode(text: str, name: str = "program", origin=(0.0, 0.0, 0.0),
                start=None) -> NCProgram:
    """Read an NC program from its text (see the module docstring for what is supported).

    Parameters
    ----------
    text : str
        The program.
    name : str
        Name used in error messages and kept on the program.
    origin : 3 floats
        Work offset added to every absolute programmed position [m].
    start : 3 floats, optional
        Start position in the machine frame [m]; default: the first programmed position.

    Returns
    -------
    NCProgram

    Raises
    ------
    GCodeError
        One line ``"<name> line <n>: <fault>"`` for the first faulty block, or for a
        program without moves.
    """
    origin = tuple(float(x) for x in origin)
    st = _State()
    if start is not None:
        st = replace(st, pos=tuple(float(x) for x in start))
    for vec, what in ((origin, "origin"), (st.pos, "start")):
        if vec is not None and (len(vec) != 3 or not all(map(math.isfinite, vec))):
            raise GCodeError(f"{name}: {what} must be 3 finite numbers (m), got {vec}")
    moves = []
    lines = text.splitlines()
    for number, raw in enumerate(lines, start=1):
        if raw.strip().startswith("%"):
            continue
        try:
            gs, words = tokenize(raw)
            st, move = _block(gs, words, st, number, origin)
        except BlockError as err:
            raise GCodeError(f"{name} line {number}: {err}") from None
        if move is not None:
            moves.append(move)
    if not moves:
        raise GCodeError(f"{name} line {max(len(lines), 1)}: the program ends without a move")
    return NCProgram(tuple(moves), name, text)


def read_gcode(path, origin=(0.0, 0.0, 0.0), start=None) -> NCProgram:
    """Read an NC program file (UTF-8, a byte-order mark accepted) with :func:`parse_gcode`;
    errors name the file (``path.name``). ``origin`` and ``start`` [m] as there."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise GCodeError(f"{path.name}: cannot read {path}: "
                         f"{getattr(err, 'strerror', None) or err}") from None
    return parse_gcode(text, name=path.name, origin=origin, start=start)


def _slerp(a, b, f: np.ndarray) -> np.ndarray:
    """Unit vectors turning from ``a`` to ``b`` on the great circle at fractions f, (K, 3)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    omega = math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))
    f = f[:, None]
    if omega < 1e-9:  # (nearly) no turn: the chord is the arc
        out = (1 - f) * a + f * b
    else:
        out = (np.sin((1 - f) * omega) * a + np.sin(f * omega) * b) / math.sin(omega)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _move_points(m: Move, f: np.ndarray) -> np.ndarray:
    """Points of a move at path fractions f [m], (K, 3); the end exactly at f = 1."""
    s, e = np.asarray(m.start), np.asarray(m.end)
    if m.centre is None:
        p = s + f[:, None] * (e - s)
    else:
        u, w = _IN_PLANE[m.plane]
        th0, sweep, r0, r1 = _arc_sweep(m.start, m.end, m.centre, m.plane, m.clockwise)
        th, r = th0 + f * sweep, r0 + f * (r1 - r0)  # r1 = r0 within 1e-6 relative
        p = np.empty((f.size, 3))
        p[:, u] = m.centre[u] + r * np.cos(th)
        p[:, w] = m.centre[w] + r * np.sin(th)
        p[:, m.plane] = s[m.plane] + f * (e[m.plane] - s[m.plane])
    p[-1] = e
    return p


def program_samples(program: NCProgram, spacing: float = 1e-3) -> PathSamples:
    """Sample a program along its path.

    Parameters
    ----------
    program : NCProgram
    spacing : float
        Largest path distance between samples [m].

    Returns
    -------
    PathSamples
        Each block with at least 2 samples, evenly spaced in its path fraction, its end
        points included once; the tool axis by slerp over the fraction.
    """
    if not (math.isfinite(spacing) and spacing > 0):
        raise GCodeError(f"{program.name}: spacing must be > 0 m, got {spacing}")
    s_parts, p_parts, v_parts, feed_parts, line_parts = [], [], [], [], []
    offset = 0.0
    for i, m in enumerate(program.moves):
        f = np.linspace(0.0, 1.0, max(1, math.ceil(m.length / spacing)) + 1)
        feed = math.inf if m.feed is None else m.feed
        first = 0 if i == 0 else 1  # a junction sample belongs to the ending block
        if i > 0:
            feed_parts[-1][-1] = min(feed_parts[-1][-1], feed)
        s_parts.append(offset + f[first:] * m.length)
        s_parts[-1][-1] = offset + m.length
        p_parts.append(_move_points(m, f)[first:])
        v_parts.append(_slerp(m.axis_start, m.axis_end, f)[first:])
        feed_parts.append(np.full(f.size - first, feed))
        line_parts.append(np.full(f.size - first, m.line, dtype=int))
        offset += m.length
    return PathSamples(np.concatenate(s_parts), np.concatenate(p_parts),
                       np.concatenate(v_parts), np.concatenate(feed_parts),
                       np.concatenate(line_parts), program.name)
