"""The verdict's probability in words, tables and a tornado figure (``summary["uncertainty"]``).

Formats only: the figures come from :func:`og5_fmi.study.confidence.uncertainty_summary`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from og5_fmi.model.names import JOINTS
from og5_fmi.plotting import pyplot
from og5_fmi.report.document import (
    Block,
    Figure,
    Section,
    Table,
    code,
    inline,
    paragraph,
    section,
    table,
)

if TYPE_CHECKING:
    from og5_fmi.study.result import StudySummary

__all__ = ["axis_confidence", "confidence_headline", "measure_first", "tornado_figure",
           "uncertainty_sections"]

#: Values named per joint in the console's "measure first" line.
_FIRST = 3


def _drawn(u: Mapping[str, Any]) -> bool:
    return bool(u.get("samples")) and "axes" in u


def confidence_headline(u: Mapping[str, Any] | None) -> str:
    """``"FRAGILE (passes in 64.5 +- 3.4 % of 200 draws of 121 uncertain values, 81
    estimates)"``; ``""`` without draws."""
    if not u or not _drawn(u):
        return ""
    return (f"{u['class'].upper()} (passes in {100 * u['probability']:.1f} +- "
            f"{100 * u['probability_error']:.1f} % of {u['samples']} draws of "
            f"{u['values']} uncertain values, {u['estimates']} of them estimates)")


def axis_confidence(u: Mapping[str, Any] | None, joint: str) -> str:
    """``"fragile 73 %"`` for one joint; ``""`` without draws."""
    if not u or not _drawn(u):
        return ""
    a = u["axes"][joint]
    return f"{a['class']} {100 * a['probability']:.0f} %"


def measure_first(u: Mapping[str, Any] | None, n: int = _FIRST) -> list[str]:
    """One line per joint of a set whose class is not robust: the values that move its
    tightest check most ("measure these first")."""
    if not u or not _drawn(u):
        return []
    out = []
    for j in JOINTS:
        a, sens = u["axes"][j], u["sensitivities"].get(j, [])
        if a["class"] == "robust" or not sens:
            continue
        vals = ", ".join(f"{s['value']} ({s['rank_correlation']:+.2f})" for s in sens[:n])
        out.append(f"{j} {a['tightest']}: {vals}")
    return out


def _axis_table(u: Mapping[str, Any]) -> Table:
    rows = []
    for j in JOINTS:
        a = u["axes"][j]
        c = a["checks"][a["tightest"]]
        pct = " / ".join("-" if c[k] is None else f"{c[k]:.1f}" for k in ("p05", "p50", "p95"))
        rows.append([j, a["class"], f"{100 * a['probability']:.1f} +- "
                     f"{100 * a['probability_error']:.1f} %", a["tightest"], f"{pct} %",
                     f"{c['allowed_pct']:g} %"])
    return table(["axis", "class", "pass probability", "tightest check",
                  "p05 / p50 / p95 utilisation", "allowed"], rows)


def _sens_table(u: Mapping[str, Any]) -> Table:
    rows = [[j, s["check"], inline(code(s["value"]), f" ({s['source_class']})"),
             f"{s['band'][0]:.4g} .. {s['band'][1]:.4g}", f"{s['rank_correlation']:+.2f}"]
            for j in JOINTS for s in u["sensitivities"].get(j, [])]
    return table(["axis", "check", "value", "band", "rank correlation"], rows)


def _set_section(title: str, u: Mapping[str, Any], figure: str | None) -> Section:
    blocks: list[Block | None] = [
        _axis_table(u),
        paragraph("What moves each axis' tightest check most (Spearman rank correlation of the "
                  "drawn value with the check's utilisation over allowed; only correlations "
                  f"above the noise level {u['sensitivity_noise']:.2f} of {u['draws']} draws): "
                  "measure these first."),
        _sens_table(u)]
    if u.get("rejected"):
        blocks.append(paragraph(f"{u['rejected']} draws were refused by the data's own checks "
                                f"and left out (first: {u['rejected_reasons'][0]})."))
    if figure:
        blocks.append(Figure(f"{title}: sensitivities", figure))
    return section(3, f"{title}: {confidence_headline(u)}", blocks)


def uncertainty_sections(summary: StudySummary) -> list[Block]:
    """The report's section on the verdict's probability (empty without draws)."""
    u = summary.get("uncertainty") or {}
    if not _drawn(u):
        return []
    figs = summary.figures.tornado
    intro = paragraph(
        f"Every data value with a band (the {u['values']} drawn here, "
        f"{u['estimates']} of them estimates; bands in data/tolerances.toml and the "
        "files' inline ", code("tolerance"), "/", code("range"), f") was drawn {u['samples']} "
        f"times ({u['method']}, seed {u['seed']}, uniform over each band), each draw's closed "
        "loops run on the batch engine and every per-axis check taken as in the "
        "selection (motor, drive, mechanics; bus, emergency stop and envelopes at "
        "nominal only). Robust: passes at nominal and in at least "
        f"{100 * u['robust_probability']:g} % of the draws; fragile: passes at nominal, "
        "in fewer of the draws; fails: fails at nominal. Probabilities +- one Monte "
        "Carlo standard error.")
    blocks: list[Block] = [intro, _set_section("Configured motors", u, figs.configured)]
    if "smallest_suitable" in u:
        blocks.append(_set_section("Smallest suitable set", u["smallest_suitable"],
                                   figs.smallest_suitable))
    return [section(2, "How sure the verdict is", blocks)]


def tornado_figure(u: Mapping[str, Any], title: str = ""):
    """One panel per joint: the rank correlations of its sensitivity list as horizontal
    bars (a Matplotlib figure; None without draws)."""
    if not _drawn(u):
        return None
    plt = pyplot()
    bars = [max(1, len(u["sensitivities"].get(j, []))) for j in JOINTS]
    fig, axes = plt.subplots(len(JOINTS), 1, figsize=(9.0, 1.0 + sum(0.9 + 0.3 * b for b in bars)),
                             squeeze=False, layout="constrained",
                             gridspec_kw={"height_ratios": [0.9 + 0.3 * b for b in bars]})
    for ax, j in zip(axes[:, 0], JOINTS, strict=True):
        sens = u["sensitivities"].get(j, [])[::-1]
        ax.barh([s["value"] for s in sens], [s["rank_correlation"] for s in sens],
                color=["tab:red" if s["rank_correlation"] > 0 else "tab:blue" for s in sens])
        a = u["axes"][j]
        ax.set_title(f"{j}: {a['tightest']} ({a['class']}, {100 * a['probability']:.0f} %)",
                     fontsize=9)
        ax.set_xlim(-1.0, 1.0)
        ax.axvline(0.0, color="k", lw=0.5)
        ax.tick_params(axis="y", labelsize=7)
        if not sens:
            ax.text(0.0, 0.5, "no value above the noise level", ha="center", va="center",
                    transform=ax.get_yaxis_transform(), fontsize=8)
    axes[-1, 0].set_xlabel("rank correlation with utilisation / allowed (red: raises it)")
    fig.suptitle(title or "What moves the tightest check of each axis")
    return fig
