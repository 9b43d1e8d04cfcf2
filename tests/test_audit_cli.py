"""Command line and problem files on bad input: one JSON object with --json, typed errors naming
the file, the table and the key, bad input refused before any work, exit codes."""

import json
import math
import textwrap

import numpy as np
import pytest

import nisynth as ni
from nisynth.cli import EXIT_BAD_INPUT, EXIT_NO_DESIGN, main
from nisynth.errors import ArgumentError, NisynthError, ProblemError
from nisynth.problem import load_problem
from nisynth.stages import PROBLEMS_DIR

C_REF = ([1, 1, 1], [2, 7, 17, 17, 5])
HEAD = """\
[controller]
num = [1, 1, 1]
den = [2, 7, 17, 17, 5]
"""
RING = """\
[network]
agents = 4
shape = "ring"
pinning = { "0" = 1.0 }
"""
SIM = """\
[formation]
shape = "square"
scale = 0.3
[agents]
model = "integrator"
initial = "random"
"""


def _write(tmp_path, text, name="p.toml"):
    f = tmp_path / name
    f.write_text(textwrap.dedent(text))
    return f


def run(args, capsys):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def run_json(args, capsys):
    """Run with --json: stdout must be exactly one JSON object."""
    code, out, err = run([*args, "--json"], capsys)
    data = json.loads(out)
    assert isinstance(data, dict), out
    return code, data, err


def error_line(err):
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("nisynth:")]
    assert len(lines) == 1, err
    return lines[0]


# ------------------------------------------------------------------ --json on every outcome
@pytest.mark.parametrize(
    "args, code",
    [
        (["kstar", "missing.toml"], 2),
        (["kstar", PROBLEMS_DIR / "reference_controller.toml"], 2),  # no [network]
        (["certify", "--num", "1", "0", "0", "--den", "1", "1"], 2),  # improper
        (["certify"], 2),
        (["certify", "--num", "1", "--den", "1", "1", "--property", "spr"], 2),  # usage error
        (["kstar"], 2),  # missing argument
        (["frobnicate"], 2),
        (["campaign", PROBLEMS_DIR / "paper_experiment1.toml"], 2),  # no [campaign]
        (["synthesize", PROBLEMS_DIR / "paper_experiment1.toml"], 2),  # no [requirements]
        (["simulate", PROBLEMS_DIR / "reference_controller.toml"], 2),
    ],
)
def test_json_errors_are_one_object_on_stdout(args, code, capsys):
    got, data, _ = run_json(args, capsys)
    assert got == code
    e = data["error"]
    assert e["exit"] == code and e["type"] and e["message"]
    assert "\n" not in e["message"]


def test_json_internal_error_is_one_object(monkeypatch, capsys):
    from nisynth import stages

    def boom(prob):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(stages, "kstar_stage", boom)
    code, data, _ = run_json(["kstar", PROBLEMS_DIR / "paper_experiment1.toml"], capsys)
    assert code == 1 and data["error"]["exit"] == 1 and data["error"]["type"] == "RuntimeError"
    assert "simulated bug" in data["error"]["message"]


_FILES = sorted(p.name for p in PROBLEMS_DIR.glob("*.toml"))
_HEAVY = {"simulate", "analyse", "run"}


def _cases():
    for name in _FILES:
        for cmd in ("certify", "kstar", "prove", "analyse", "simulate", "run", "synthesize", "campaign"):
            big_synth = cmd == "synthesize" and name.startswith("synth_")
            big_campaign = cmd == "campaign" and name.startswith("campaign_")
            if big_synth or big_campaign:
                continue  # covered on error paths and by test_synthesize_without_design_exits_3
            slow = cmd in _HEAVY | {"prove"} and name != "reference_controller.toml"
            yield pytest.param(cmd, name, marks=[pytest.mark.slow] if slow else [], id=f"{cmd}-{name}")


