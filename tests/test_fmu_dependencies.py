"""The native FMUs' ModelStructure is what they do: every input and parameter perturbed,
at initialisation and at a step, over seeded operating points, against the declared
``dependencies`` (FMI 2.0 ``Outputs`` / ``InitialUnknowns``, FMI 3.0 ``Output`` /
``InitialUnknown``), in both directions.

* Initialisation: the value set before ``ExitInitializationMode`` (``reset`` with start
  values), the initial outputs read: the outputs that change are exactly the initial
  unknown's dependencies.
* At a step (after a ``DoStep``, from a saved FMU state): set, outputs read at the same
  communication point, then after one more ``DoStep``. An input changes at the point
  exactly the outputs that declare it (direct feedthrough: what an importer's loop
  detection reads). Stateless FMUs: the outputs after the step, and those changed by a
  tunable parameter, follow the same function as at initialisation. ``Og5Drive``: nothing
  changes at the point (its outputs follow its state), every input reaches its outputs by
  the next step.

Perturbations are relative (:data:`REL`, of a scale where the value is 0), above rounding;
a change counts beyond :data:`TOL` relative. Discrete switches (``kind``, ``law``,
``delay_steps``, or any non-Real variable) are set to another valid value instead. A
declared dependency that no perturbation shows stands only if :data:`UNSEEN` lists it with
its reason. One instance per FMU, reset between perturbations.
"""

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmu_helpers import motion_rows, random_trajectories

from og5_fmi.analysis.kinematics import joint_motion
from og5_fmi.analysis.trajectory import MotionLaw, Trajectory
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.drive.native import KINDS
from og5_fmi.model.names import JOINTS
from og5_fmi.model.trajectory import KIND_CODES, LAW_CODES

#: Relative perturbation (|v| = 1 holds within UNIT_TOL = 1e-6 for a v component's).
REL = 1e-6
#: Relative change of an output that counts (rounding of a structural but cancelling
#: dependency, e.g. q = N q_ref / N, stays below).
TOL = 1e-12
#: Valid values of the discrete switches by FMU (the name without the FMI 3.0 ``3``).
SWITCHES = {
    "Og5TrajectoryNative": {"kind": tuple(KIND_CODES.values()),
                            "law": tuple(LAW_CODES.values())},
    "Og5Drive": {"kind": tuple(KINDS.values()), "delay_steps": (0, 1)},
}
#: Declared dependencies no perturbation shows, with the reason: {(fmu, output, known): why}.
#: The inverse-dynamics models' are structural zeros of the wrist's geometry (each wrist
#: body turns about one of its own axes) and of gravity along z, in the traced expressions
#: but not simplified away.
_AXIS = ("a body's offset or product of inertia along its own rotation axis {} does not "
         "enter {}")
_COUPLING = ("the {}'s products of inertia with its rotation axis {} couple theta_{} to "
             "theta_{} through M_45 only: their velocity terms in the bias cancel")
UNSEEN: dict[tuple[str, str, str], str] = {
    (fmu, out, known): why
    for fmu in ("Og5InverseDynamicsNative", "Og5InverseDynamicsJoint", "Og5Plant")
    for out, known, why in (
        ("E_pot", "proximal_1_com_x", _AXIS.format("e1 (horizontal)", "its height")),
        ("E_pot", "proximal_2_com_y", _AXIS.format("e2 (horizontal)", "its height")),
        ("M_44", "distal_com_x", _AXIS.format("x = e1", "its inertia about e1")),
        ("M_44", "distal_I_xy", _AXIS.format("x = e1", "its inertia about e1")),
        ("M_44", "distal_I_xz", _AXIS.format("x = e1", "its inertia about e1")),
        ("M_55", "terminal_com_y", _AXIS.format("y = e2", "its inertia about e2")),
        ("M_55", "terminal_I_xy", _AXIS.format("y = e2", "its inertia about e2")),
        ("M_55", "terminal_I_yz", _AXIS.format("y = e2", "its inertia about e2")),
        *[(f"M_{k}4", "distal_com_x", _AXIS.format("x = e4", "its velocity per theta_dot_1"))
          for k in (1, 2, 3)],
        *[(f"M_{k}5", "terminal_com_y", _AXIS.format("y = e3", "its velocity per theta_dot_2"))
          for k in (1, 2, 3)],
        *[("M_45", f"distal_I_{k}", _AXIS.format("x = e4", "u_d1 . I u_d2 (the first row of "
                                                   "I only)")) for k in ("yy", "zz", "yz")],
        ("h_4", "distal_com_x", _AXIS.format("x = e4", "the effort on theta_1")),
        ("h_5", "terminal_com_y", _AXIS.format("y = e3", "the effort on theta_2")),
        *[("h_4", f"distal_I_{k}", _COUPLING.format("distal", "e4 (x)", 1, 2))
          for k in ("xy", "xz")],
        *[("h_5", f"terminal_I_{k}", _COUPLING.format("terminal", "e3 (y)", 2, 1))
          for k in ("xy", "yz")],
        *[(f"h_{i}", "m_carriage", "the carriages move along x, y, z and gravity is along z "
           "(the FMUs have no g_x, g_y): their mass loads joints 1, 2 only when they "
           "accelerate, never at zero joint acceleration") for i in (1, 2)])}
