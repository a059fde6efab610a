"""The arranging-objects mission as a Gymnasium environment and a PettingZoo parallel
environment, stepped in Rust (``tandem._tandem._Env``), so that the environment is never a
learner's bottleneck.

    import tandem.env
    env = tandem.env.make("paper", human="closest-first")     # the learner is the robot
    obs, info = env.reset(seed=0)                             # episode 0 of seed 0
    obs, reward, terminated, truncated, info = env.step(4)    # Wait

    env = tandem.env.parallel_env("paper")                    # agents "robot" and "human"

The observation is a flat ``float32`` array of the observed part x, field by field
(``env.observation_names``; ``docs/python-stack.md`` documents it):

    robot_x, robot_y, human_x, human_y      cells: column from the west, row from the north
    robot_load, human_load                  0 for nothing, i + 1 for object i
    status_0 ... status_{k-1}               0 floor, 1 held by the robot, 2 by the human, 3 boxed
    belief_o0 ... belief_none               with belief=True: the robot's belief over the
                                            human's intention (summed over types)

Actions are ``Discrete(5)``: 0 North, 1 South, 2 East, 3 West, 4 Wait. The reward is the
scenario's (the sum of its constants for the step's events, shared by both agents);
``terminated`` is the mission's completion, ``truncated`` the horizon. ``reset(seed=s)``
starts episode 0 of batch seed s and every later ``reset()`` the next episode, so that the
episodes an env runs are those of ``tandem simulate --seed s`` (``options={"episode": i}``
picks episode i). At the end of an episode ``info["episode"]`` holds its metrics, with
``tandem.simulate``'s names.

Importing this module registers ``tandem/Arrange-v0`` with Gymnasium (``gymnasium.make(
"tandem/Arrange-v0", scenario="paper", human="closest-first")``); the package also declares
it through the ``gymnasium.envs`` entry point, which Gymnasium before 1.0 loads itself.
"""

from __future__ import annotations

import numpy as np
import gymnasium
from gymnasium import spaces

from . import _tandem
from ._robots import robot_of
from ._tandem import Error

__all__ = [
    "ENV_ID",
    "ACTIONS",
    "ArrangeEnv",
    "ParallelArrangeEnv",
    "make",
    "parallel_env",
    "register",
]

#: The Gymnasium id of the environment.
ENV_ID = "tandem/Arrange-v0"

#: The actions, by index.
ACTIONS = ("North", "South", "East", "West", "Wait")

_RENDER_MODES = ("ansi", "rgb_array")


def _check_render_mode(render_mode):
    if render_mode is not None and render_mode not in _RENDER_MODES:
        raise Error(f"render_mode={render_mode!r}: use 'ansi', 'rgb_array' or None")
    return render_mode


def _core(scenario, human, robot, belief, horizon, max_memory, enumerate):
    if robot is not None and enumerate is not None:
        raise Error("enumerate= applies to the learner's robot: tandem's robot decides it")
    # A robot given solved acts in its own scenario: a scenario named beside it must be the
    # same one (the native side checks); one given by name is solved for the scenario.
    solved = isinstance(robot, (_tandem.Robot, _tandem.Policy))
    if scenario is None and not solved:
        scenario = "paper"
    robot = robot_of(scenario, robot, max_memory=max_memory)
    return _tandem._Env(
        scenario if robot is None or solved else None,
        human=human,
        robot=robot,
        belief=belief,
        horizon=horizon,
        max_memory=max_memory,
        enumerate=enumerate,
    )


def _box(core, size=None):
    size = core.size if size is None else size
    return spaces.Box(
        low=np.asarray(core.low[:size], dtype=np.float32),
        high=np.asarray(core.high[:size], dtype=np.float32),
        dtype=np.float32,
    )


