"""Type stubs of tandem's native module (re-exported by the package ``tandem``)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Index = Union[int, str]
_Size = Union[int, str]
_Path = Union[str, "os.PathLike[str]"]

class Error(Exception):
    """Every error of tandem: a missing or bad file, a bad model, a policy for another
    model, a bad setting. ``str(e)`` is the message the ``tandem`` command prints."""

    file: Optional[str]
    """The file the error is in, where one was read."""
    line: Optional[int]
    """The 1-based line of the problem in the file, where the error has one."""
    column: Optional[int]
    """The 1-based column of the problem in the file, where the error has one."""

class Interrupted(KeyboardInterrupt):
    """Ctrl-C during ``solve`` or ``simulate``: a ``KeyboardInterrupt`` that keeps the work
    done so far in ``partial``."""

    partial: Any
    """The best policy so far (``solve``) or the finished episodes' ``Simulation``
    (``simulate``)."""

def load(name_or_path: _Path, *, max_memory: Optional[_Size] = None) -> Model:
    """Loads a model: an embedded scenario ("paper", "grid-3" ... "grid-12"), a scenario
    TOML file, a ``.pomdp`` or a ``.pomdpx`` file, as the ``tandem`` command does. Models
    that would take more than ``max_memory`` (bytes, or a size such as "8G"; "8G" by
    default) are refused before they are built. Raises ``tandem.Error``."""

def solvers() -> List[Tuple[str, str, List[str]]]:
    """The solver catalog, as ``tandem solvers`` lists it: for each solver its name, what it
    is, and the keyword settings ``solve`` takes for it (beside ``max_iterations``,
    ``time_limit``, ``max_memory`` and ``threads``, which every solver takes)."""

def scenarios() -> List[str]:
    """The embedded scenarios: "paper" (the paper's setting, grid-5), then "grid-3" ...
    "grid-12"."""

def scenario(name: str) -> str:
    """The TOML text of an embedded scenario, a starting point for one's own."""

def solve(
    model: Model,
    solver: str = "qmdp",
    *,
    epsilon: Optional[float] = None,
    target_gap: Union[float, str, None] = None,
    max_iterations: Optional[int] = None,
    time_limit: Optional[float] = None,
    max_memory: Optional[_Size] = None,
    threads: Optional[int] = None,
    sweep: Optional[str] = None,
    resolution: Optional[int] = None,
    points: Optional[int] = None,
    seed: Optional[int] = None,
    upper: Optional[str] = None,
    simulations: Optional[int] = None,
    time_per_step: Optional[int] = None,
    particles: Optional[int] = None,
    depth: Optional[int] = None,
    rollout_depth: Optional[int] = None,
    rollout: Optional[str] = None,
    exploration: Optional[float] = None,
    decision_memory: Optional[_Size] = None,
) -> Policy:
    """Solves ``model`` with ``solver`` ("qmdp", "mmdp", "belief-mdp", "fib", "blind",
    "pbvi", "perseus", "sarsop", "exact", "pomcp", "belief-tree" (alias "online"),
    "value-iteration") and returns the policy, with its ``report``. The settings are those
    of ``tandem solve``, each refused by a solver it does not apply to: ``epsilon``
    (residual target, 1e-6), ``target_gap``
    (sarsop: a gap, or "1%" of the lower bound; 1e-3), ``max_iterations``, ``time_limit``
    (seconds), ``max_memory`` (what a belief grid or a growing solver may take; "8G"),
    ``threads`` (1 to 256), ``sweep`` ("gauss-seidel" or "jacobi"), ``resolution``
    (belief-mdp), ``points`` and ``seed`` (pbvi, perseus), ``upper`` (sarsop: "sawtooth" or
    "lp"), ``simulations``, ``particles``, ``depth``, ``rollout_depth``, ``rollout``
    ("model" or "uniform"), ``exploration`` and ``seed`` (pomcp; all but ``particles`` and
    ``rollout`` also belief-tree, whose ``exploration`` is a fraction of the reward range),
    ``time_per_step`` (belief-tree: milliseconds per decision instead of simulations) and
    ``decision_memory`` (belief-tree: bytes or a size such as "64M" for one decision's tree).
    The catalog maps them onto the solver exactly as ``tandem solve`` maps its flags, with
    the same messages (a keyword spelled ``points=`` where the command line says
    ``--points``).

    The GIL is released while it runs. Ctrl-C stops the solver within a second and raises
    ``tandem.Interrupted``, whose ``partial`` is the best policy so far (termination
    "interrupted"), or None if the solver was still setting up::

        try:
            policy = tandem.solve(model, "sarsop", target_gap=0)
        except tandem.Interrupted as e:
            policy = e.partial
    """

def simulate(
    model: Model,
    policy: Policy,
    *,
    human: Optional[str] = None,
    episodes: int = 1000,
    seed: int = 0,
    horizon: Optional[int] = None,
    threads: Optional[int] = None,
) -> Simulation:
    """Simulates ``policy`` on ``model`` exactly as ``tandem simulate`` does: the same
    numbers for the same seed, on any number of threads. ``human`` ("random",
    "closest-first", "model", "fickle" or "fickle:P") is required for a scenario and refused
    for a plain POMDP; ``horizon`` defaults to the scenario's, or to the steps until
    γ^t < 1e-3. The GIL is released while it runs; Ctrl-C raises ``tandem.Interrupted``
    within a second, with the finished episodes in ``e.partial``."""

class CSR:
    """A table in compressed sparse rows (scipy's layout): row r holds
    ``data[indptr[r]:indptr[r+1]]`` at columns ``indices[indptr[r]:indptr[r+1]]``."""

    indptr: npt.NDArray[np.int64]
    indices: npt.NDArray[np.int64]
    data: npt.NDArray[np.float64]
    shape: Tuple[int, int]
    def to_scipy(self) -> Any:
        """The table as a ``scipy.sparse.csr_array`` (needs scipy)."""
    def toarray(self) -> npt.NDArray[np.float64]:
        """The dense matrix, for small tables."""

_Table = Union[npt.ArrayLike, CSR, Tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike], Any]