NAMES = ("Og5InverseDynamicsNative", "Og5InverseDynamicsJoint", "Og5TrajectoryNative",
         "Og5Drive", "Og5Plant")
STATEFUL = {"Og5Drive", "Og5Plant"}
POINTS = 10


def model_structure(path):
    """(variables {name: attributes + type}, outputs, {output: Output deps},
    {output: InitialUnknown deps}) of the FMU at ``path``, scalar outputs only."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    fmi3 = root.get("fmiVersion").startswith("3")
    variables, by_key = {}, {}
    if fmi3:
        for el in root.find("ModelVariables"):
            attrs = dict(el.attrib, type=el.tag, array=el.find("Dimension") is not None)
            variables[attrs["name"]] = attrs
            by_key[attrs["valueReference"]] = attrs["name"]
    else:
        for k, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), 1):
            typ = next(iter(sv))
            attrs = dict(sv.attrib, **typ.attrib, type=typ.tag, array=False)
            variables[attrs["name"]] = attrs
            by_key[str(k)] = attrs["name"]
    structure = root.find("ModelStructure")
    tags = (("Output", "InitialUnknown") if fmi3 else ("Outputs/Unknown",
                                                       "InitialUnknowns/Unknown"))
    key = "valueReference" if fmi3 else "index"
    deps = []
    for tag in tags:
        deps.append({by_key[u.get(key)]: {by_key[d] for d in u.get("dependencies").split()}
                     for u in structure.findall(tag)})
    return variables, deps[0], deps[1]


def bumped(fmu, name, var, x, sign=1.0):
    """The perturbed value of ``name``: another valid value of a switch, else relative."""
    values = SWITCHES.get(fmu, {}).get(name)
    if values is None and var["type"] not in ("Real", "Float64"):
        lo, hi = int(var["min"]), int(var["max"])
        values = tuple(range(lo, hi + 1))
    if values is not None:
        return next(v for v in values if v != x)
    return x + sign * REL * (abs(x) if x != 0 else 1.0)


def changed(y0, y1):
    y0, y1 = np.asarray(y0), np.asarray(y1)
    return np.abs(y1 - y0) > TOL * np.maximum(np.abs(y0), np.abs(y1))


# ------------------------------------------------------------------- operating points

class Point:
    """An operating point: start values (inputs and parameters), start time, the input
    rows of the steps before the step perturbed, the communication step [s]."""

    def __init__(self, values, t0=0.0, rows=({},), h=1e-3):
        self.values, self.t0, self.rows, self.h = dict(values), t0, rows, h


def _rotated(tensor, rng):
    """``tensor`` (3x3) turned by a random rotation of up to 0.5 rad: a valid inertia tensor
    with products of inertia."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = rng.uniform(0.2, 0.5)
    r = np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k
    return r @ tensor @ r.T


_TENSOR = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def _mechanism_parameters(start, names, rng):
    """The defaults, each scaled by 0.9..1.1, a body's inertia tensor scaled and turned
    (:func:`_rotated`), the stroke, wrist range and L kept, the zero ones (friction,
    centres of mass) given small values."""
    out = {}
    for n in names:
        x = start[n]
        if n in ("rho_min", "rho_max", "wrist_range", "L") or "_I_" in n:
            out[n] = x
        elif x == 0.0:
            out[n] = rng.uniform(0.5, 2.0) * (1e-2 if "com" in n else 1.0)
        else:
            out[n] = x * rng.uniform(0.9, 1.1)
    for body in {n.split("_I_")[0] for n in names if "_I_" in n}:
        t = np.zeros((3, 3))
        for k, (i, j) in _TENSOR.items():
            t[i, j] = t[j, i] = start[f"{body}_I_{k}"]
        t = _rotated(t * rng.uniform(0.9, 1.1), rng)
        out.update({f"{body}_I_{k}": float(t[i, j]) for k, (i, j) in _TENSOR.items()})
    return out


