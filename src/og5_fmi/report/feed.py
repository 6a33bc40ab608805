"""``og5 feed``'s outputs: ``feed.json``, ``feed.csv`` and ``feed.png`` of a verified feed.

Formats only: the figures come from :func:`og5_fmi.study.feed.feed_study`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from og5_fmi.files import atomic_write_text
from og5_fmi.outputs import check_output_folder, publish, staged
from og5_fmi.plotting import pyplot, save_figure

__all__ = ["FEED_MANIFEST", "active_segments", "feed_document", "feed_figure", "feed_lines",
           "write_feed"]


def active_segments(s: np.ndarray, active: list[str]) -> list[dict[str, Any]]:
    """The binding constraint along the path as segments ``{from_m, to_m, constraint}``
    (consecutive grid points with the same binding constraint merged)."""
    out: list[dict[str, Any]] = []
    for k, name in enumerate(active):
        if out and out[-1]["constraint"] == name:
            out[-1]["to_m"] = float(s[k])
        else:
            out.append({"from_m": float(s[max(k - 1, 0)]) if out else 0.0,
                        "to_m": float(s[k]), "constraint": name})
    return out


def feed_document(result) -> dict[str, Any]:
    """The ``feed.json`` document: cycle time, the active constraint per path segment, the
    closed-loop verification's largest utilisation and tracking error, the tries."""
    prof, summary = result.profile, result.summary
    head = summary["verdict"]["configured"]
    case = next(iter(summary["cases"].values()))
    track = {j: a["max_tracking_error"] for j, a in case["axes"].items()}
    return {"path": result.path.name, "length_m": result.path.length,
            "cycle_time_s": result.toolpath.duration,
            "optimal_cycle_time_s": prof.cycle_time, "reserve": prof.reserve,
            "max_path_speed_m_s": float(prof.s_dot.max()),
            "active": active_segments(prof.s, prof.active),
            "max_limit_share": {k: float(np.max(v)) for k, v in prof.utilisation.items()},
            "verified": result.verified, "drives": result.drives,
            "verification": {"all_ok": head["all_ok"], "checks": head["checks"],
                             "largest_utilisation": head["tightest"],
                             "failing": head["failing"], "max_tracking_error": track},
            "attempts": result.attempts}


def feed_figure(result):
    """Path speed against path position, coloured by the binding constraint."""
    plt = pyplot()
    prof = result.profile
    fig, ax = plt.subplots(figsize=(9.0, 4.5), layout="constrained")
    names = list(dict.fromkeys(prof.active))
    colours = plt.get_cmap("tab10")
    act = np.array(prof.active)
    for i, name in enumerate(names):
        on = act == name
        ax.scatter(prof.s[on], prof.s_dot[on], s=6, color=colours(i % 10), label=name)
    ax.plot(prof.s, prof.s_dot, color="0.6", lw=0.5, zorder=0)
    ax.set_xlabel("path position s [m]")
    ax.set_ylabel("path speed [m/s]")
    ax.set_title(f"{result.path.name}: time-optimal feed, cycle {result.toolpath.duration:.4g} s "
                 f"(reserve {100 * prof.reserve:.3g} %)"
                 + ("" if result.verified else "; closed loop FAILS a check"))
    ax.legend(fontsize=8, markerscale=2, title="binding constraint")
    return fig


def feed_lines(doc: dict[str, Any], out: Path) -> list[str]:
    """What ``og5 feed`` prints."""
    v = doc["verification"]
    t = v["largest_utilisation"]
    share: dict[str, float] = {}
    for seg in doc["active"]:
        share[seg["constraint"]] = share.get(seg["constraint"], 0.0) + seg["to_m"] - seg[
            "from_m"]
    top = ", ".join(f"{k} {100 * x / doc['length_m']:.0f} %" for k, x in
                    sorted(share.items(), key=lambda kv: -kv[1])[:4])
    return [f"feed: {doc['path']}: {doc['length_m']:.4g} m in {doc['cycle_time_s']:.4g} s "
            f"(time-optimal, {100 * doc['reserve']:.3g} % reserve on every limit; top path "
            f"speed {doc['max_path_speed_m_s']:.4g} m/s)",
            f"  binding along the path: {top}",
            f"  closed loop: {'every check passes' if v['all_ok'] else 'a check FAILS'} "
            f"({v['checks']} checks); largest utilisation {t['axis']} {t['check']} "
            f"{t['utilisation_pct']:.1f} % of {t['allowed_pct']:g} %; max tracking error "
            + ", ".join(f"{j} {e:.2e}" for j, e in v["max_tracking_error"].items())
            + " (m | rad)",
            f"wrote {out}/feed.json, {out}/feed.csv, {out}/feed.png"]


#: The manifest of ``og5 feed``'s set in its output folder (beside a study's or a system's).
FEED_MANIFEST = ".og5-manifest-feed.json"


def write_feed(result, out: str | Path) -> list[Path]:
    """Write ``feed.json``, ``feed.csv`` (the study's CSV tool-path columns) and
    ``feed.png`` into ``out`` as one set: staged, then published together with its own
    manifest (:data:`FEED_MANIFEST`; :func:`og5_fmi.outputs.publish`: a kill or an error
    leaves the previous three files, never a mix); returns the paths."""
    out = check_output_folder(out, "output folder")
    doc = feed_document(result)
    with staged(out, "feed", FEED_MANIFEST, "the feed") as stage:
        atomic_write_text(stage / "feed.csv", result.toolpath.csv_text())
        save_figure(feed_figure(result), stage / "feed.png")
        atomic_write_text(stage / "feed.json", json.dumps(doc, indent=2))
        return publish(stage, out, ["feed.csv", "feed.png", "feed.json"], FEED_MANIFEST)