class Model:
    """A POMDP, or a mixed-observability POMDP (states (x, y), x seen, y hidden), such as
    the arranging-objects mission. Immutable, picklable, safe to share between threads.
    ``==`` compares the dynamics and the names; ``fingerprint`` the dynamics only."""

    @staticmethod
    def from_arrays(
        transitions: _Table,
        observations: _Table,
        rewards: npt.ArrayLike,
        discount: float,
        start: npt.ArrayLike,
        *,
        states: Optional[Sequence[str]] = None,
        actions: Optional[Sequence[str]] = None,
        observation_names: Optional[Sequence[str]] = None,
        name: Optional[str] = None,
        max_memory: Optional[_Size] = None,
    ) -> Model:
        """A plain POMDP from arrays. ``transitions``: dense ``T[a, s, s']`` of shape
        (A, S, S), or sparse rows ``s*A + a`` over s' (a scipy sparse matrix, a ``CSR``, or
        a tuple ``(data, indices, indptr)``); ``observations``: dense ``O[a, s', z]`` of
        shape (A, S, Z), or sparse rows ``s'*A + a`` over z; ``rewards``: (S, A);
        ``start``: the initial distribution. A dense table whose entries as float64 exceed
        ``max_memory`` ("8G" by default) is refused before it is read (a broadcast array
        is read in place, never copied). Raises ``tandem.Error`` naming the bad entry."""
    @staticmethod
    def from_pomdp(
        text: str, *, name: str = "<string>", max_memory: Optional[_Size] = None
    ) -> Model:
        """A model from the text of a ``.pomdp`` file."""
    @staticmethod
    def from_pomdpx(
        text: str, *, name: str = "<string>", max_memory: Optional[_Size] = None
    ) -> Model:
        """A model from the text of a ``.pomdpx`` file (SARSOP's XML format)."""
    @staticmethod
    def from_toml(
        text: str, *, name: str = "<string>", max_memory: Optional[_Size] = None
    ) -> Model:
        """A model from the text of a scenario TOML file."""
    @property
    def name(self) -> str:
        """How the model was named: the scenario, the path, or ``name=``."""
    @property
    def kind(self) -> str:
        """"scenario", "pomdp", "pomdpx" or "arrays"."""
    @property
    def num_states(self) -> int:
        """S, the number of states (pairs (x, y))."""
    @property
    def num_actions(self) -> int:
        """A, the number of actions."""
    @property
    def num_observations(self) -> int:
        """Z, the number of observations (of the hidden part)."""
    @property
    def num_observed(self) -> int:
        """|X|, the number of observed parts (1 for a plain POMDP)."""
    @property
    def num_transitions(self) -> int:
        """The number of stored (non-zero) transitions."""
    @property
    def discount(self) -> float:
        """The discount γ."""
    @property
    def bytes(self) -> int:
        """Bytes taken by the model's tables."""
    @property
    def is_flat(self) -> bool:
        """Whether the model is a plain POMDP (one observed part)."""
    @property
    def fingerprint(self) -> int:
        """A 64-bit fingerprint of the dynamics, which policy files are checked against."""
    @property
    def horizon(self) -> Optional[int]:
        """A scenario's simulation cut-off, in steps; None for other models."""
    @property
    def state_names(self) -> List[str]:
        """The states' names."""
    @property
    def action_names(self) -> List[str]:
        """The actions' names (``Policy.action`` returns indices into this list)."""
    @property
    def observation_names(self) -> List[str]:
        """The observations' names."""
    @property
    def observed_names(self) -> List[str]:
        """The observed parts' names."""
    def observed_starts(self) -> npt.NDArray[np.int64]:
        """The first state of each observed part, then S: x's states are
        ``observed_starts[x]:observed_starts[x+1]``."""
    def transitions(self) -> CSR:
        """T as sparse rows: S*A rows over s', row ``s*A + a`` (a copy)."""
    def observations(self) -> CSR:
        """O as sparse rows: S*A rows over z, row ``s'*A + a`` (a copy)."""
    def rewards(self) -> npt.NDArray[np.float64]:
        """R(s, a), shape (S, A) (a copy)."""
    def initial(self) -> npt.NDArray[np.float64]:
        """The initial distribution over the S states (a copy)."""
    def hidden_len(self, x: int) -> int:
        """The number of hidden values of observed part ``x``."""
    def initial_belief(self) -> Belief:
        """The belief at the start; raises ``tandem.Error`` when the start spreads over
        several observed parts (see ``initial_beliefs``)."""
    def initial_beliefs(self) -> List[Tuple[float, Belief]]:
        """The start split by observed part: (P(x0), belief given x0)."""
    def to_string(self, format: str = "pomdp") -> str:
        """The model as the text of a "pomdp", "pomdpx" or (scenarios) "toml" file."""
    def save(self, path: _Path, format: Optional[str] = None) -> None:
        """Writes the model to ``path`` (format from the extension, or ``format``), by the
        rule of every output of tandem (see ``Policy.save``); the file the model was read
        from is refused."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

class Belief:
    """A belief: observed part ``x`` and a distribution over x's hidden values. Immutable."""

    def __init__(self, model: Model, probs: npt.ArrayLike, x: int = 0) -> None:
        """A belief of ``model`` over the hidden values of ``x`` (finite, non-negative,
        summing to 1 within 1e-6)."""
    @property
    def model(self) -> Model:
        """The model the belief belongs to."""
    @property
    def x(self) -> int:
        """The observed part."""
    @property
    def probs(self) -> npt.NDArray[np.float64]:
        """The probabilities of x's hidden values (a copy)."""
    def state(self, i: int) -> int:
        """The model's index of the i-th hidden value of x."""
    def update(
        self, action: _Index, x: Optional[_Index] = None, z: Optional[_Index] = None
    ) -> Belief:
        """The belief after ``action``, seeing ``x`` and ``z`` (indices or names; ``x`` may
        be left out for a plain POMDP, ``z`` for a model with one observation)."""
    def branches(self, action: _Index) -> List[Tuple[int, int, float, Belief]]:
        """Every outcome of ``action``: (x', z, probability, belief after it)."""
    def expected_reward(self, action: _Index) -> float:
        """The expected immediate reward of ``action`` here."""
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class Policy:
    """A policy of a model: ``action(belief)`` and ``value(belief)``. From ``solve`` or
    ``Policy.load``; picklable with its model."""

    @staticmethod
    def load(path: _Path, model: Model, *, max_memory: Optional[_Size] = None) -> Policy:
        """Reads a tandem policy file (refused for another model) or a SARSOP ``.policy``
        file (checked against the model, errors with file, line and column), to at most
        ``max_memory`` bytes ("8G" by default); Ctrl-C stops the read."""
    def action(self, belief: Belief) -> int:
        """The action to take at ``belief`` (an index into ``model.action_names``)."""
    def value(self, belief: Belief) -> Optional[float]:
        """The policy's value estimate at ``belief``; None if it has none."""
    def seed(self, seed: int) -> None:
        """Reseeds the random stream of ``action`` (for policies that plan online)."""
    def alpha_vectors(
        self, x: int = 0
    ) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """(actions, values) of x's alpha vectors: K actions and a (K, hidden_len(x))
        array. Raises ``tandem.Error`` for a policy without vectors."""
    @property
    def model(self) -> Model:
        """The model the policy acts on."""
    @property
    def solver(self) -> str:
        """The solver that computed it ("sarsop-file" for a SARSOP file)."""
    @property
    def kind(self) -> str:
        """"alpha vectors", "belief grid", "joint-action table", "MDP greedy table" or
        "POMCP settings (online planner)"."""
    @property
    def report(self) -> Optional[Report]:
        """The solve's report, for a policy solved in this process."""
    def save(self, path: _Path, format: Optional[str] = None) -> None:
        """Writes the policy as "tandem" (default) or "sarsop" (alpha vectors only), by the
        rule of every output of tandem: a regular file atomically (keeping its mode), a link
        through to its target, a FIFO or device written to and never replaced, a read-only
        file or the model's own file refused."""

