"""tandem.env: the Gymnasium and PettingZoo environments pass their libraries' own checkers on
`paper`, a typed scenario and `grid-10-k8`; an episode driven by a policy through the env is
`tandem simulate`'s episode for that seed; the observation's layout, the frames and the
errors."""

import importlib.metadata
import subprocess
import sys

import numpy as np
import pytest

from conftest import TYPED, require

gymnasium = require("gymnasium")
pettingzoo = require("pettingzoo")

import tandem  # noqa: E402
import tandem.env  # noqa: E402
from conftest import run_cli  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402



@pytest.fixture(scope="module")
def typed_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenarios") / "typed.toml"
    path.write_text(TYPED)
    return str(path)


@pytest.fixture(scope="module", params=["paper", "typed", "grid-10-k8"])
def scenario(request, typed_path):
    return typed_path if request.param == "typed" else request.param


@pytest.fixture(scope="module")
def qmdp(paper):
    return tandem.solve(paper, "qmdp")


# -- the libraries' own checkers ------------------------------------------------------------


@pytest.mark.parametrize("render_mode", ["ansi", "rgb_array"])
def test_gymnasium_check_env_passes(scenario, render_mode):
    for belief in (False, True):
        env = gymnasium.make(
            tandem.env.ENV_ID, scenario=scenario, human="fickle", belief=belief,
            render_mode=render_mode,
        )
        check_env(env.unwrapped, skip_render_check=False)


def test_gymnasium_check_env_passes_with_the_learner_as_the_human(paper):
    env = tandem.env.make(paper, robot="qmdp", render_mode="ansi")
    assert env.agent == "human"
    check_env(env, skip_render_check=False)


def test_gymnasium_make_knows_the_environment():
    env = gymnasium.make(tandem.env.ENV_ID, scenario="paper", human="closest-first")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9,)
    assert env.unwrapped.agent == "robot"
    env.close()


