"""What a closed loop is, whatever engine runs it: :class:`ClosedLoop`, and the options of
the engine that runs it over FMUs, :class:`FmuOptions`.

A :class:`ClosedLoop` is the system (the machine with its placement, the five motors and
their transmissions and tuning) and the case (the trajectory and the tool force), with
the coupling's settings. :func:`og5_fmi.cosim.run_loop` runs one on any engine:

- ``"fmu"``: the fixed-step master over the mechanism FMU (:mod:`og5_fmi.cosim.master`),
  with :class:`FmuOptions` choosing the FMUs (mechanism, optionally the trajectory source
  and the drives as FMUs) and whether the loop runs in compiled C around the FMU calls;
- ``"batch"``: the whole loop in generated C over the model the FMU wraps
  (:mod:`og5_fmi.cosim.batch`), many loops at once; each equals the ``"fmu"`` run;
- ``"monolithic"``: drives and mechanism integrated as one ODE, the exact reference the
  co-simulation is proven against (:mod:`og5_fmi.cosim.monolithic`; the coupling settings
  do not apply to it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor
from og5_fmi.analysis.params import Machine
from og5_fmi.errors import Og5Error

__all__ = ["COUPLINGS", "ENGINES", "ClosedLoop", "FmuOptions"]

#: The engines :func:`og5_fmi.cosim.run_loop` knows, and ``"auto"`` (the batch engine
#: where a C compiler is available and the FMU options are the defaults, else ``"fmu"``).
ENGINES = ("auto", "fmu", "batch", "monolithic")

#: How the drives meet the mechanism: ``lumped`` and ``naive`` around its inverse dynamics
#: (efforts fed back), ``plant`` around its forward dynamics (``Og5Plant``).
COUPLINGS = ("lumped", "naive", "plant")


@dataclass(frozen=True)
class ClosedLoop:
    """One closed loop: the system and the case, independent of the engine.

    Attributes
    ----------
    trajectory : Trajectory or ToolPath
        Reference motion (``duration`` and ``sample(t=...)``).
    machine : Machine
        Mechanism parameters, placement included.
    motors : 5 Motor, optional
        Motor per joint (q order); a wrist actuator's ``gear`` is its transmission. None:
        :func:`~og5_fmi.drive.axis.default_motors`.
    dt : float
        Communication step [s].
    coupling : {"lumped", "naive", "plant"}
        ``lumped``: each drive carries the mechanism's M_ii at the start pose, the rest is
        fed back; ``naive``: nothing lumped, the whole effort fed back (unstable at 1 kHz);
        ``plant``: the drives in torque mode around the mechanism's forward dynamics
        (``Og5Plant``, :mod:`og5_fmi.cosim.plant_loop`; ``corrector`` does not apply).
    catalog : Catalog, optional
        For the default motors and ball screw.
    tunings : 5 Tuning, optional
        Controller gains per axis (None: the default rule).
    screw : BallScrew or Transmission or tuple of 3, optional
        Transmission of the prismatic axes, or one per prismatic axis (default the
        catalogue's ball screw).
    divergence_limit : float
        |tracking error| that ends the run as diverged [m | rad].
    f_tool : 3 float or array (n, 3)
        Tool-tip force of the workpiece on the tool [N]: constant, or one row per
        communication point ``k dt`` (a profile, held over each step).
    corrector : bool
        Predictor-corrector coupling (second order over the step; False: the remainder at
        t_k held, first order).
    """

    trajectory: Any
    machine: Machine
    motors: tuple[Motor, ...] | None = None
    dt: float = 1e-3
    coupling: str = "lumped"
    catalog: Catalog | None = field(default=None, compare=False, repr=False)
    tunings: tuple | None = None
    screw: Any = None
    divergence_limit: float = 0.05
    f_tool: Any = (0.0, 0.0, 0.0)
    corrector: bool = True

    def __post_init__(self) -> None:
        if self.coupling not in COUPLINGS:
            raise Og5Error(f"coupling must be one of {', '.join(map(repr, COUPLINGS))}, got "
                           f"{self.coupling!r}")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise Og5Error(f"dt must be > 0 s, got {self.dt}")
        if self.corrector not in (True, False):
            raise Og5Error(f"corrector must be True or False, got {self.corrector!r}")
        if self.motors is not None:
            object.__setattr__(self, "motors", tuple(self.motors))
            if len(self.motors) != 5:
                raise Og5Error(f"need 5 motors (q order), got {len(self.motors)}")
        if self.tunings is not None:
            object.__setattr__(self, "tunings", tuple(self.tunings))
        a = np.asarray(self.f_tool, dtype=float)
        object.__setattr__(self, "f_tool", tuple(float(x) for x in a) if a.shape == (3,)
                           else np.ascontiguousarray(a))  # a profile: checked at the run

    def cosim_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of the :func:`~og5_fmi.cosim.run_cosim` call this loop is."""
        return {"trajectory": self.trajectory, "machine": self.machine, "motors": self.motors,
                "dt": self.dt, "coupling": self.coupling, "catalog": self.catalog,
                "tunings": self.tunings, "screw": self.screw,
                "divergence_limit": self.divergence_limit, "f_tool": self.f_tool,
                "corrector": self.corrector}

    @classmethod
    def from_cosim_kwargs(cls, trajectory, machine: Machine, **kwargs) -> ClosedLoop:
        """The loop of ``run_cosim(trajectory, machine, **kwargs)`` (its FMU options,
        :class:`FmuOptions`, and ``progress`` are accepted and left out).

        Raises
        ------
        Og5Error
            An unknown argument.
        """
        engine = {f for f in FmuOptions.__dataclass_fields__} | {"fmu_path", "progress"}
        unknown = set(kwargs) - engine - set(cls.__dataclass_fields__)
        if unknown:
            raise Og5Error(f"unknown run_cosim argument {sorted(unknown)[0]!r}")
        return cls(trajectory, machine, **{k: v for k, v in kwargs.items()
                                           if k in cls.__dataclass_fields__})


@dataclass(frozen=True)
class FmuOptions:
    """How the ``"fmu"`` engine runs a :class:`ClosedLoop`.

    Attributes
    ----------
    fmu_path : path, optional
        Mechanism FMU (default :func:`~og5_fmi.fmus.build.default_mechanism_fmu`, the native
        ``Og5InverseDynamicsNative``; any FMU with the contract, e.g. the pythonfmu export;
        with ``coupling="plant"`` an ``Og5Plant``, default built on first use).
    source : {"python", "fmu"}
        The reference from the trajectory object, or from the ``Og5Trajectory`` FMU (only
        for a :class:`~og5_fmi.analysis.trajectory.Trajectory`).
    trajectory_fmu : path, optional
        The trajectory FMU for ``source="fmu"`` (default: built on first use).
    drives : {"model", "fmu"}
        The in-process drive model, or five ``Og5Drive`` FMUs with the same parameters.
    drive_fmu : path, optional
        ``Og5Drive.fmu`` for ``drives="fmu"`` (default: built on first use).
    compiled : bool, optional
        The loop in compiled C around the FMU calls (bit for bit the Python loop); None:
        when a C compiler is available; False: the generated Python.
    """

    fmu_path: str | Path | None = None
    source: str = "python"
    trajectory_fmu: str | Path | None = None
    drives: str = "model"
    drive_fmu: str | Path | None = None
    compiled: bool | None = None

    def __post_init__(self) -> None:
        if self.source not in ("python", "fmu"):
            raise Og5Error(f"source must be 'python' or 'fmu', got {self.source!r}")
        if self.drives not in ("model", "fmu"):
            raise Og5Error(f"drives must be 'model' or 'fmu', got {self.drives!r}")
        if self.compiled not in (None, True, False):
            raise Og5Error(f"compiled must be None, True or False, got {self.compiled!r}")

    @property
    def batch_equivalent(self) -> bool:
        """True when the batch engine gives this engine's run (only the mechanism FMU,
        which the batch engine replaces by the model it wraps, may be chosen)."""
        return (self.source, self.trajectory_fmu, self.drives, self.drive_fmu) == (
            "python", None, "model", None)