class _Frames:
    """What both environments share: frames, and a tandem policy's action."""

    def render(self):
        """The frame of the state now: text in ``tandem watch``'s characters ("ansi"), or an
        RGB image ("rgb_array"); None without a render mode."""
        if self.render_mode == "ansi":
            return self._core.render_ansi()
        if self.render_mode == "rgb_array":
            return self._core.render_rgb()
        return None

    def policy_action(self, policy):
        """The action ``policy`` (a ``tandem.Policy`` of the enumerated scenario, or a
        ``tandem.Robot`` of it) takes at the robot's belief now, drawn from the episode's
        robot stream as ``tandem simulate`` draws it: stepping with it reproduces
        ``tandem simulate``'s episode."""
        return self._core.policy_action(policy)

    @property
    def core(self):
        """The native environment (its ``t``, ``seed``, ``episode``, ``horizon``,
        ``enumerated``, ``last_actions()``)."""
        return self._core


class ArrangeEnv(_Frames, gymnasium.Env):
    """The mission for one learner. By default the learner is the robot and the human is
    tandem's (``human="closest-first"``, or random, model, fickle, fickle:P); with
    ``robot=`` (a ``tandem.Robot``, a ``tandem.Policy``, a solver's name, or a dict of a
    solver and its settings) tandem plays the robot and the learner is the human, its
    partner. ``belief=True`` adds the robot's belief over the intentions to the
    observation; ``scenario`` defaults to ``paper``, or to the scenario a solved robot
    (a ``tandem.Robot`` or ``tandem.Policy``) acts in, and must be that one if given beside
    it; ``horizon`` defaults to the scenario's; a scenario given by name is
    enumerated if it fits ``max_memory`` and otherwise tracked through its generative
    model (``grid-10-k8`` and larger); ``enumerate=False`` never builds it (the learner
    needs no model: only ``policy_action`` with a ``tandem.Policy`` does), ``True``
    always."""

    metadata = {"render_modes": list(_RENDER_MODES), "render_fps": 4}

    def __init__(
        self,
        scenario=None,
        human=None,
        robot=None,
        *,
        belief=False,
        horizon=None,
        render_mode=None,
        max_memory=None,
        enumerate=None,
    ):
        if human is not None and robot is not None:
            raise Error(
                "give human= (the learner is the robot) or robot= (the learner is the human), "
                "not both: use parallel_env for two agents tandem does not play"
            )
        if human is None and robot is None:
            human = "closest-first"
        self.render_mode = _check_render_mode(render_mode)
        self._core = _core(scenario, human, robot, belief, horizon, max_memory, enumerate)
        #: Which agent the learner plays: "robot" or "human".
        self.agent = "robot" if robot is None else "human"
        self.observation_space = _box(self._core)
        self.action_space = spaces.Discrete(5)
        #: The name of each field of the observation.
        self.observation_names = self._core.names

    def reset(self, *, seed=None, options=None):
        """Starts an episode: episode 0 of batch seed ``seed``, or the next episode of the
        batch without one; ``options={"episode": i}`` picks episode i."""
        super().reset(seed=seed)
        episode = None if options is None else options.get("episode")
        obs = self._core.reset(seed, episode)
        return obs, {"seed": self._core.seed, "episode": self._core.episode}

    def step(self, action):
        """One step with the learner's action (0 North, 1 South, 2 East, 3 West, 4 Wait)."""
        return self._core.step(action)

    def metrics(self):
        """The episode's metrics so far (``tandem.simulate``'s names)."""
        return self._core.metrics()

    def events(self):
        """The events of the last step, by the design's names."""
        return self._core.events()


try:
    from pettingzoo import ParallelEnv as _ParallelEnv
except ImportError:  # PettingZoo is optional: parallel_env says what to install
    _ParallelEnv = None
    ParallelArrangeEnv = None

