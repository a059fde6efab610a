"""tandem: planning under uncertainty for a robot that shares a mission with a human.

A POMDP toolkit in Rust (the `tandem` crates), from Python: load a model (an embedded
scenario of the arranging-objects mission, a scenario TOML file, a Cassandra ``.pomdp`` or a
SARSOP ``.pomdpx`` file, or numpy arrays), look at its tables as numpy arrays, track beliefs,
solve it with any of tandem's solvers, and simulate the policy with the same numbers as the
``tandem`` command line.

    import tandem
    tiger = tandem.load("tiger.95.POMDP")
    policy = tandem.solve(tiger, "sarsop", target_gap=1e-3)
    b = tiger.initial_belief()
    a = policy.action(b)                      # 0, listen
    b = b.update(a, z="tiger-left")

Every error is a ``tandem.Error`` carrying the command line's message (and ``file``,
``line``, ``column`` where the problem is in a file). Models, beliefs and policies pickle
through tandem's own file formats, so ``multiprocessing``, Ray or Dask can ship them.

Two submodules bring in the Python research stack (each imports its dependencies only when
imported): ``tandem.env``, Gymnasium and PettingZoo environments of the mission, and
``tandem.sweep``, sweeps of scenarios x robots x humans x seeds run locally, on Dask or on
Ray, with their results as Arrow tables and Parquet datasets.
"""

import sys as _sys

from ._tandem import (
    CSR,
    Belief,
    Error,
    Interrupted,
    Metric,
    Model,
    Policy,
    Report,
    Robot,
    Simulation,
    __version__,
    _restore_model,
    _restore_policy,
    _restore_robot,
    load,
    scenario,
    scenarios,
    simulate,
    solve,
    solvers,
)

__all__ = [
    "CSR",
    "Belief",
    "Error",
    "Interrupted",
    "Metric",
    "Model",
    "Policy",
    "Report",
    "Robot",
    "Simulation",
    "__version__",
    "load",
    "scenario",
    "scenarios",
    "simulate",
    "solve",
    "solvers",
]

# Gymnasium 1.x loads no entry points: register `tandem/Arrange-v0` now if Gymnasium is
# already imported (importing tandem.env registers it otherwise), without importing it.
if "gymnasium" in _sys.modules:
    from . import env as _env  # noqa: F401