def test_the_entry_point_registers_the_environment_and_so_does_importing_after_gymnasium():
    points = importlib.metadata.entry_points(group="gymnasium.envs")
    (point,) = [p for p in points if p.name == "tandem"]
    assert point.value == "tandem.env:register"
    # Gymnasium before 1.0 loads the entry point and calls it; 1.x imports nothing, so
    # importing tandem after gymnasium registers it.
    code = (
        "import gymnasium, tandem; "
        "env = gymnasium.make('tandem/Arrange-v0', scenario='paper', human='random'); "
        "print(env.reset(seed=1)[0].tolist())"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "[4.0, 4.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"


@pytest.mark.parametrize("learners", ["both", "robot", "human"])
def test_pettingzoo_parallel_api_and_seed_tests_pass(scenario, learners):
    kwargs = {"both": {}, "robot": {"human": "fickle"}, "human": {"robot": "greedy"}}[learners]

    def make():
        return tandem.env.parallel_env(scenario, belief=True, **kwargs)

    env = make()
    expected = {"both": ["robot", "human"], "robot": ["robot"], "human": ["human"]}[learners]
    assert env.possible_agents == expected
    parallel_api_test(env, num_cycles=300)
    parallel_seed_test(make, num_cycles=300)


# -- the env's episodes are tandem simulate's ------------------------------------------------


def drive(env, policy, episodes, seed):
    """Runs `episodes` episodes from `reset(seed=seed)`, the robot's actions from `policy`;
    returns each episode's metrics (info["episode"])."""
    out = []
    env.reset(seed=seed)
    for i in range(episodes):
        if i:
            env.reset()
        while True:
            _, _, terminated, truncated, info = env.step(env.policy_action(policy))
            if terminated or truncated:
                out.append(info["episode"])
                break
    return out


@pytest.mark.parametrize("human", ["random", "fickle", "closest-first"])
def test_an_episode_driven_by_a_qmdp_policy_is_simulates_episode(paper, qmdp, human):
    env = tandem.env.make(paper, human=human)
    got = drive(env, qmdp, 4, seed=7)
    sim = tandem.simulate(paper, qmdp, human=human, episodes=4, seed=7)
    for name, values in sim.per_episode.items():
        if name == "index":
            continue
        assert [float(m[name]) for m in got] == values.tolist(), name


def test_an_episode_driven_by_a_qmdp_policy_matches_the_command_line(paper, qmdp, cli, cli_solve):
    path, _ = cli_solve("paper", "qmdp")
    policy = tandem.Policy.load(str(path), paper)
    env = tandem.env.make("paper", human="random")
    got = drive(env, policy, 5, seed=11)
    cli_json = run_cli(
        cli, "simulate", "paper", "--policy", str(path), "--human", "random",
        "--episodes", "5", "--seed", "11",
    )
    for name in ("discounted_return", "total_return", "steps", "conflicts"):
        mean = sum(float(m[name]) for m in got) / len(got)
        assert mean == cli_json["metrics"][name]["mean"], name


def test_an_online_robot_on_a_scenario_never_enumerated_matches_the_command_line(cli, tmp_path):
    robot = tandem.Robot("grid-10-k8", "online", simulations=20)
    assert not robot.enumerated
    env = tandem.env.make("grid-10-k8", human="closest-first", horizon=60)
    assert not env.core.enumerated
    got = drive(env, robot, 2, seed=3)
    columns = robot.episodes("closest-first", seed=3, count=2, horizon=60)
    assert [m["discounted_return"] for m in got] == columns["discounted_return"].tolist()
    policy = tmp_path / "online.policy"
    run_cli(cli, "solve", "grid-10-k8", "--solver", "online", "--simulations", "20", "-o", str(policy))
    out = run_cli(
        cli, "simulate", "grid-10-k8", "--policy", str(policy), "--human", "closest-first",
        "--episodes", "2", "--seed", "3", "--horizon", "60",
    )
    assert sum(columns["discounted_return"].tolist()) / 2 == out["metrics"]["discounted_return"]["mean"]


def test_enumerate_false_tracks_the_belief_without_building_the_model():
    # The same episodes, the belief computed by the generative model instead of the MOMDP.
    built = tandem.env.make("paper", human="fickle", belief=True)
    never = tandem.env.make("paper", human="fickle", belief=True, enumerate=False)
    assert built.core.enumerated and not never.core.enumerated
    a, _ = built.reset(seed=2)
    b, _ = never.reset(seed=2)
    for action in np.random.default_rng(1).integers(0, 5, size=60):
        assert a[:9].tolist() == b[:9].tolist()
        assert a[9:] == pytest.approx(b[9:], abs=1e-6)
        a, ra, te, tr, _ = built.step(action)
        b, rb, *_ = never.step(action)
        assert ra == rb
        if te or tr:
            break
    with pytest.raises(tandem.Error, match="act with a tandem.Robot"):
        never.policy_action(tandem.solve(tandem.load("paper"), "qmdp"))


def test_reset_walks_the_batch_and_options_pick_an_episode(paper, qmdp):
    env = tandem.env.make(paper, human="random")
    _, info = env.reset(seed=5)
    assert info == {"seed": 5, "episode": 0}
    assert env.reset()[1] == {"seed": 5, "episode": 1}
    assert env.reset(options={"episode": 9})[1] == {"seed": 5, "episode": 9}
    third = drive(env, qmdp, 3, seed=5)[2]
    env.reset(seed=5, options={"episode": 2})
    while True:
        _, _, te, tr, info = env.step(env.policy_action(qmdp))
        if te or tr:
            break
    assert info["episode"] == third


# -- the observation, hand-checked ---------------------------------------------------------


def test_the_observation_of_paper_field_by_field(paper):
    env = tandem.env.make("paper", human="closest-first", belief=True)
    assert env.observation_names == [
        "robot_x", "robot_y", "human_x", "human_y", "robot_load", "human_load",
        "status_0", "status_1", "status_2",
        "belief_o0", "belief_o1", "belief_o2", "belief_none",
    ]
    obs, _ = env.reset(seed=0)
    # paper: robot at (4, 4), human at (2, 0), every object on the floor.
    assert obs[:9].tolist() == [4, 4, 2, 0, 0, 0, 0, 0, 0]
    b0 = paper.initial_belief().probs
    assert obs[9:] == pytest.approx(b0, abs=1e-7)
    assert env.observation_space.high[:9].tolist() == [4, 4, 4, 4, 3, 3, 3, 3, 3]
    # The robot goes north; closest-first heads west for object 0 at (0, 0) (objects 0 and
    # 1 are both two cells away: the lower index wins).
    obs, reward, terminated, truncated, info = env.step(0)
    assert obs[:4].tolist() == [4, 3, 1, 0]
    assert (reward, terminated, truncated, info) == (0.0, False, False, {})
    # Its second step west reaches object 0 and picks it up: human_load 1 (object 0 + 1),
    # status_0 2 (held by the human); the belief is then sure of o0.
    obs, *_ = env.step(4)
    assert obs[:9].tolist() == [4, 3, 0, 0, 0, 1, 2, 0, 0]
    assert obs[9:].tolist() == [1, 0, 0, 0]


def test_a_step_with_a_bump_costs_the_scenarios_bump():
    env = tandem.env.make("paper", human="closest-first")
    env.reset(seed=0)
    _, reward, *_ = env.step(2)  # East from (4, 4): off the grid
    assert reward == -1.0
    assert env.events() == ["Bump"]


def test_the_episode_ends_on_completion_or_at_the_horizon():
    env = tandem.env.make("paper", human="random", horizon=3)
    env.reset(seed=0)
    results = [env.step(4) for _ in range(3)]
    assert [r[3] for r in results] == [False, False, True]
    assert results[-1][4]["episode"]["steps"] == 3
    with pytest.raises(tandem.Error, match="episode is over"):
        env.step(4)


def test_frames():
    env = tandem.env.make("paper", human="closest-first", render_mode="ansi")
    env.reset(seed=0)
    frame = env.render()
    assert frame.splitlines()[:3] == ["step 0 of at most 200", "+---------------+", "|(0) . H   . (1)|"]
    assert "actions: none yet" in frame
    env.step(0)
    assert "actions: robot north, human west; events: none; reward 0" in env.render()
    rgb = tandem.env.make("paper", human="closest-first", render_mode="rgb_array")
    rgb.reset(seed=0)
    image = rgb.render()
    assert image.shape == (160, 160, 3) and image.dtype == np.uint8
    # The robot, a blue square, in cell (4, 4); the human, a red disc, in (2, 0).
    assert image[4 * 32 + 16, 4 * 32 + 16].tolist() == [40, 90, 200]
    assert image[16, 2 * 32 + 16].tolist() == [200, 50, 50]


@pytest.mark.parametrize("which", ["paper", "typed"])
def test_the_ansi_frames_are_tandem_watchs(which, typed_path, cli, cli_solve):
    # Frame t of `tandem watch` shows the state before step t, as the env's render() does
    # after t steps; only the last line differs (watch: step t's actions; the env: the
    # last step's, or the episode's end).
    scenario = "paper" if which == "paper" else typed_path
    model = tandem.load(scenario)
    path, _ = cli_solve(scenario, "qmdp")
    policy = tandem.Policy.load(str(path), model)
    out = subprocess.run(
        [cli, "watch", scenario, "--policy", str(path), "--human", "closest-first",
         "--seed", "3", "--frames", "--horizon", "12"],
        check=True, capture_output=True, text=True,
    ).stdout
    frames = out.strip("\n").split("\n\n")
    env = tandem.env.make(model, human="closest-first", horizon=12, render_mode="ansi")
    env.reset(seed=3)
    mine = [env.render()]
    while True:
        *_, terminated, truncated, _ = env.step(env.policy_action(policy))
        mine.append(env.render())
        if terminated or truncated:
            break
    assert len(mine) == len(frames)
    for t, (frame, watched) in enumerate(zip(mine, frames)):
        assert frame.splitlines()[:-1] == watched.splitlines()[:-1], t


def test_the_human_as_the_learner_with_tandems_robot(paper, qmdp):
    # tandem's robot acts as the policy does when the learner drives both agents, asking
    # the policy for the robot's actions: the same episode, step for step.
    env = tandem.env.make(paper, robot=qmdp)
    both = tandem.env.parallel_env(paper)
    obs, _ = env.reset(seed=4)
    par, _ = both.reset(seed=4)
    humans = np.random.default_rng(0).integers(0, 5, size=40)
    for a in humans:
        obs, reward, te, tr, _ = env.step(a)
        par, rewards, *_ = both.step({"robot": both.policy_action(qmdp), "human": a})
        assert env.core.last_actions() == both.core.last_actions()
        assert env.core.last_actions()[1] == a
        assert obs.tolist() == par["robot"].tolist() and reward == rewards["human"]
        if te or tr:
            break


# -- errors --------------------------------------------------------------------------------


def test_bad_input_is_a_tandem_error(paper, qmdp, tiger):
    env = tandem.env.make("paper", human="random")
    with pytest.raises(tandem.Error, match="call reset"):
        env.step(0)
    env.reset()
    for bad in (5, -1):
        with pytest.raises(tandem.Error, match="out of range"):
            env.step(bad)
    with pytest.raises(tandem.Error, match="human="):
        tandem.env.make("paper", human="nobody")
    with pytest.raises(tandem.Error, match="not both"):
        tandem.env.make("paper", human="random", robot="qmdp")
    with pytest.raises(tandem.Error, match="plain POMDP"):
        tandem.env.make(tiger, human="random")
    with pytest.raises(tandem.Error, match="render_mode"):
        tandem.env.make("paper", render_mode="human")
    with pytest.raises(tandem.Error, match="did you mean"):
        tandem.env.make("papr")
    # A solved robot acts in its own scenario, and a scenario named beside it must be it.
    with pytest.raises(tandem.Error, match="the robot acts in paper, not in grid-3"):
        tandem.env.make("grid-3", robot=qmdp)
    with pytest.raises(tandem.Error, match="the robot acts in paper, not in grid-3"):
        tandem.env.parallel_env("grid-3", robot=qmdp)
    assert tandem.env.make(robot=qmdp).agent == "human"
    # enumerate= with tandem's robot is refused before anything is loaded or solved.
    with pytest.raises(tandem.Error, match="enumerate= applies"):
        tandem.env.make("no-such-scenario", robot="qmdp", enumerate=True)
    grid3 = tandem.load("grid-3")
    with pytest.raises(tandem.Error, match="not on this environment"):
        env.policy_action(tandem.solve(grid3, "qmdp"))
    generative = tandem.env.make("grid-10-k8", human="random")
    generative.reset()
    with pytest.raises(tandem.Error, match="without enumerating"):
        generative.policy_action(qmdp)
    par = tandem.env.parallel_env("paper")
    par.reset()
    with pytest.raises(tandem.Error, match="no action for human"):
        par.step({"robot": 0})