@pytest.mark.parametrize("cmd, name", list(_cases()))
def test_json_round_trip_for_shipped_problems(cmd, name, tmp_path, capsys, request):
    import matplotlib
    import matplotlib.pyplot

    matplotlib.use("Agg", force=True)
    if cmd == "run" and name.startswith("synth_"):
        # the report of a synthesis problem, with the session's design of that very problem (the
        # synthesis itself is checked by test_synthesis; this test is about the run's JSON)
        request.getfixturevalue("share_synthesis")
    args = [cmd, PROBLEMS_DIR / name]
    if cmd in ("run", "simulate"):
        args += ["--out", tmp_path / "out"]
    code, data, _ = run_json(args, capsys)
    matplotlib.pyplot.close("all")
    prob = load_problem(PROBLEMS_DIR / name)
    raw = prob.raw
    applies = {
        "certify": True,
        "run": True,
        "prove": prob.controller is not None and prob.controller.is_siso,
        "kstar": "network" in raw and prob.controller is not None,
        "analyse": ("network" in raw or "plant" in raw) and prob.controller is not None,
        "simulate": "simulation" in raw,
        "synthesize": "requirements" in raw,
        "campaign": "campaign" in raw,
    }[cmd]
    if applies:
        assert code == 0 and "error" not in data, data
    else:  # the command does not apply to this file: a bad-input error, still one JSON object
        assert set(data) == {"error"} and data["error"]["exit"] == code == EXIT_BAD_INPUT


# ------------------------------------------------------------------ right table and key
@pytest.mark.parametrize("den", ["[1, inf]", "[]", "[0, 0]", '["a"]', "[1, nan]", "[true, 1]"])
def test_denominator_errors_name_den(tmp_path, den):
    f = _write(tmp_path, f"[controller]\nnum = [1]\nden = {den}\n")
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert f"{f} [controller] den:" in str(info.value), str(info.value)


@pytest.mark.parametrize("pin", ['{ "0" = -1.0 }', '{ "9" = 1.0 }', '{ "0" = 1.0, "4" = 1.0 }'])
def test_pinning_errors_name_pinning(tmp_path, pin):
    f = _write(tmp_path, f'{HEAD}[network]\nagents = 4\nshape = "ring"\npinning = {pin}\n')
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert f"{f} [network] pinning:" in str(info.value), str(info.value)


@pytest.mark.parametrize(
    "net, key",
    [
        ('agents = 4\nedges = [[0, 1], [2, 3]]\npinning = { "0" = 1.0 }\n', "edges"),  # component unpinned
        ('agents = 3\nshape = "path"\npinning = { "0" = 0.0 }\n', "pinning"),  # nobody pinned
    ],
)
@pytest.mark.parametrize("cmd", ["kstar", "analyse", "prove"])
def test_assumption1_errors_name_file_table_key(tmp_path, capsys, net, key, cmd):
    f = _write(tmp_path, f"{HEAD}[network]\n{net}")
    code, out, err = run([cmd, f], capsys)
    line = error_line(err)
    assert code == EXIT_BAD_INPUT and out == ""
    assert f"{f} [network] {key}:" in line and "Assumption 1" in line, line


def test_non_square_controller_names_file_table_key(tmp_path, capsys):
    f = _write(tmp_path, "[controller]\nA = [[-1.0]]\nB = [[1.0, 1.0]]\nC = [[1.0]]\nD = [[0.0, 0.0]]\n")
    code, _, err = run(["certify", f], capsys)
    line = error_line(err)
    assert code == EXIT_BAD_INPUT and f"{f} [controller] D:" in line and "square" in line, line


# ------------------------------------------------------------------ bad input, not internal error
def test_non_utf8_file_is_bad_input(tmp_path, capsys):
    f = tmp_path / "latin1.toml"
    f.write_bytes(HEAD.encode() + '[problem]\nname = "caf\u00e9"\n'.encode("latin-1"))
    code, _, err = run(["certify", f], capsys)
    line = error_line(err)
    assert code == EXIT_BAD_INPUT and "UTF-8" in line and str(f) in line and "internal" not in line, line


@pytest.mark.parametrize("cmd", ["simulate", "run", "synthesize"])
def test_occupied_out_path_refused_before_any_work(tmp_path, capsys, monkeypatch, cmd):
    from nisynth import problem, stages

    def no_work(*a, **k):
        raise AssertionError("work started before the output path was checked")

    monkeypatch.setattr(problem, "load_problem", no_work)
    monkeypatch.setattr(stages, "simulate_stage", no_work)
    occupied = tmp_path / "taken"
    occupied.write_text("a file, not a directory")
    for out in (occupied, occupied / "sub"):
        code, _, err = run([cmd, PROBLEMS_DIR / "paper_experiment2.toml", "--out", out], capsys)
        line = error_line(err)
        assert code == EXIT_BAD_INPUT and "--out" in line and "internal" not in line, line


