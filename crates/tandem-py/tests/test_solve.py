"""Solving: the published values on Tiger from a .pomdp file and from arrays, the command
line's value on paper to 1e-9, every solver by name with its settings (and the refusals of
settings that do not apply), reports, and Ctrl-C keeping the best policy so far."""

import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import tandem
from conftest import DATA, run_cli
from test_models import NAMES, O, R, START, T

SOLVERS = [
    "qmdp", "mmdp", "belief-mdp", "fib", "blind", "pbvi", "perseus", "sarsop", "exact",
    "pomcp", "belief-tree", "value-iteration",
]


@pytest.fixture
def tiger_arrays():
    return tandem.Model.from_arrays(T, O, R, 0.95, START, **NAMES)


@pytest.mark.parametrize("source", ["file", "arrays", "pomdpx"])
def test_tiger_has_its_published_qmdp_and_fib_values(source, tiger, tiger_arrays):
    model = {"file": tiger, "arrays": tiger_arrays, "pomdpx": tandem.load(str(DATA / "tiger.pomdpx"))}[source]
    qmdp = tandem.solve(model, "qmdp", epsilon=1e-10)
    fib = tandem.solve(model, "fib", epsilon=1e-10)
    # ../shared/pomdp/README.md: QMDP 189.0000, FIB 87.1795.
    assert qmdp.report.value_b0 == pytest.approx(189.0, abs=1e-6)
    assert fib.report.value_b0 == pytest.approx(87.1795, abs=5e-5)
    b0 = model.initial_belief()
    assert qmdp.value(b0) == qmdp.report.value_b0
    assert qmdp.action(b0) == 0  # listen
    assert (qmdp.report.termination, qmdp.report.target_kind) == ("converged", "residual")


def test_sarsop_closes_tigers_gap_around_the_optimum(tiger):
    p = tandem.solve(tiger, "sarsop", target_gap=1e-3)
    r = p.report
    assert r.termination == "converged" and r.target_kind == "gap"
    # SARSOP's own bounds on tiger.95: [19.3711, 19.3721].
    assert r.lower_b0 <= 19.3721 and r.upper_b0 >= 19.3711
    assert r.gap_b0 == pytest.approx(r.upper_b0 - r.lower_b0) and r.gap_b0 <= 1e-3
    relative = tandem.solve(tiger, "sarsop", target_gap="1%")
    assert relative.report.target_kind == "relative-gap" and relative.report.target == 0.01


def test_paper_qmdp_equals_the_command_line_to_1e_9(cli, cli_solve, paper):
    _, expected = cli_solve("paper", "qmdp")
    got = tandem.solve(paper, "qmdp")
    assert abs(got.report.value_b0 - expected["value_b0"]) <= 1e-9
    assert got.report.iterations == expected["iterations"]
    mine = got.report.to_dict()
    # The same keys as the command line's report, but for what only a written file has.
    assert set(mine) == set(expected) - {"model", "output", "policy_bytes"}
    for key in ["solver", "termination", "iterations", "residual", "residual_target",
                "target_kind", "value_b0", "lower_b0", "upper_b0", "gap_b0", "grid_vertices"]:
        assert mine[key] == expected[key], key


def test_a_policy_solved_in_python_simulates_in_the_command_line(tmp_path, cli, paper):
    policy = tandem.solve(paper, "qmdp")
    path = tmp_path / "paper.policy"
    policy.save(path)
    expected = run_cli(cli, "simulate", "paper", "--policy", str(path), "--human", "random",
                       "--episodes", "200", "--seed", "9")
    expected.pop("policy")
    assert tandem.simulate(paper, policy, human="random", episodes=200, seed=9).to_dict() == expected
    back = tandem.Policy.load(path, paper)
    assert back.report is None and back.solver == "qmdp"
    assert back.value(paper.initial_belief()) == policy.report.value_b0


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_runs_by_name(solver, tiger, paper):
    model = paper if solver == "mmdp" else tiger
    settings = {"pomcp": dict(simulations=200), "belief-tree": dict(simulations=200), "pbvi": dict(points=50),
                "perseus": dict(points=200), "belief-mdp": dict(resolution=4)}.get(solver, {})
    p = tandem.solve(model, solver, **settings)
    r = p.report
    assert r.solver == solver and p.solver == solver
    assert r.termination in ("converged", "online")
    b0 = model.initial_belief()
    assert 0 <= p.action(b0) < model.num_actions
    if solver not in ("mmdp", "pomcp", "belief-tree", "belief-mdp", "value-iteration"):
        actions, values = p.alpha_vectors()
        assert len(actions) == values.shape[0] and values.shape[1] == len(b0)
    back = pickle.loads(pickle.dumps(p))
    assert back.action(b0) == p.action(b0) or solver == "pomcp"


def test_the_bounded_solvers_bracket_the_optimum(tiger):
    optimum = 19.37
    fib = tandem.solve(tiger, "fib").report
    blind = tandem.solve(tiger, "blind").report
    exact = tandem.solve(tiger, "exact").report
    assert blind.lower_b0 <= optimum <= fib.upper_b0
    assert blind.value_b0 == pytest.approx(-20.0, abs=1e-4)
    # SARSOP's bounds on tiger.95 are [19.3711, 19.3721]; exact's lie around them.
    assert exact.lower_b0 <= 19.3721 and exact.upper_b0 >= 19.3711
    assert exact.value_b0 == pytest.approx(19.3716, abs=1e-3)