class Report:
    """What a solve computed and why it stopped: the fields of ``tandem solve --json``.
    Frozen; ``==`` compares every field."""

    solver: str
    termination: str
    """"converged", "iteration-limit", "time-limit", "interrupted", "memory-limit" or
    "online" (POMCP plans at every decision)."""
    iterations: int
    residual: Optional[float]
    """The last iteration's residual, for the solvers that measure one."""
    target_kind: str
    """"residual", "gap" or "relative-gap"."""
    target: float
    seconds: float
    """Wall time, set-up included."""
    value_b0: float
    """The policy's value at the initial belief."""
    lower_b0: Optional[float]
    """A guaranteed lower bound at b0 (bounded solvers)."""
    upper_b0: Optional[float]
    """A guaranteed upper bound at b0 (bounded solvers)."""
    gap_b0: Optional[float]
    grid_vertices: Optional[int]
    """The belief grid's vertices (belief-mdp)."""
    def to_dict(self) -> Dict[str, Any]:
        """The keys of ``tandem solve --json`` (``residual_target`` for ``target``)."""

class Metric:
    """One metric of a batch."""

    mean: float
    std: float
    ci95: Tuple[float, float]
    def __init__(self, mean: float, std: float, ci95: Tuple[float, float]) -> None: ...
    def to_dict(self) -> Dict[str, Any]:
        """As ``tandem simulate --json`` writes it."""