def test_simulate_stage_creates_out_before_simulating(tmp_path, monkeypatch):
    from nisynth import sim, stages

    prob = load_problem(PROBLEMS_DIR / "paper_experiment2.toml")
    monkeypatch.setattr(sim, "simulate", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    occupied = tmp_path / "taken"
    occupied.write_text("x")
    with pytest.raises(OSError):
        stages.simulate_stage(prob, out=occupied)


# ------------------------------------------------------------------ --debug after the command
def test_debug_accepted_after_subcommand(capsys):
    with pytest.raises(ProblemError):
        main(["kstar", "missing.toml", "--debug"])
    with pytest.raises(ProblemError):
        main(["--debug", "kstar", "missing.toml"])
    assert main(["kstar", "missing.toml"]) == EXIT_BAD_INPUT
    capsys.readouterr()


# ------------------------------------------------------------------ silently accepted before
def test_events_after_t_final_refused(tmp_path):
    f = _write(
        tmp_path,
        f"{HEAD}{RING}{SIM}[[events]]\ntime = 70.0\nagent = 1\n[simulation]\nt_final = 60.0\nk = 1.0\n",
    )
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    msg = str(info.value)
    assert "[events[0]] time" in msg and "t_final" in msg, msg
    f = _write(
        tmp_path,
        f"{HEAD}{RING}{SIM}[[events]]\ntime = 50.0\nagent = 1\nreconfigure_after = 15.0\n"
        "[simulation]\nt_final = 60.0\nk = 1.0\n",
    )
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert "[events[0]] reconfigure_after" in str(info.value), str(info.value)


def test_same_agent_lost_twice_refused(tmp_path):
    f = _write(
        tmp_path,
        f"{HEAD}{RING}{SIM}[[events]]\ntime = 5.0\nagent = 1\n[[events]]\ntime = 9.0\n"
        "agent = 1\n[simulation]\nt_final = 20.0\nk = 1.0\n",
    )
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert "[events[1]] agent" in str(info.value) and "twice" in str(info.value)
    from nisynth.sim import Scenario
    from nisynth.sim.scenario import Event

    with pytest.raises(ArgumentError, match="twice"):
        Scenario(
            C_REF,
            ni.Network.ring(4, {0: 1.0}),
            k=1.0,
            t_final=20.0,
            events=(Event(5.0, "loss", agent=1), Event(9.0, "loss", agent=1, fault="communication")),
        )


@pytest.mark.parametrize(
    "edges", ["[[0, 1], [1, 2], [0, 1]]", "[[0, 1], [1, 2], [1, 0]]", "[[0, 1, 2.0], [1, 2], [1, 0, 2.0]]"]
)
def test_duplicate_edges_refused_with_the_pair(tmp_path, edges):
    f = _write(tmp_path, f'{HEAD}[network]\nagents = 3\nedges = {edges}\npinning = {{ "0" = 1.0 }}\n')
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    msg = str(info.value)
    assert "[network] edges" in msg and "(0, 1)" in msg, msg


def test_margins_velocity_length_must_match_dimension():
    net = ni.Network.ring(6, {0: 1.0, 3: 1.0})
    with pytest.raises(ArgumentError, match="3 components"):
        ni.margins(C_REF, net, 1.0, v=[1, 2, 3])
    assert ni.margins(C_REF, net, 1.0, v=[1, 2, 3], dim=3).ramp_lag.shape == (6, 3)
    assert ni.margins(C_REF, net, 1.0, v=[0.01, 0.0]).ramp_lag.shape == (6, 2)


def test_margins_and_dic_refuse_unstable_gain_without_opt_in():
    net = ni.Network.ring(6, {0: 1.0, 3: 1.0})
    ks = ni.kstar(C_REF, net).value
    for k in (ks * 1.01, ks * 3):
        with pytest.raises(ArgumentError, match="allow_unstable"):
            ni.margins(C_REF, net, k)
        with pytest.raises(ArgumentError, match="allow_unstable"):
            ni.check_dic(C_REF, net, k)
    m = ni.margins(C_REF, net, 1.5 * ks, allow_unstable=True)
    assert m.allow_unstable and not m.closed_loop_stable and "NOT stable" in m.warnings[0]
    assert m.to_dict()["allow_unstable"] is True
    d = ni.check_dic(C_REF, net, 1.5 * ks, allow_unstable=True)
    assert d.allow_unstable and not d.stable and "NOT stable" in d.warnings[0]
    ok = ni.margins(C_REF, net, 0.5 * ks)
    assert not ok.allow_unstable and ok.closed_loop_stable


def test_analyse_refuses_operating_gain_above_kstar(tmp_path, capsys):
    f = _write(tmp_path, f"{HEAD}{RING}[analysis]\nk = 100.0\n")
    code, _, err = run(["analyse", f], capsys)
    line = error_line(err)
    assert code == EXIT_BAD_INPUT and "[analysis] k:" in line and "allow_unstable" in line, line


def test_synthesize_without_design_exits_3(tmp_path, capsys):
    text = (PROBLEMS_DIR / "synth_max_kstar.toml").read_text()
    text = text.split("[formation]")[0].replace("relative_degree = 2", "relative_degree = 3")
    f = _write(tmp_path, text)
    code, data, _ = run_json(["synthesize", f], capsys)
    assert code == EXIT_NO_DESIGN == 3 and data["status"] == "infeasible"
    code, out, err = run(["synthesize", f], capsys)
    assert code == 3 and "infeasible" in error_line(err)


def test_load_problem_rejects_non_path_with_typed_error():
    for bad in (123, None, 1.5, ["a.toml"]):
        with pytest.raises(ArgumentError, match="problem path"):
            load_problem(bad)


def test_analyse_single_agent_skips_agent_loss_with_reason(tmp_path, capsys):
    import matplotlib

    matplotlib.use("Agg", force=True)
    f = _write(tmp_path, f'{HEAD}[network]\nagents = 1\nedges = []\npinning = {{ "0" = 1.0 }}\n')
    code, data, _ = run_json(["analyse", f], capsys)
    assert code == 0, data
    assert data["agent_loss"] == [] and "one agent" in data["agent_loss_skipped"]
    with pytest.raises(ArgumentError, match="single agent"):
        ni.check_dic(C_REF, [[1.0]], [0.0])


# ------------------------------------------------------------------ huge inputs
def test_stages_without_simulation_do_not_build_the_scenario(monkeypatch, capsys):
    import nisynth.sim.scenario_tables as tables

    def forbidden(*a, **k):
        raise AssertionError("simulator state built by a stage that does not simulate")

    monkeypatch.setattr(tables, "random_layout", forbidden)
    monkeypatch.setattr(tables, "_default_k", forbidden)
    prob = load_problem(PROBLEMS_DIR / "paper_experiment2.toml")
    assert "simulate" in prob.stages
    code, data, _ = run_json(["kstar", PROBLEMS_DIR / "paper_experiment2.toml"], capsys)
    assert code == 0 and math.isfinite(data["kstar"]["value"])
    from nisynth.stages import operating_gain

    ks = ni.kstar(prob.controller, prob.network)
    assert operating_gain(prob, ks) == (pytest.approx(0.5 * ks.value), "the simulation gain")


def test_problem_scenario_is_built_on_first_access():
    import pickle

    prob = load_problem(PROBLEMS_DIR / "paper_experiment2.toml")
    assert pickle.loads(pickle.dumps(prob)).scenario.M == 4  # problems still travel to workers
    scn = prob.scenario
    assert scn is prob.scenario and scn.M == 4
    assert np.allclose(np.atleast_1d(scn.k), 0.5 * ni.kstar(prob.controller, prob.network).value)


def test_huge_network_refused_with_memory_estimate(tmp_path, capsys, monkeypatch):
    # the limit is settable: environment and command line, before or after the command
    small = PROBLEMS_DIR / "paper_experiment1.toml"
    monkeypatch.setenv("NISYNTH_MEMORY_LIMIT", "1M")
    with pytest.raises(ProblemError, match="limit"):
        load_problem(small)
    monkeypatch.delenv("NISYNTH_MEMORY_LIMIT")
    assert load_problem(small).network.M == 6
    code, _, err = run(["kstar", small, "--memory-limit", "1M"], capsys)
    assert code == EXIT_BAD_INPUT and "memory" in error_line(err)
    code, _, err = run(["--memory-limit", "oops", "kstar", small], capsys)
    assert code == EXIT_BAD_INPUT and "oops" in error_line(err)
    # 10^7 agents: refused up front with the estimate, under the default limit
    f = _write(
        tmp_path, f'{HEAD}[network]\nagents = 10000000\nshape = "ring"\npinning = {{ "0" = 1.0 }}\n{SIM}'
    )
    code, data, _ = run_json(["kstar", f], capsys)
    msg = data["error"]["message"]
    assert code == EXIT_BAD_INPUT and "[network] agents" in msg and "GB" in msg and "limit" in msg, msg


def test_memory_limit_parsing():
    from nisynth.problem import MEMORY_LIMIT, memory_limit

    assert memory_limit("2G") == 2 * 1024**3 == MEMORY_LIMIT
    assert memory_limit("500MB") == 500 * 1024**2
    assert memory_limit(1e9) == 1e9
    for bad in ("-1G", "lots", 0, True):
        with pytest.raises(NisynthError):
            memory_limit(bad)


# ------------------------------------------------------------------ help
@pytest.mark.parametrize(
    "cmd, table",
    [
        ("kstar", "[network]"),
        ("analyse", "[analysis]"),
        ("simulate", "[simulation]"),
        ("synthesize", "[requirements]"),
        ("certify", "[controller]"),
        ("campaign", "[campaign]"),
        ("prove", "[network]"),
        ("run", "--out"),
    ],
)
def test_subcommand_help_describes_command_tables_json_and_exit_codes(cmd, table, capsys):
    with pytest.raises(SystemExit) as info:
        main([cmd, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert table in out and "--json" in out and "exit status" in out and "3" in out, out
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "exit status" in capsys.readouterr().out


# ------------------------------------------------------------------ more of the same classes
def test_shape_weight_errors_name_weight(tmp_path):
    for w in ("-1.0", "inf"):
        f = _write(
            tmp_path,
            f'{HEAD}[network]\nagents = 4\nshape = "ring"\nweight = {w}\npinning = {{ "0" = 1.0 }}\n',
        )
        with pytest.raises(ProblemError) as info:
            load_problem(f)
        assert f"{f} [network] weight:" in str(info.value), str(info.value)


def test_directory_and_bad_worker_count_are_bad_input(tmp_path, capsys):
    code, data, _ = run_json(["kstar", tmp_path], capsys)
    assert code == EXIT_BAD_INPUT and "directory" in data["error"]["message"]
    code, data, _ = run_json(["campaign", PROBLEMS_DIR / "campaign_reference.toml", "--workers", "0"], capsys)
    assert code == EXIT_BAD_INPUT and "--workers" in data["error"]["message"]


@pytest.mark.parametrize(
    "mats, key",
    [
        ("A = [[-1.0]]\nB = [[1.0], [2.0]]\nC = [[1.0]]\nD = [[0.0]]", "B"),
        ("A = [[-1.0]]\nB = [[1.0]]\nC = [[1.0, 2.0]]\nD = [[0.0]]", "C"),
        ("A = [[-1.0]]\nB = [[1.0]]\nC = [[1.0]]\nD = [[0.0, 1.0]]", "D"),
        ("A = [[-1.0]]\nB = [[1.0]]\nC = [[1.0]]\nD = [[nan]]", "D"),
    ],
)
def test_state_space_errors_name_the_matrix(tmp_path, mats, key):
    f = _write(tmp_path, f"[controller]\n{mats}\n")
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert f"{f} [controller] {key}:" in str(info.value), str(info.value)


def test_simulation_step_longer_than_horizon_names_dt(tmp_path):
    f = _write(tmp_path, f"{HEAD}{RING}{SIM}[simulation]\nt_final = 1.0\ndt = 2.0\nk = 1.0\n")
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert f"{f} [simulation] dt:" in str(info.value), str(info.value)
