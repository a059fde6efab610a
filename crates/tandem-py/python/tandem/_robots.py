"""What the environments and sweeps accept as a robot: a ``tandem.Robot``, a ``tandem.Policy``,
a solver's name (``"qmdp"``, ``"belief-tree"``, ``"greedy"``...) or a dict of a solver and its
settings (``{"solver": "belief-tree", "simulations": 200}``, with an optional ``"name"``)."""

from ._tandem import Error, Policy, Robot


def robot_of(scenario, robot, *, max_memory=None):
    """The ``tandem.Robot`` that ``robot`` names for ``scenario`` (solved now), or None for
    None."""
    if robot is None or isinstance(robot, Robot):
        return robot
    if isinstance(robot, Policy):
        return Robot.from_policy(robot)
    if isinstance(robot, str):
        return Robot(scenario, robot, max_memory=max_memory)
    if isinstance(robot, dict):
        settings = dict(robot)
        solver = settings.pop("solver", None)
        if not isinstance(solver, str):
            raise Error(
                f"a robot given as a dict names its solver: {{'solver': 'qmdp', ...}}, not {robot!r}"
            )
        name = settings.pop("name", None)
        return Robot(scenario, solver, name=name, max_memory=max_memory, **settings)
    raise Error(
        "a robot is a tandem.Robot, a tandem.Policy, a solver's name or a dict "
        f"{{'solver': ..., settings...}}, not {type(robot).__name__}"
    )


def robot_name(robot):
    """The name a robot spec gets in tables, without solving it."""
    if isinstance(robot, (Robot, Policy)):
        return robot.name if isinstance(robot, Robot) else robot.solver
    if isinstance(robot, str):
        return robot
    if isinstance(robot, dict):
        if "name" in robot:
            return str(robot["name"])
        settings = {k: v for k, v in robot.items() if k != "solver"}
        if not settings:
            return str(robot.get("solver"))
        inner = ",".join(sorted(f"{k}={v}" for k, v in settings.items()))
        return f"{robot.get('solver')}({inner})"
    raise Error(
        "a robot is a tandem.Robot, a tandem.Policy, a solver's name or a dict "
        f"{{'solver': ..., settings...}}, not {type(robot).__name__}"
    )