if _ParallelEnv is not None:

    class ParallelArrangeEnv(_Frames, _ParallelEnv):
        """The mission for two agents, ``robot`` and ``human``, as PettingZoo's parallel
        API: each agent the learner's unless tandem plays it (``human="closest-first"``...
        for tandem's human; ``robot=`` a ``tandem.Robot``, a ``tandem.Policy``, a solver's
        name or a dict, for tandem's robot). The agents share the scenario's reward. The
        robot's observation ends with its belief with ``belief=True``; the human's never
        does. ``scenario``, ``horizon``, ``max_memory`` and ``enumerate=`` are as for
        ``ArrangeEnv``."""

        metadata = {
            "name": "tandem_arrange_v0",
            "render_modes": list(_RENDER_MODES),
            "render_fps": 4,
            "is_parallelizable": True,
        }

        def __init__(
            self,
            scenario=None,
            human=None,
            robot=None,
            *,
            belief=False,
            horizon=None,
            render_mode=None,
            max_memory=None,
            enumerate=None,
        ):
            if human is not None and robot is not None:
                raise Error("tandem plays both agents: leave human= or robot= to the learner")
            self.render_mode = _check_render_mode(render_mode)
            self._core = _core(scenario, human, robot, belief, horizon, max_memory, enumerate)
            self.possible_agents = [
                a for a, tandems in (("robot", robot), ("human", human)) if tandems is None
            ]
            self.agents = []
            self._x_len = 6 + self._core.objects_count
            self._observation_spaces = {
                "robot": _box(self._core),
                "human": _box(self._core, self._x_len),
            }
            self._action_spaces = {a: spaces.Discrete(5) for a in self.possible_agents}
            self.observation_spaces = {
                a: self._observation_spaces[a] for a in self.possible_agents
            }
            self.action_spaces = dict(self._action_spaces)

        def observation_space(self, agent):
            """The agent's observation space (the same object every time)."""
            return self.observation_spaces[agent]

        def action_space(self, agent):
            """The agent's action space, Discrete(5) (the same object every time)."""
            return self.action_spaces[agent]

        def _split(self, obs):
            out = {}
            for a in self.agents:
                out[a] = obs if a == "robot" else obs[: self._x_len].copy()
            return out

        def reset(self, seed=None, options=None):
            """Starts an episode as ``ArrangeEnv.reset`` does; returns (observations, infos)."""
            episode = None if options is None else options.get("episode")
            obs = self._core.reset(seed, episode)
            self.agents = list(self.possible_agents)
            info = {"seed": self._core.seed, "episode": self._core.episode}
            return self._split(obs), {a: dict(info) for a in self.agents}

        def step(self, actions):
            """One step with the live agents' actions: (observations, rewards,
            terminations, truncations, infos), each a dict by agent."""
            if not self.agents:
                raise Error("the episode is over: call reset()")
            missing = [a for a in self.agents if a not in actions]
            if missing:
                raise Error(f"no action for {', '.join(missing)}")
            obs, reward, terminated, truncated, info = self._core.step_joint(
                robot=actions.get("robot") if "robot" in self.agents else None,
                human=actions.get("human") if "human" in self.agents else None,
            )
            agents = self.agents
            observations = self._split(obs)
            rewards = {a: reward for a in agents}
            terminations = {a: terminated for a in agents}
            truncations = {a: truncated for a in agents}
            infos = {a: dict(info) for a in agents}
            if terminated or truncated:
                self.agents = []
            return observations, rewards, terminations, truncations, infos

        def close(self):
            """Nothing to release."""


def make(scenario=None, human=None, robot=None, **kwargs):
    """The Gymnasium environment of ``scenario`` (see ``ArrangeEnv``), without Gymnasium's
    wrappers (``gymnasium.make(ENV_ID, ...)`` adds them)."""
    return ArrangeEnv(scenario, human, robot, **kwargs)


def parallel_env(scenario=None, human=None, robot=None, **kwargs):
    """The PettingZoo parallel environment of ``scenario`` (see ``ParallelArrangeEnv``), as
    PettingZoo's own environments spell it."""
    if _ParallelEnv is None:
        raise Error("tandem.env.parallel_env needs PettingZoo: pip install pettingzoo")
    return ParallelArrangeEnv(scenario, human, robot, **kwargs)


def register():
    """Registers ``tandem/Arrange-v0`` with Gymnasium (what the package's ``gymnasium.envs``
    entry point calls; importing this module calls it too)."""
    if ENV_ID not in gymnasium.envs.registration.registry:
        gymnasium.register(id=ENV_ID, entry_point="tandem.env:ArrangeEnv")


register()
