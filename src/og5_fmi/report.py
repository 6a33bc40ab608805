"""Figures and report files: the paper's figures, written atomically.

Every file is written to a temporary sibling and moved into place with ``os.replace``, so
an interrupted run never leaves a half-written artefact.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path

from og5_fmi.params import JOINTS


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp's 0600 is not what a user expects
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def save_figure(fig, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically (format from the suffix) and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        with contextlib.suppress(Exception):
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_UNITS_Q = ("m", "m/s", "m/s$^2$")
_UNITS_TH = ("rad", "rad/s", "rad/s$^2$")


def kinematics_figure(joints, title: str = ""):
    """Joint positions, rates and accelerations against time (paper Figs. 7-9, 11-13).

    Left column: prismatic joints rho_1..3; right column: wrist actuators theta_1, theta_2.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    t = joints.t
    rows = (joints.q, joints.dq, joints.ddq)
    labels_q = ("position", "rate", "acceleration")
    for r, arr in enumerate(rows):
        ax = axes[r, 0]
        for i in range(3):
            ax.plot(t, arr[:, i], label=f"$\\{JOINTS[i].replace('_', '_{')}}}$")
        ax.set_ylabel(f"{labels_q[r]} [{_UNITS_Q[r]}]")
        ax.grid(True, alpha=0.3)
        ax = axes[r, 1]
        for i in (3, 4):
            ax.plot(t, arr[:, i], label=f"$\\{JOINTS[i].replace('_', '_{')}}}$")
        ax.set_ylabel(f"{labels_q[r]} [{_UNITS_TH[r]}]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_title("prismatic joints (3-axis)")
    axes[0, 1].set_title("wrist actuators")
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[0, 1].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def dynamics_figure(result, title: str = ""):
    """3-axis forces, wrist torques and the energy balance (paper Figs. 15-17).

    The energy panel shows the actuators' cumulative work W(t) = integral(Q . q_dot) dt
    (composite Simpson, at every other sample) against Delta E(t) = E(t) - E(0), and their
    difference.
    """
    from scipy.integrate import cumulative_simpson

    plt = _pyplot()
    t = result.t
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    ax = axes[0, 0]
    for i in range(3):
        ax.plot(t, result.Q[:, i], label=f"$F_{i + 1}$")
    ax.set_ylabel("actuator force [N]")
    ax.set_title("3-axis actuator forces")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    for i in (3, 4):
        ax.plot(t, result.Q[:, i], label=f"$T_{i - 2}$")
    ax.set_ylabel("actuator torque [N.m]")
    ax.set_title("wrist actuator torques")
    ax.legend(fontsize=8)
    # Composite Simpson is exact to O(h^4) at every other sample; plot those only.
    work = cumulative_simpson(result.P_mech, x=t, initial=0.0)[::2]
    d_e = (result.energy - result.energy[0])[::2]
    t = t[::2]
    ax = axes[1, 0]
    ax.plot(t, work, label="W = $\\int Q \\cdot \\dot q\\, dt$")
    ax.plot(t, d_e, "--", label="$\\Delta E = \\Delta(E_{kin} + E_{pot})$")
    ax.set_ylabel("energy [J]")
    ax.set_title("energy balance")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.plot(t, work - d_e, color="C3")
    ax.set_ylabel("W - $\\Delta E$ [J]")
    ax.set_title("energy balance residual")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    for a in axes.ravel():
        a.grid(True, alpha=0.3)
    for a in axes[-1]:
        a.set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def format_table1(rows: dict[str, dict[str, float]], paper: dict[str, dict[str, float]]) -> str:
    """Text table of computed Table I values beside the paper's."""
    keys = ("Vx", "Vy", "Vz", "Ax", "Ay", "Az")
    head = f"{'case':<15}" + "".join(f"{k:>16}" for k in keys)
    lines = [
        "Table I: max |joint rate| [m/s] and |joint acceleration| [m/s2] (computed / paper)",
        head,
    ]
    for case, vals in rows.items():
        ref = paper.get(case, {})
        cells = "".join(
            f"{vals[k]:>9.3f} / {ref[k]:<4.2f}" if k in ref else f"{vals[k]:>16.3f}"
            for k in keys)
        lines.append(f"{case:<15}{cells}")
    return "\n".join(lines)
