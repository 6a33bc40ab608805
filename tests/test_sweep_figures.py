"""A sweep's figures say what they show: the points that count are called what they are
(sized, or feasible), an objective no placement changes is named as flat instead of drawn
(no one-colour heat map, no Pareto axis spanning rounding, no part in the front), and the
example sweep shows a real trade-off."""

import dataclasses
import json
from itertools import product
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from og5_fmi.report.sweep import pareto_figure, sweep_summary, write_sweep
from og5_fmi.sweep import (
    SweepConfig,
    best_row,
    flat_objectives,
    front_rows,
    pareto_front,
    read_sweep_file,
    run_sweep,
)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sweep.toml"


def _cfg(**kw):
    base = dict(case="traj2-gamma45", n_samples=50, x=(0.0, 0.1, 0.2), y=(0.0, 0.1),
                z=(0.0,), pareto=("energy", "peak_shaking", "max_utilisation"), best="energy")
    return SweepConfig(**{**base, **kw})


def _rows(util_noise=4e-5, sized=None):
    """Six points: energy and shaking trade off, max_utilisation 63.66 % give or take
    ``util_noise`` (the wrist's speed: what the example sweep's placement cannot change)."""
    rng = np.random.default_rng(3)
    energy = [50.0, 45.0, 60.0, 48.0, 70.0, 52.0]
    shaking = [270.0, 275.0, 262.0, 268.0, 261.0, 266.0]
    util = 63.6619 + util_noise * rng.uniform(-1, 1, 6)
    if sized is not None:
        util = np.where(sized, util, 104.0)
    return [{"point": k, "dx": x, "dy": y, "dz": 0.0, "rotation": 0.0, "lead": 0.02,
             "prismatic_motor": "NX430 EAF", "wrist_motor": "FFA 20-80", "gear_ratio": 80.0,
             "feasible": 1, "energy": e, "peak_shaking": s, "max_utilisation": float(u)}
            for k, ((x, y), e, s, u) in enumerate(zip(product((0.0, 0.1, 0.2), (0.0, 0.1)),
                                                      energy, shaking, util, strict=True))]


def _run(rows):
    return SimpleNamespace(rows=rows, n_points=len(rows), n_skipped=0, n_new=len(rows),
                           seconds=0.1, store="s")


def test_a_flat_objective_is_named_not_plotted_and_takes_no_part_in_the_front(tmp_path):
    rows, cfg = _rows(), _cfg()
    flat = flat_objectives(rows, cfg)
    assert list(flat) == ["max_utilisation"] and flat["max_utilisation"] == pytest.approx(
        63.6619, abs=1e-4)
    # the front of the two objectives that vary; the flat one's rounding decides nothing
    two = np.array([[r["energy"], r["peak_shaking"]] for r in rows])
    assert [r["point"] for r in front_rows(rows, cfg)] == [
        r["point"] for r, m in zip(rows, pareto_front(two), strict=True) if m]
    fig = pareto_figure(rows, cfg)
    assert len(fig.axes) == 1 and fig.axes[0].get_xlabel() == "energy [J]"
    assert "max_utilisation [%] flat at 63.66" in fig._suptitle.get_text()
    stale = tmp_path / "heatmap_max_utilisation.png"
    stale.write_bytes(b"an earlier run's map")
    paths = write_sweep(_run(rows), cfg, tmp_path)
    assert "heatmap_max_utilisation" not in paths and not stale.exists()
    assert (tmp_path / "heatmap_energy.png").stat().st_size > 0
    best = json.loads((tmp_path / "best.json").read_text())
    assert set(best["flat_objectives"]) == {"max_utilisation"}
    assert best["eligible"] == "feasible" and best["n_eligible"] == 6
    text, found = sweep_summary(_run(rows), cfg)
    assert found and "flat over the feasible points" in text and "flat at 63.66" in text


def test_an_objective_that_varies_beyond_rounding_is_drawn():
    rows, cfg = _rows(util_noise=0.05), _cfg()  # 63.66 +- 0.05 %: a real difference
    assert flat_objectives(rows, cfg) == {}
    assert len(pareto_figure(rows, cfg).axes) == 3


def test_the_points_that_count_are_called_sized_when_sizing_is_required():
    sized = [True, True, False, True, False, True]
    rows, cfg = _rows(sized=sized), _cfg(pareto_require_sized=True)
    title = pareto_figure(rows, cfg)._suptitle.get_text()
    assert title.startswith("traj2-gamma45: 4 sized of 6 feasible points (6 in all)")
    labels = [t.get_text() for t in pareto_figure(rows, cfg).axes[0].get_legend().get_texts()]
    assert labels == ["sized", "Pareto front"]
    text, _ = sweep_summary(_run(rows), cfg)
    assert "6 feasible, 4 sized" in text
    plain = pareto_figure(_rows(), _cfg())._suptitle.get_text()
    assert "6 feasible of 6 points" in plain and "sized" not in plain


def test_every_objective_flat_is_said_in_the_figure():
    rows = [dict(r, energy=44.5, peak_shaking=270.0) for r in _rows()]
    cfg = _cfg()
    assert set(flat_objectives(rows, cfg)) == {"energy", "peak_shaking", "max_utilisation"}
    fig = pareto_figure(rows, cfg)
    assert "every objective is flat" in fig.axes[0].texts[0].get_text()
    assert len(front_rows(rows, cfg)) == len(rows)  # none better than another


def test_the_example_sweep_shows_a_trade_off(tmp_path):
    """The example's objectives all move with the placement and the lead (a coarser grid
    of the same sweep); max_utilisation, the wrist's speed, would be flat there."""
    cfg, _ = read_sweep_file(EXAMPLE)
    assert "max_utilisation" not in cfg.pareto and cfg.pareto_require_sized
    small = dataclasses.replace(cfg, x=(-0.15, 0.0, 0.15), y=(-0.15, 0.0, 0.15), n_samples=400)
    rows = run_sweep(small, tmp_path / "s.sqlite", workers=0, progress=False).rows
    assert flat_objectives(rows, small) == {}
    el = [r for r in rows if r["feasible"] and r["max_utilisation"] <= 100.0]
    for obj in small.pareto:
        v = np.array([r[obj] for r in el])
        assert v.max() - v.min() > 0.02 * v.max(), obj  # a real spread, not rounding
    widened = dataclasses.replace(small, pareto=(*small.pareto, "max_utilisation"))
    assert set(flat_objectives(rows, widened)) == {"max_utilisation"}


def test_one_point_is_no_evidence_of_a_flat_objective():
    rows = _rows()[:1]
    assert flat_objectives(rows, _cfg()) == {}


def test_a_flat_best_objective_names_no_winner_by_rounding():
    rows, cfg = _rows(), _cfg(best="max_utilisation")
    rows[0]["max_utilisation"] += 1e-4  # the first point the highest, still flat (2e-6)
    noisy = min(rows, key=lambda r: r["max_utilisation"])["point"]
    assert noisy != 0  # the rounding noise would pick another point
    assert best_row(rows, cfg)["point"] == 0  # the first eligible point, not the noise's
    text, found = sweep_summary(_run(rows), cfg)
    assert found and "best by max_utilisation (flat: every feasible point within" in text