class Simulation:
    """The result of ``simulate``: the fields of ``tandem simulate --json``."""

    model: str
    solver: str
    human: str
    episodes: int
    """Episodes finished."""
    requested_episodes: int
    partial: bool
    """Whether Ctrl-C stopped the batch early."""
    seed: int
    horizon: int
    metrics: Dict[str, Metric]
    """steps, discounted_return, total_return, conflicts, collisions, human_blocked,
    took_intended, bumps, robot_deliveries, human_deliveries, completed."""
    per_episode: Dict[str, npt.NDArray[Any]]
    """Each finished episode's metrics, and its ``index``."""
    def to_dict(self) -> Dict[str, Any]:
        """As ``tandem simulate --json`` writes it (without the policy's file name)."""

class Robot:
    """A robot of a scenario (a policy of any of tandem's solvers, an online planner with
    its settings, or the greedy baseline) with the scenario it acts in: the unit a sweep
    ships to its workers, and the robot or partner of ``tandem.env``'s environments."""

    def __init__(
        self,
        scenario: Union[_Path, Model],
        robot: str = "qmdp",
        *,
        name: Optional[str] = None,
        max_memory: Optional[Union[int, str]] = None,
        **settings: Any,
    ) -> None:
        """Solves ``robot`` ("greedy", or a solver of ``solve``, with ``solve``'s keyword
        settings) for ``scenario`` now; a scenario by name is enumerated if it fits
        ``max_memory``, else kept as its generative model."""
    @staticmethod
    def from_policy(policy: Policy, *, name: Optional[str] = None) -> Robot:
        """The robot that acts with ``policy``."""
    @property
    def name(self) -> str:
        """Its name in tables: the solver and the settings given."""
    @property
    def solver(self) -> str:
        """The solver ("greedy" for the baseline)."""
    @property
    def scenario(self) -> str:
        """The scenario's name (or file)."""
    @property
    def enumerated(self) -> bool:
        """Whether the scenario was enumerated (False: the generative model)."""
    @property
    def horizon(self) -> int:
        """The scenario's horizon."""
    def episodes(
        self,
        human: str,
        *,
        seed: int = 0,
        start: int = 0,
        count: int = 1,
        horizon: Optional[int] = None,
        cancel: Optional[object] = None,
    ) -> Dict[str, npt.NDArray[Any]]:
        """Episodes ``start`` .. ``start + count`` of seed ``seed`` against ``human``, each
        exactly as ``tandem simulate`` runs it: each metric as a numpy array, with
        ``episode``."""
