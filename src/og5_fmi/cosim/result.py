"""Results of a closed-loop run: :class:`CosimResult` (structured array, CSV, plot) and
:class:`CosimError` (a failed run, with the results up to the failure)."""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.model.names import JOINTS

__all__ = ["CHANNELS", "CosimError", "CosimResult", "column_names", "divergence_error",
           "fmu_failure", "structured", "variable_in"]

#: Per-axis result channels, in column order.
CHANNELS = ("ref", "actual", "error", "dq", "ddq", "motor_speed", "motor_torque", "current",
            "voltage", "load_effort")
_UNITS = {
    "prismatic": ("m", "m", "m", "m/s", "m/s2", "rad/s", "N.m", "A", "V", "N"),
    "wrist": ("rad", "rad", "rad", "rad/s", "rad/s2", "rad/s", "N.m", "A", "V", "N.m"),
}


class CosimError(Og5Error):
    """The co-simulation failed at ``time``; ``partial`` holds the results up to then.

    Attributes
    ----------
    time : float
        Communication point of the failure [s].
    fmu : str
        Failing FMU (or ``"master"`` for a divergence the master detected).
    variable : str or None
        The variable the FMU's message names.
    partial : CosimResult
        Every completed step; ``partial.to_csv(path)`` keeps them.
    """

    def __init__(self, message: str, time: float, fmu: str, variable: str | None,
                 partial: CosimResult):
        super().__init__(message)
        self.time, self.fmu, self.variable, self.partial = time, fmu, variable, partial


def variable_in(message: str) -> str | None:
    """The first variable of the mechanism FMU's contract a message names (its inputs,
    outputs and parameters, as whole words), or None."""
    names = [n for group in (contract.INPUTS, contract.OUTPUTS, contract.PARAMETERS)
             for n, _, _ in group]
    hits = [(m.start(), m.group(0)) for n in names
            for m in re.finditer(rf"(?<![A-Za-z_0-9]){re.escape(n)}(?![A-Za-z_0-9])", message)]
    return min(hits)[1] if hits else None


def divergence_error(t: float, joint: int, error: float, limit: float, coupling: str,
                     partial: CosimResult) -> CosimError:
    """The :class:`CosimError` of a loop whose ``joint`` (q index) lost track at ``t`` [s]:
    |tracking ``error``| beyond ``limit`` [m | rad] (``coupling`` named in the message)."""
    return CosimError(f"co-simulation diverged at t = {t:.6g} s: |{JOINTS[joint]} error| = "
                      f"{abs(error):.3g} > {limit} ({coupling} coupling)",
                      t, "master", JOINTS[joint], partial)


def fmu_failure(exc, t_fail: float, rows: np.ndarray, cols: list[str]) -> CosimError:
    """The :class:`CosimError` of an FMU call that failed at ``t_fail`` [s]
    (:class:`~og5_fmi.fmi.instance.FmuCallError` ``exc``: its last error log line names
    what went wrong), with the ``rows`` done as its partial result."""
    errors = [r.message for r in exc.log if r.status == "Error"]
    msg = errors[-1] if errors else (exc.log[-1].message if exc.log else str(exc))
    return CosimError(f"{exc.fmu} failed at t = {t_fail:.6g} s ({exc.call} returned "
                      f"{exc.status}): {msg}", t_fail, exc.fmu, variable_in(msg),
                      CosimResult(structured(rows, cols)))


def column_names() -> list[str]:
    """Column names of a result: ``t`` and ``<joint>.<channel>`` for every joint and
    :data:`CHANNELS` entry, joints in q order."""
    return ["t"] + [f"{j}.{c}" for j in JOINTS for c in CHANNELS]


def structured(buf: np.ndarray, cols: list[str]) -> np.ndarray:
    """Structured array with fields ``cols`` from the plain rows ``buf`` (n, len(cols))."""
    out = np.zeros(buf.shape[0], dtype=[(c, float) for c in cols])
    for j, c in enumerate(cols):
        out[c] = buf[:, j]
    return out


