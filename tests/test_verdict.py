"""One verdict over every check, and the simulated drive is the sized drive.

The headline of ``og5 study`` must be the tightest of *every* check of the configured set
(motor, envelope, drive, bus, mechanics, emergency stop), not of the motor checks alone; a
drive too small for its motor moves to the next size, says why, and the closed loop then
runs with that drive (its torque limit is k_t x the drive's peak current).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from og5_fmi.analysis.catalog import equip, load_catalog
from og5_fmi.report.console import study_verdict
from og5_fmi.sizing.amplifier import load_drives
from og5_fmi.sizing.bus import load_bus_parameters
from og5_fmi.study import config_from_dict, run_study

#: Where summary.json keeps the checks of the configured set, and of the rest.
CONFIGURED = (("axes",), ("envelopes", "configured"), ("drives", "configured"),
              ("bus", "cases"), ("mechanics", "axes"), ("emergency_stop", "checks"))
OTHERS = (("selection",), ("envelopes", "smallest_suitable"), ("drives", "smallest_suitable"),
          ("bus", "smallest_suitable"), ("transmission",))


def every_check(node, path=()):
    """Every dict of summary.json that is a check (it has a utilisation and an allowed one)."""
    if isinstance(node, dict):
        if "utilisation_pct" in node and "allowed_pct" in node and "ok" in node:
            yield path, node
            return
        for k, v in node.items():
            yield from every_check(v, (*path, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from every_check(v, (*path, k))


def under(path, prefixes):
    return any(tuple(path[:len(p)]) == p for p in prefixes)


def assert_headline_is_the_tightest(summary):
    checks = list(every_check(summary))
    stray = [p for p, _ in checks if not under(p, CONFIGURED + OTHERS)
             and p[:2] != ("mechanics", "tightest")]
    assert not stray, f"checks outside every known group: {stray}"
    conf = [(p, c) for p, c in checks if under(p, CONFIGURED)]
    assert len(conf) == summary["verdict"]["configured"]["checks"]
    path, worst = max(conf, key=lambda pc: pc[1]["utilisation_pct"] / pc[1]["allowed_pct"])
    head = summary["paper_choice"]["tightest"]
    assert head["check"] == path[-1]
    assert head["utilisation_pct"] == worst["utilisation_pct"]
    assert head["allowed_pct"] == worst["allowed_pct"]
    assert summary["paper_choice"]["all_ok"] == all(c["ok"] for _, c in conf)
    assert {p[0] for p, _ in conf} >= {"axes", "drives", "bus", "mechanics", "emergency_stop"}


CONFIGS = {
    "default": {"study": {"monolithic": False}, "uncertainty": {"samples": 0}},
    "small motors, tight margins": {
        "study": {"monolithic": False, "dwell": 0.2}, "uncertainty": {"samples": 0},
        "motors": {"prismatic": "NX310 EAF", "wrist": "FFA 14-50"},
        "margins": {"default_max_utilisation": 90.0, "reserve": 10.0},
        "case": [{"name": "circle", "paper": "traj2-gamma45"}]},
    "one slow arc": {
        "study": {"monolithic": False, "select": False}, "uncertainty": {"samples": 0},
        "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1, "speed": 0.5}]},
}


@pytest.fixture(scope="module", params=list(CONFIGS))
def study(request, fmus):
    return run_study(config_from_dict(CONFIGS[request.param]), progress=False,
                     fmu=fmus["Og5InverseDynamics"])


def test_the_headline_is_the_tightest_of_every_check(study):
    summary = json.loads(json.dumps(study.summary.document))  # as written to summary.json
    assert_headline_is_the_tightest(summary)
    text = study_verdict(summary, "out")
    t = summary["paper_choice"]["tightest"]
    assert f"tightest: {t['axis']} {t['check']} {t['utilisation_pct']:.1f} %" in text
    v = summary["verdict"]
    assert f"{v['estimates']} of the {v['values']} data values behind it are estimates" in text
    assert 0 < v["estimates"] <= v["values"]


def test_every_check_table_flags_low_reserve(study):
    """Drive, bus and mechanics checks carry the low-reserve flag like the motor checks."""
    summary, reserve = study.summary.document, study.config.reserve
    for path, c in every_check(summary):
        if under(path, CONFIGURED) and path[0] != "transmission":
            assert "low_reserve" in c, path
            assert c["low_reserve"] == (c["ok"] and c["utilisation_pct"]
                                        > c["allowed_pct"] - reserve), path


def tiny_drives(tmp_path):
    """The package's drives and a 1 A one (2 A peak) far too small for an NX430 EAF."""
    from og5_fmi.sizing.amplifier import default_drive_file

    text = default_drive_file().read_text()
    tiny = ('\n[drive."tiny-1A"]\n'
            'continuous_current = { value = 1.0, unit = "A", source = "test" }\n'
            'peak_current = { value = 2.0, unit = "A", source = "test" }\n'
            'max_bus_voltage = { value = 800.0, unit = "V", source = "test" }\n'
            'modulation_limit = { value = 0.95, unit = "1", source = "test" }\n')
    path = tmp_path / "drives.toml"
    path.write_text(text + tiny)
    return path