def _joint_row(traj, t, geometry, f_tool):
    s = traj.sample(t=np.array([t]))
    j = joint_motion(s, geometry)
    return np.concatenate([j.q[0, :3], j.dq[0, :3], j.ddq[0, :3], j.q[0, 3:], j.dq[0, 3:],
                           j.ddq[0, 3:], f_tool])


def points(fmu, start, inputs, params, machine, rng):
    """:data:`POINTS` seeded operating points of ``fmu`` (start values ``start``)."""
    trajs = random_trajectories(int(rng.integers(1 << 30)), ["traj1", "traj2"] * POINTS)
    out = []
    for traj in trajs[:POINTS]:
        t = float(rng.uniform(0.2, 0.8) * traj.duration)
        if fmu in ("Og5InverseDynamicsNative", "Og5InverseDynamicsJoint"):
            f_tool = rng.uniform(-30.0, 30.0, 3)
            row = (_joint_row(traj, t, machine.geometry, f_tool) if fmu.endswith("Joint")
                   else motion_rows(traj.sample(t=np.array([t])), f_tool[None, :])[0])
            ins = dict(zip(inputs, map(float, row), strict=True))
            out.append(Point({**ins, **_mechanism_parameters(start, params, rng)},
                             rows=(ins,)))
        elif fmu == "Og5Plant":  # a state around home, moving; efforts, tool force, rates
            mechanism = [n for n in params if n != "sub_steps" and not n.endswith("_start")]
            values = _mechanism_parameters(start, mechanism, rng)
            home = np.array([start[f"{j}_start"] for j in JOINTS])
            state = [*(home + rng.uniform(-1, 1, 5) * [0.05, 0.05, 0.05, 0.7, 0.7]),
                     *rng.uniform(-1.0, 1.0, 5)]
            values.update(zip([f"{pre}{j}_start" for pre in ("", "d") for j in JOINTS], state,
                              strict=True))
            values.update({n: start[n] + rng.uniform(-20.0, 20.0) for n in inputs
                           if not n.startswith("drive_")})
            values.update({n: rng.uniform(0.1, 1.0) * (10.0 if "_rho_" in n else 1.0)
                           for n in inputs if n.startswith("drive_")})  # J, B >= 0
            values["sub_steps"] = int(rng.integers(1, 4))
            out.append(Point(values))
        elif fmu == "Og5TrajectoryNative":
            if len(out) % 4 >= 2:  # half of each kind: the constant law, with dwells
                traj = Trajectory(traj.kind, radius=traj.radius, speed=traj.speed,
                                  phi=traj.phi, gamma=traj.gamma, centre=traj.centre,
                                  law=MotionLaw("constant", dwell_start=0.05, dwell_end=0.05))
            values = traj.model_parameters(start["L"] * rng.uniform(0.99, 1.01))
            out.append(Point(values, t0=float(rng.uniform(0.1, 0.9) * traj.duration)))
        else:  # Og5Drive
            values = {n: start[n] * rng.uniform(0.9, 1.1) for n in params}
            values["efficiency"] = rng.uniform(0.6, 0.95)
            for name, codes in SWITCHES["Og5Drive"].items():
                values[name] = codes[int(rng.integers(len(codes)))]
            row = {"q_ref": rng.uniform(-0.1, 0.1), "dq_ref": rng.uniform(-0.5, 0.5),
                   "ddq_ref": rng.uniform(-5.0, 5.0), "load_effort": rng.uniform(-50.0, 50.0),
                   "load_inertia": rng.uniform(0.5, 5.0)}
            values.update(row)
            out.append(Point(values, rows=(row,) * 3, h=values["control_period"]))
    return out


# ------------------------------------------------------------------- the measurement

