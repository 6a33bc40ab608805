"""The thin ``og5`` CLI: each command prints what its library calls return."""

import json

from og5_fmi.cli import main


def test_table1_text_and_json(capsys):
    assert main(["table1", "--samples", "2001"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("Table I:") and text.count("\n") == 5
    assert main(["table1", "--samples", "2001", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert set(rows) == {"traj1-phi90", "traj1-phi45", "traj2-gamma45"}
    assert main(["table1", "--samples", "2001", "--radius", "0.1"]) == 0
    assert "paper values apply to R = 0.2 m" in capsys.readouterr().out


def test_kinematics_and_dynamics_tables(tmp_path, capsys):
    png = tmp_path / "k.png"
    assert main(["kinematics", "--case", "traj2", "--law", "smooth", "--plot", str(png)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"wrote {png}" and png.stat().st_size > 1000
    assert [ln.split()[0] for ln in lines[2:7]] == ["rho_1", "rho_2", "rho_3", "theta_1",
                                                    "theta_2"]
    assert main(["dynamics", "--case", "traj1-phi45"]) == 0
    text = capsys.readouterr().out
    assert "F_1" in text and "T_2" in text and "energy balance: W = " in text


def test_unknown_case_is_a_one_line_error(capsys):
    assert main(["dynamics", "--case", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("og5: error: unknown --case 'nope'") and err.count("\n") == 1


def _subparsers():
    import argparse

    from og5_fmi.cli import build_parser

    ap = build_parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return ap, sub.choices


def test_every_option_that_takes_signed_numbers_accepts_a_leading_minus():
    """A number option reads ``-2.5`` as its value (argparse does so while no option of the
    command looks like a negative number); a comma list (``DX,DY,DZ``) is in SIGNED_LISTS, so
    ``--offset -0.05,0,0`` is joined before parsing. Checked on every command's options."""
    from og5_fmi.cli import SIGNED_LISTS, signed_values

    ap, commands = _subparsers()
    checked = 0
    for name, p in commands.items():
        assert not p._has_negative_number_optionals, name
        required = [a for a in p._actions if a.required and a.option_strings] + [
            g._group_actions[0] for g in p._mutually_exclusive_groups if g.required]
        for action in p._actions:
            if not action.option_strings or action.nargs == 0:
                continue
            value = None
            if action.type in (float, int) or (action.type is not None and getattr(
                    action.type, "__name__", "") in ("float", "int")):
                value = "-2"
            elif action.metavar and "," in str(action.metavar):
                assert action.option_strings[0] in SIGNED_LISTS, (name, action.metavar)
                value = "-0.5,0,-1"
            if value is None:
                continue
            fill = [x for a in required if a is not action
                    for x in (a.option_strings[0], _valid(a))]
            argv = signed_values([name, *fill, action.option_strings[0], value])
            try:
                got = getattr(ap.parse_args(argv), action.dest)
            except SystemExit:  # a bound check of the option's own type, not the minus
                got = None
                assert action.type not in (float, int), (name, action.option_strings)
            assert got is None or str(got).startswith("-"), (name, action.option_strings, got)
            checked += 1
    assert checked >= 20  # the commands' numeric options: radius, speed, phi, offset, ...


def _valid(action) -> str:
    """A value the required option ``action`` accepts."""
    if action.choices:
        return str(next(iter(action.choices)))
    return "traj1-phi90" if action.dest == "case" else "x.toml"


def test_og5_system_refuses_a_case_without_a_trajectory_before_any_work(tmp_path, capsys,
                                                                        monkeypatch):
    """A CSV tool path (or an NC program, a rapid move) has no trajectory FMU: said in one
    line before the study runs, for --case and for a study with no playable case."""
    def no_work(*a, **k):
        raise AssertionError("the study ran before the case was checked")

    monkeypatch.setattr("og5_fmi.study.run_study", no_work)
    path = tmp_path / "p.csv"
    path.write_text("t,p_x,p_y,p_z,v_x,v_y,v_z\n" + "".join(
        f"{k * 0.1},0.01,0,{0.001 * k},0,0,-1\n" for k in range(5)))
    cfg = tmp_path / "s.toml"
    cfg.write_text(f'[[case]]\nname = "cam"\ncsv = "{path}"\n'
                   '[[case]]\nname = "arc"\npaper = "traj1-phi45"\n')
    rc = main(["system", "--config", str(cfg), "--case", "cam", "--out", str(tmp_path / "o"),
               "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "case 'cam' is a tool path" in err, err
    cfg.write_text(f'[[case]]\nname = "cam"\ncsv = "{path}"\n')
    rc = main(["system", "--config", str(cfg), "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "no case of the study has a trajectory" in err, err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())