@pytest.mark.parametrize(
    "solver, settings, message",
    [
        ("qmdp", dict(resolution=3), "resolution= applies to belief-mdp only, not to qmdp"),
        ("qmdp", dict(target_gap=0.1), "target_gap= applies to sarsop only, not to qmdp"),
        ("sarsop", dict(epsilon=1e-3), "sarsop converges on its bound gap: give target_gap="),
        ("sarsop", dict(sweep="jacobi"), "sweep= applies to qmdp, mmdp, belief-mdp, fib, blind and value-iteration only, not to sarsop"),
        ("fib", dict(simulations=10), "simulations= applies to pomcp and belief-tree only, not to fib"),
        ("qmdp", dict(seed=1), "seed= applies to pbvi, perseus, pomcp and belief-tree only"),
        ("pbvi", dict(points=0), "points= must be at least 1"),
        ("qmdp", dict(sweep="zigzag"), "sweep=zigzag: unknown sweep order (use gauss-seidel or jacobi)"),
        ("sarsop", dict(target_gap="ten"), "target_gap=ten: not a gap"),
        ("qmdp", dict(epsilon=-1.0), "epsilon=-1: the residual target must be"),
        ("qmdp", dict(time_limit=0.0), "time_limit=0: the time limit must be a positive"),
        ("qmdpp", {}, "unknown solver `qmdpp` (did you mean `qmdp`?); the solvers are qmdp, mmdp"),
        ("mmdp", {}, "mmdp needs a scenario"),
    ],
)
def test_bad_settings_are_refused_with_a_message(solver, settings, message, tiger):
    with pytest.raises(tandem.Error, match=None) as e:
        tandem.solve(tiger, solver, **settings)
    assert message in str(e.value)


def test_an_undiscounted_model_is_refused(shared):
    concert = tandem.load(str(shared / "concert.POMDP"))
    with pytest.raises(tandem.Error, match="discount"):
        tandem.solve(concert, "qmdp")


def test_limits_are_terminations_not_errors(shared):
    hallway = tandem.load(str(shared / "Hallway.pomdp"))
    r = tandem.solve(hallway, "sarsop", target_gap=0.0, time_limit=0.5).report
    assert r.termination == "time-limit" and r.iterations > 0
    r = tandem.solve(hallway, "qmdp", max_iterations=3).report
    assert (r.termination, r.iterations) == ("iteration-limit", 3)


def test_ctrl_c_stops_a_long_solve_and_keeps_the_best_policy(shared):
    model = tandem.load(str(shared / "RockSample_5_5.pomdp"))
    threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()
    # RockSample[5,5] closes to a gap of 0 only after seconds: the reason says who stopped it
    # (how fast it stops is the interrupt bench's: timing belongs in benchmarks).
    with pytest.raises(KeyboardInterrupt) as e:
        tandem.solve(model, "sarsop", target_gap=0.0)
    assert isinstance(e.value, tandem.Interrupted)
    best = e.value.partial
    assert isinstance(best, tandem.Policy)
    r = best.report
    assert r.termination == "interrupted" and r.iterations > 0
    assert r.lower_b0 <= r.upper_b0
    b0 = model.initial_belief()
    assert best.value(b0) == pytest.approx(r.value_b0)
    assert 0 <= best.action(b0) < model.num_actions


def test_the_gil_is_released_while_solving(shared):
    # A Python thread that needs the GIL counts to 20 and then interrupts the solve: were
    # the GIL held while solving, it could not count until the solve had converged, and the
    # solve would end "converged"; it ends "interrupted".
    model = tandem.load(str(shared / "RockSample_5_5.pomdp"))
    ticks = []

    def tick():
        while len(ticks) < 20:
            ticks.append(len(ticks))
            time.sleep(0.005)
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=tick)
    t.start()
    try:
        with pytest.raises(tandem.Interrupted) as e:
            tandem.solve(model, "sarsop", target_gap=0.0)
    finally:
        t.join()
    assert e.value.partial.report.termination == "interrupted"


def test_the_catalog_lists_every_solver_with_the_keywords_it_takes(tiger):
    catalog = {name: (what, settings) for name, what, settings in tandem.solvers()}
    assert list(catalog) == [
        "qmdp", "mmdp", "belief-mdp", "fib", "blind", "pbvi", "perseus", "sarsop", "exact",
        "pomcp", "belief-tree", "value-iteration",
    ]
    assert catalog["sarsop"][1] == ["target_gap", "upper"]
    # The planner's old name is an alias: it plans the same and reports its one name.
    old, new = (tandem.solve(tiger, name, simulations=50) for name in ("online", "belief-tree"))
    assert old.solver == new.solver == "belief-tree"
    assert old.report.value_b0 == new.report.value_b0
    assert catalog["pomcp"][1] == [
        "epsilon", "seed", "simulations", "particles", "depth", "rollout_depth", "rollout",
        "exploration",
    ]
    # A listed keyword is accepted, one not listed refused.
    tandem.solve(tiger, "pbvi", points=20, seed=3, max_iterations=2)
    with pytest.raises(tandem.Error):
        tandem.solve(tiger, "qmdp", points=20)