def test_a_drive_too_small_moves_and_the_loop_runs_with_the_next(tmp_path, fmus):
    drives = tiny_drives(tmp_path)
    cfg = config_from_dict({
        "study": {"monolithic": False, "select": False, "dwell": 0.2},
        "catalog": {"drives": str(drives)},
        "motors": {"prismatic_drive": "tiny-1A"},
        "case": [{"name": "arc", "paper": "traj1-phi45"}]})
    res = run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    s = res.summary
    moves = s["drive_moves"]
    moved = 0
    for j in ("rho_1", "rho_2", "rho_3"):
        d = s["drives"]["configured"][j]
        if d["drive"] == "tiny-1A":  # kept: it fits with the reserve to spare
            assert all(c["utilisation_pct"] <= c["allowed_pct"] - cfg.reserve
                       for c in d["checks"].values()), d
            continue
        moved += 1
        line = next(m for m in moves if m.startswith(f"{j} (NX430 EAF): drive tiny-1A -> "))
        # why: a drive check on the loop's currents, or the loop could not follow with the
        # clipped torque
        assert re.search(r"drive_\w+ [\d.]+ % of tiny-1A \(allowed|cannot follow with tiny-1A",
                         line), line
        assert "\n" not in line
    assert moved >= 1
    assert f"drive moved: {moves[0]}" in study_verdict(s, "out")
    # the study's own loop ran with the final drive: more torque than the tiny drive could
    # give, never more than the final one can
    by_name = {d.name: d for d in load_drives(drives)}
    r = res.cases["arc"].cosim
    peaks = []
    for i, j in enumerate(("rho_1", "rho_2", "rho_3")):
        final = by_name[s["drives"]["configured"][j]["drive"]]
        peaks.append(float(np.abs(r.axis(i, "motor_torque")).max()))
        assert peaks[-1] <= res.motors[i].torque_constant * final.peak_current * (1 + 1e-9)
    assert max(peaks) > res.motors[0].torque_constant * by_name["tiny-1A"].peak_current


def test_the_loop_clamps_at_the_drive_peak_current(tmp_path, machine):
    """An NX430 EAF on the tiny drive: the loop's motor torque reaches k_t x 2 A and never
    exceeds it (the drive's limit, not the motor's 15.5 N.m; above the 0.78 N.m that holds
    rho_3 at rest)."""
    from og5_fmi.analysis.trajectory import paper_case
    from og5_fmi.cosim import run_cosim

    cat = load_catalog()
    tiny = {d.name: d for d in load_drives(tiny_drives(tmp_path))}["tiny-1A"]
    nx, ffa = cat["NX430 EAF"], cat["FFA 20-80"]
    motors = (equip(nx, tiny, load_bus_parameters().dc_min),) * 3 + (ffa, ffa)
    r = run_cosim(paper_case("traj2-gamma45", speed=0.5), machine, motors, catalog=cat,
                  divergence_limit=1.0)
    limit = nx.torque_constant * tiny.peak_current
    for i in range(3):
        peak = float(np.abs(r.axis(i, "motor_torque")).max())
        assert peak <= limit * (1 + 1e-9)
    assert float(np.abs(r.axis(2, "motor_torque")).max()) > 0.99 * limit