class Probe:
    """One instance of an FMU and the outputs that perturbations of each known change."""

    def __init__(self, fmu, path):
        self.fmu = fmu
        self.variables, self.out_deps, self.init_deps = model_structure(path)
        v = self.variables.values()
        self.outputs = [a["name"] for a in v if a["causality"] == "output" and not a["array"]]
        self.inputs = [a["name"] for a in v if a["causality"] == "input"]
        self.params = [a["name"] for a in v if a["causality"] in ("parameter",
                                                                   "structuralParameter")]
        self.start = {n: float(self.variables[n]["start"]) for n in self.inputs + self.params}
        self.inst = FmuInstance(path)
        self.out_refs = self.inst.refs(self.outputs)
        self.seen = {phase: {k: set() for k in self.inputs + self.params}
                     for phase in ("init", "point", "step")}

    def tunable(self, name):
        a = self.variables[name]
        return a["causality"] == "input" or a.get("variability") == "tunable"

    def _mark(self, phase, name, y0, y1):
        self.seen[phase][name] |= {o for o, c in zip(self.outputs, changed(y0, y1),
                                                     strict=True) if c}

    def _bumps(self, name, x):
        var = self.variables[name]
        first = bumped(self.fmu, name, var, x)
        return (first,) if first == bumped(self.fmu, name, var, x, -1.0) else (
            first, bumped(self.fmu, name, var, x, -1.0))

    def initial(self, point):
        """Initial outputs with each known perturbed before ExitInitializationMode."""
        self.inst.reset(point.values, point.t0)
        base = self.inst.get_real(self.out_refs)
        for name in self.inputs + self.params:
            for x in self._bumps(name, point.values[name]):  # the other side if refused
                try:
                    self.inst.reset({**point.values, name: x}, point.t0)
                except FmuCallError:
                    continue
                self._mark("init", name, base, self.inst.get_real(self.out_refs))
                break
            else:
                raise AssertionError(f"{self.fmu}: no valid perturbation of {name}")

    def stepped(self, point):
        """Outputs at the communication point and after one step, each tunable known
        perturbed after the steps of ``point.rows``."""
        self.inst.reset(point.values, point.t0)
        for row in point.rows:
            self.inst.set(row)
            self.inst.do_step(point.h)
        state, t = self.inst.get_state(), self.inst.time
        at = self.inst.get_real(self.out_refs)
        for _ in range(2 if self.fmu in STATEFUL else 1):
            self.inst.do_step(point.h)
        after = self.inst.get_real(self.out_refs)
        for name in self.inputs + self.params:
            if not self.tunable(name):
                continue
            x = self._bumps(name, point.values[name])[0]
            self.inst.set_state(state)
            self.inst.time = t
            self.inst.set({name: x})
            self._mark("point", name, at, self.inst.get_real(self.out_refs))
            h = x if name == "control_period" else point.h  # the drive steps at it only
            for _ in range(2 if self.fmu in STATEFUL else 1):  # a delayed command: 2
                self.inst.do_step(h)
            self._mark("step", name, after, self.inst.get_real(self.out_refs))
        self.inst.set_state(state)
        self.inst.free_state(state)

    def by_known(self, deps):
        """{known: outputs declaring it} of ``deps`` ({output: knowns})."""
        out = {k: set() for k in self.inputs + self.params}
        for o in self.outputs:
            for k in deps[o]:
                out[k].add(o)
        return out


def mismatches(fmu, expected, seen, what):
    """Lines naming each (known, output) declared but not seen (unless in UNSEEN) or seen
    but not declared."""
    lines = []
    for k in expected:
        extra = sorted(o for o in expected[k] - seen[k] if (fmu, o, k) not in UNSEEN)
        missing = sorted(seen[k] - expected[k])
        if missing:
            lines.append(f"{what}: {k} changes {missing}, not declared")
        if extra:
            lines.append(f"{what}: {k} declared for {extra}, no perturbation changes them")
    return lines


@pytest.fixture(scope="module")
def probes(fmus, fmus3, machine):
    rng = np.random.default_rng(20260522)
    out = {}
    for fmi, paths in (("2", fmus), ("3", fmus3)):
        for fmu in NAMES:
            probe = Probe(fmu, paths[fmu])
            try:
                for point in points(fmu, probe.start, probe.inputs, probe.params, machine,
                                    np.random.default_rng(rng.integers(1 << 30))):
                    probe.initial(point)
                    probe.stepped(point)
            finally:
                probe.inst.free()
            out[fmu, fmi] = probe
    return out


@pytest.mark.parametrize("fmi", ["2", "3"])
@pytest.mark.parametrize("fmu", NAMES)
def test_declared_dependencies_are_the_behaviour(probes, fmu, fmi):
    p = probes[fmu, fmi]
    init = p.by_known(p.init_deps)
    lines = mismatches(fmu, init, p.seen["init"], "initialisation")
    feed = p.by_known(p.out_deps)
    assert not any(feed[k] for k in p.params), "Outputs depend on inputs only"
    for phase in ("point", "step") if fmu not in STATEFUL else ("point",):
        tun = {k: (feed[k] if k in p.inputs else init[k] if fmu not in STATEFUL else set())
               for k in p.inputs + p.params if p.tunable(k)}
        lines += mismatches(fmu, tun, {k: p.seen[phase][k] for k in tun}, phase)
    if fmu in STATEFUL:  # no feedthrough, but each input acts by the next step
        lines += [f"step: input {k} reaches no output" for k in p.inputs
                  if not p.seen["step"][k]]
    assert not lines, f"{fmu} (FMI {fmi}):\n" + "\n".join(lines)
