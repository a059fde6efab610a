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
"""

from ._tandem import (
    CSR,
    Belief,
    Error,
    Interrupted,
    Metric,
    Model,
    Policy,
    Report,
    Simulation,
    __version__,
    _restore_model,
    _restore_policy,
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
    "Simulation",
    "__version__",
    "load",
    "scenario",
    "scenarios",
    "simulate",
    "solve",
    "solvers",
]