@dataclass
class CosimResult:
    """Time series of a closed-loop run (one row per communication point).

    Attributes
    ----------
    data : ndarray, structured
        Field ``t`` [s] and, per joint ``j`` of ``rho_1 .. theta_2``, fields ``j.ref``,
        ``j.actual``, ``j.error`` (ref - actual), ``j.dq``, ``j.ddq``, ``j.motor_speed``
        [rad/s], ``j.motor_torque`` [N.m], ``j.current`` [A], ``j.voltage`` [V],
        ``j.load_effort`` (the mechanism's effort Q_j) [N | N.m].
    motors : tuple of str
        Motor per axis.
    dt : float
        Step [s].
    coupling : str
        ``lumped``, ``naive``, ``plant`` or ``monolithic``.
    lumped_inertia : tuple of float
        M_ii lumped into each drive [kg | kg.m2].
    wall_time : float
        Wall-clock duration of the loop [s].
    fmu : str
        The mechanism FMU used.
    """

    data: np.ndarray
    motors: tuple[str, ...] = ()
    dt: float = 1e-3
    coupling: str = "lumped"
    lumped_inertia: tuple[float, ...] = ()
    wall_time: float = 0.0
    fmu: str = ""

    @property
    def t(self) -> np.ndarray:
        """Time [s], shape (N,)."""
        return self.data["t"]

    def axis(self, joint: str | int, channel: str) -> np.ndarray:
        """One channel of one joint (name or index in q order), shape (N,)."""
        name = JOINTS[joint] if isinstance(joint, int) else joint
        return self.data[f"{name}.{channel}"]

    def matrix(self, channel: str) -> np.ndarray:
        """One channel for all five joints, shape (N, 5)."""
        return np.column_stack([self.data[f"{j}.{channel}"] for j in JOINTS])

    def units(self) -> dict[str, str]:
        """Unit of every column."""
        out = {"t": "s"}
        for i, j in enumerate(JOINTS):
            fam = "prismatic" if i < 3 else "wrist"
            for c, u in zip(CHANNELS, _UNITS[fam], strict=True):
                out[f"{j}.{c}"] = u
        return out

    def to_csv(self, path: str | Path | None = None) -> str:
        """CSV text (header ``name [unit]``); written atomically to ``path`` if given."""
        from og5_fmi.files import atomic_write_text

        units = self.units()
        names = list(self.data.dtype.names)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow([f"{n} [{units[n]}]" for n in names])
        for row in self.data:
            w.writerow([f"{float(x):.12g}" for x in row])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text

    def plot(self, path: str | Path | None = None, title: str = "",
             other: CosimResult | None = None, other_label: str = ""):
        """Tracking errors, motor torques and motor speeds per axis against time; with
        ``other`` (another run of the same loop on the same steps, e.g. the drives around
        ``Og5Plant``) its tracking errors dashed in the same colours, labelled
        ``other_label``, and a fourth row: this run's motor torque minus ``other``'s (the
        curves of two close runs would hide each other)."""
        from og5_fmi.plotting import pyplot, save_figure

        plt = pyplot()
        rows = 3 if other is None else 4
        fig, axes = plt.subplots(rows, 2, figsize=(11, 2.8 * rows + 0.1), sharex=True)
        for col, sel, unit in ((0, range(3), "m"), (1, range(3, 5), "rad")):
            for i in sel:
                line, = axes[0, col].plot(self.t, self.axis(i, "error"), label=JOINTS[i])
                axes[1, col].plot(self.t, self.axis(i, "motor_torque"), label=JOINTS[i])
                axes[2, col].plot(self.t, self.axis(i, "motor_speed"), label=JOINTS[i])
                if other is not None:
                    axes[0, col].plot(other.t, other.axis(i, "error"), "--", lw=1.0,
                                      color=line.get_color(),
                                      label=f"{JOINTS[i]} {other_label}".rstrip())
                    axes[3, col].plot(self.t, self.axis(i, "motor_torque")
                                      - other.axis(i, "motor_torque"), label=JOINTS[i])
            axes[0, col].set_ylabel(f"tracking error [{unit}]")
            axes[1, col].set_ylabel("motor torque [N.m]")
            axes[2, col].set_ylabel("motor speed [rad/s]")
            if other is not None:
                axes[3, col].set_ylabel(f"torque minus {other_label or 'other'} [N.m]")
            axes[0, col].legend(fontsize=8)
            axes[rows - 1, col].set_xlabel("time [s]")
        axes[0, 0].set_title("prismatic axes")
        axes[0, 1].set_title("wrist axes")
        for a in axes.ravel():
            a.grid(True, alpha=0.3)
            a.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        if path is not None:
            save_figure(fig, path)
        return fig
