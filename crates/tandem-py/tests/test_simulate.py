"""Simulation: the same numbers as `tandem simulate --json` for the same seed, on any number
of threads and across processes; Ctrl-C keeps the finished episodes."""

import multiprocessing
import os
import pickle
import signal
import threading

import pytest

import tandem
from conftest import run_cli


def test_simulate_gives_the_command_lines_numbers_on_a_scenario(cli, cli_solve, paper):
    path, _ = cli_solve("paper", "qmdp")
    policy = tandem.Policy.load(path, paper)
    for human, seed in [("closest-first", 7), ("random", 3), ("fickle:0.2", 11)]:
        expected = run_cli(
            cli, "simulate", "paper", "--policy", str(path), "--human", human,
            "--episodes", "300", "--seed", str(seed),
        )
        got = tandem.simulate(paper, policy, human=human, episodes=300, seed=seed)
        expected.pop("policy")
        assert got.to_dict() == expected
        assert got.metrics["discounted_return"].mean == expected["metrics"]["discounted_return"]["mean"]


def test_simulate_gives_the_command_lines_numbers_on_a_pomdp_file(cli, cli_solve, tiger, tiger_path):
    path, _ = cli_solve(str(tiger_path), "qmdp")
    policy = tandem.Policy.load(path, tiger)
    expected = run_cli(
        cli, "simulate", str(tiger_path), "--policy", str(path), "--episodes", "500",
        "--seed", "5", "--threads", "1",
    )
    expected.pop("policy")
    got = tandem.simulate(tiger, policy, episodes=500, seed=5, threads=2)
    assert got.to_dict() == expected
    assert got.human == "none" and got.horizon == expected["horizon"]
    assert len(got.per_episode["discounted_return"]) == 500


def test_bad_arguments_have_the_command_lines_messages(cli_solve, tiger, paper, tiger_path):
    path, _ = cli_solve("paper", "qmdp")
    policy = tandem.Policy.load(path, paper)
    with pytest.raises(tandem.Error, match="human= is required for a scenario"):
        tandem.simulate(paper, policy)
    with pytest.raises(tandem.Error, match=r"unknown human `closest-frist` \(did you mean `closest-first`\?\)"):
        tandem.simulate(paper, policy, human="closest-frist")
    with pytest.raises(tandem.Error, match="episodes must be at least 1"):
        tandem.simulate(paper, policy, human="random", episodes=0)
    with pytest.raises(tandem.Error, match="the policy acts on paper, not on"):
        tandem.simulate(tiger, policy)
    tiger_policy = tandem.Policy.load(cli_solve(str(tiger_path), "qmdp")[0], tiger)
    with pytest.raises(tandem.Error, match="human= applies to scenarios only"):
        tandem.simulate(tiger, tiger_policy, human="random")


def simulate_with_seed(args):
    """A pool worker: the model and policy arrive pickled, in a fresh interpreter."""
    model, policy, seed = args
    return tandem.simulate(model, policy, human="random", episodes=100, seed=seed)


def test_a_process_pool_gives_the_numbers_of_one_process(cli_solve, paper):
    path, _ = cli_solve("paper", "qmdp")
    policy = tandem.Policy.load(path, paper)
    seeds = [1, 2, 3, 4]
    here = [tandem.simulate(paper, policy, human="random", episodes=100, seed=s) for s in seeds]
    # spawn: every worker is a new interpreter, so everything it uses was pickled.
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        there = pool.map(simulate_with_seed, [(paper, policy, s) for s in seeds])
    assert [r.to_dict() for r in there] == [r.to_dict() for r in here]
    # Four seeds, four different batches (the random human makes each its own).
    assert len({r.metrics["discounted_return"].mean for r in here}) == 4


def test_results_pickle(cli_solve, tiger, tiger_path):
    policy = tandem.Policy.load(cli_solve(str(tiger_path), "qmdp")[0], tiger)
    r = tandem.simulate(tiger, policy, episodes=50, seed=1)
    back = pickle.loads(pickle.dumps(r))
    assert back.to_dict() == r.to_dict()
    assert back.metrics["steps"] == r.metrics["steps"]


def test_ctrl_c_stops_a_long_batch_and_keeps_the_finished_episodes(cli_solve, paper):
    policy = tandem.Policy.load(cli_solve("paper", "qmdp")[0], paper)
    threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(KeyboardInterrupt) as e:
        tandem.simulate(paper, policy, human="random", episodes=50_000_000, seed=1)
    assert isinstance(e.value, tandem.Interrupted)
    partial = e.value.partial
    assert partial.partial and 0 < partial.episodes < 50_000_000
    assert partial.requested_episodes == 50_000_000
    # The episodes kept (those finished when the batch stopped; parallel chunks finish out
    # of order) have the numbers an uninterrupted run gives them.
    kept = partial.per_episode["index"]
    assert len(kept) == partial.episodes
    full = tandem.simulate(paper, policy, human="random", episodes=int(kept.max()) + 1, seed=1)
    for name in ["discounted_return", "steps", "conflicts"]:
        assert (full.per_episode[name][kept] == partial.per_episode[name]).all(), name
