"""Sweeps: scenarios x robots x humans x seeds, as data, run locally on every core, on any
``concurrent.futures.Executor``, on a Dask ``distributed.Client`` or on Ray, with one row per
episode in a ``pyarrow.Table`` and, when asked, a Parquet dataset partitioned by scenario
that a rerun resumes.

    from tandem.sweep import Sweep
    sweep = Sweep(scenarios=["paper"], robots=["qmdp", {"solver": "belief-tree", "simulations": 100}],
                  humans=["closest-first", "random"], episodes=200, seeds=[0])
    table = sweep.run()                          # every core of this machine
    table = sweep.run(client, output="results")  # a Dask cluster; results/scenario=paper/...
    sweep.summary(table)                         # means and 95% intervals, as tandem simulate

Each (scenario, robot) is solved once, here, and shipped to the workers as a pickle (a
``tandem.Robot``: the scenario's text and the policy's file, rebuilt once per worker
process). Episodes are split into tasks of ``chunk`` episodes; episode i of seed s is episode
i of ``tandem simulate --seed s`` wherever it runs, so the table is the same on any
executor, and a task lost with a worker is simply run again. The dataset is written here,
one file per finished task (never replacing a file), so that an interrupted sweep keeps what
it finished and a rerun computes only what is missing.

``python -m tandem.sweep FILE.toml -o DIR`` (and ``tandem sweep FILE.toml -o DIR``) runs a
sweep file from the command line.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import json
import os
import pickle
import sys
import time
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

from . import _tandem
from ._robots import robot_name, robot_of
from ._tandem import Error, Policy, Robot

__all__ = ["Sweep", "Task", "METRICS", "summary", "main"]

#: The metrics of each episode, in the order of ``tandem simulate``'s summary (the native
#: module's list; ``belief_resets``, which the summary leaves out, is kept beside them).
METRICS = tuple(name for name in _tandem._METRICS if name != "belief_resets")

#: The keys of a sweep file.
KEYS = ("scenarios", "robots", "humans", "episodes", "seeds", "horizon", "chunk")

#: Episodes per task by default: large enough that a task's overhead (shipping, a file)
#: is small next to its episodes, small enough that two workers share a sweep evenly.
DEFAULT_CHUNK = 50


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError as e:  # pragma: no cover - exercised without pyarrow only
        raise Error("tandem.sweep needs pyarrow: pip install pyarrow") from e
    return pyarrow


@dataclass(frozen=True)
class Task:
    """Episodes ``start`` .. ``start + count`` of one (scenario, robot, human, seed)."""

    scenario: str
    robot: str
    human: str
    seed: int
    start: int
    count: int
    horizon: int | None
    #: What identifies the task's inputs beyond its fields (the scenario file's text, the
    #: robot's settings): a task of another sweep with the same fields is another task.
    digest: str = field(default="", compare=False, repr=False)

    @property
    def id(self):
        """The task's file name in a dataset (without the extension)."""
        return f"{self.robot_slug}-{self.human}-s{self.seed}-e{self.start}-{self.digest[:12]}"

    @property
    def robot_slug(self):
        return "".join(c if c.isalnum() or c in "-_." else "_" for c in self.robot)


def _as_list(value, what):
    if isinstance(value, (str, dict, Robot)) or not hasattr(value, "__iter__"):
        value = [value]
    value = list(value)
    if not value:
        raise Error(f"{what} is empty: a sweep needs at least one")
    return value


def _whole(value, what, least):
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise Error(f"{what}={value!r}: must be a whole number at least {least}")
    return value


class Sweep:
    """A sweep as data: every scenario (a name or a scenario file) x every robot (a solver's
    name, a dict ``{"solver": ..., settings...}`` with an optional ``"name"``, or a
    ``tandem.Robot``) x every human (``closest-first``, ``random``, ``model``, ``fickle``,
    ``fickle:P``) x every seed, ``episodes`` episodes each (episodes 0 .. episodes - 1 of
    the seed's batch), cut off at ``horizon`` (the scenario's by default), in tasks of
    ``chunk`` episodes. ``max_memory`` bounds each solve and model (an int or "8G")."""

    def __init__(
        self,
        scenarios,
        robots,
        humans,
        episodes=100,
        seeds=(0,),
        *,
        horizon=None,
        chunk=None,
        max_memory=None,
        base=None,
    ):
        self.scenarios = [str(s) for s in _as_list(scenarios, "scenarios")]
        self.robots = _as_list(robots, "robots")
        self.humans = [str(h) for h in _as_list(humans, "humans")]
        self.episodes = _whole(episodes, "episodes", 1)
        self.seeds = [_whole(s, "a seed", 0) for s in _as_list(seeds, "seeds")]
        self.horizon = None if horizon is None else _whole(horizon, "horizon", 1)
        self.chunk = _whole(DEFAULT_CHUNK if chunk is None else chunk, "chunk", 1)
        self.max_memory = max_memory
        #: The directory relative scenario paths are read from (a sweep file's).
        self.base = Path(base) if base is not None else None
        names = [robot_name(r) for r in self.robots]
        for what, values in (("robot", names), ("scenario", self.scenarios), ("human", self.humans)):
            twice = sorted({v for v in values if values.count(v) > 1})
            if twice:
                raise Error(f"the sweep lists the {what} {twice[0]} twice (give it a name)")
        if len(set(self.seeds)) != len(self.seeds):
            raise Error("the sweep lists a seed twice")
        for r in self.robots:
            if isinstance(r, (Robot, Policy)):
                own = r.scenario if isinstance(r, Robot) else r.model.name
                if self.scenarios != [own]:
                    raise Error(
                        f"the robot {robot_name(r)} acts in {own} only: a sweep of other "
                        "scenarios names its robots by solver (a name, or a dict of settings)"
                    )
        self._robot_names = names
        self._solved = {}

    @classmethod
    def from_toml(cls, path, *, max_memory=None):
        """The sweep of a TOML file with the keys ``scenarios``, ``robots``, ``humans``,
        ``episodes``, ``seeds`` (and optionally ``horizon``, ``chunk``); scenario files are
        relative to the sweep file."""
        try:
            import tomllib
        except ImportError:  # Python < 3.11
            import tomli as tomllib
        text = _tandem._read_text(str(path), max_memory=max_memory)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise Error(f"{path}: not a valid sweep file: {e}") from None
        unknown = sorted(set(data) - set(KEYS))
        if unknown:
            raise Error(f"{path}: unknown key `{unknown[0]}` (a sweep file has {', '.join(KEYS)})")
        for key in ("scenarios", "robots", "humans"):
            if key not in data:
                raise Error(f"{path}: missing key `{key}`")
        try:
            return cls(
                data["scenarios"],
                data["robots"],
                data["humans"],
                data.get("episodes", 100),
                data.get("seeds", [0]),
                horizon=data.get("horizon"),
                chunk=data.get("chunk"),
                max_memory=max_memory,
                base=Path(path).resolve().parent,
            )._with_file(Path(path))
        except Error as e:
            raise Error(f"{path}: {e}") from None

    def _with_file(self, path):
        self._file = path
        return self

    def _path(self, scenario):
        """Where a scenario is read from: a file relative to the sweep file, or the name."""
        if self.base is not None and not Path(scenario).is_absolute():
            candidate = self.base / scenario
            if candidate.exists():
                return str(candidate)
        return scenario

    def inputs(self):
        """The files the sweep reads (its file and its scenario files): no output may be one
        of them."""
        files = [getattr(self, "_file", None)]
        files += [Path(self._path(s)) for s in self.scenarios]
        return [f for f in files if f is not None and f.exists()]

    def _scenario_key(self, scenario):
        """What a scenario puts into its tasks' digests: its file's text, or its name."""
        path = self._path(scenario)
        if Path(path).exists():
            return _tandem._read_text(path, max_memory=self.max_memory).encode()
        return scenario.encode()

    def _digest(self, scenario_key, robot_index):
        h = hashlib.sha256()
        h.update(_tandem.__version__.encode())
        h.update(scenario_key)
        robot = self.robots[robot_index]
        spec = robot if isinstance(robot, (str, dict)) else repr(robot)
        h.update(json.dumps(spec, sort_keys=True, default=str).encode())
        h.update(repr(self.horizon).encode())
        return h.hexdigest()

    def tasks(self):
        """Every task, in the table's order: scenario, robot, human, seed, episodes."""
        out = []
        for scenario in self.scenarios:
            key = self._scenario_key(scenario)  # read once, for every robot
            for r, name in enumerate(self._robot_names):
                digest = self._digest(key, r)
                for human in self.humans:
                    for seed in self.seeds:
                        for start in range(0, self.episodes, self.chunk):
                            count = min(self.chunk, self.episodes - start)
                            out.append(
                                Task(scenario, name, human, seed, start, count, self.horizon, digest)
                            )
        return out

    def robot(self, scenario, name):
        """The solved ``tandem.Robot`` of a scenario (solved once, at its first use)."""
        key = (scenario, name)
        if key not in self._solved:
            spec = self.robots[self._robot_names.index(name)]
            self._solved[key] = robot_of(self._path(scenario), spec, max_memory=self.max_memory)
        return self._solved[key]

    def missing(self, output):
        """The tasks whose results are not yet in the dataset ``output``."""
        return [t for t in self.tasks() if not _task_file(Path(output), t).exists()]

    def run(self, executor=None, *, output=None, progress=None):
        """Runs the sweep and returns its ``pyarrow.Table``, one row per episode in the
        order of ``tasks()``. ``executor``: None for every core here (threads: the episodes
        run in Rust without the GIL), an int for that many threads, a
        ``concurrent.futures.Executor``, a Dask ``distributed.Client``, ``"ray"`` (or the
        ``ray`` module; a local Ray is started if none is), or a pool with ``apply_async``
        (``multiprocessing.Pool``, ``ray.util.multiprocessing.Pool``). With ``output`` (a
        directory) each finished task is written to the Parquet dataset there at once and a
        task already there is not run again. ``progress(done, total)`` is called after each
        task. Ctrl-C stops the local workers within a step; what finished is kept."""
        pa = _pyarrow()
        tasks = self.tasks()
        #: How many tasks the sweep has (``computed`` of them were run by this call).
        self.total = len(tasks)
        out = Path(output) if output is not None else None
        results = {}
        if out is not None:
            _check_output(out, self.inputs())
            for t in tasks:
                path = _task_file(out, t)
                if path.exists():
                    results[t] = _read_task(path, t)
        todo = [t for t in tasks if t not in results]
        self.computed = len(todo)
        if todo:
            backend = _backend(executor)
            try:
                for task, columns in backend.run(self, todo):
                    table = _task_table(task, columns, self.robot(task.scenario, task.robot))
                    if out is not None:
                        _write_task(out, task, table)
                    results[task] = table
                    if progress is not None:
                        progress(len(results), len(tasks))
            finally:
                backend.close()
        return pa.concat_tables([results[t] for t in tasks])

    def summary(self, table):
        """``summary(table)``: means and 95% intervals of each group."""
        return summary(table)

    def __repr__(self):
        return (
            f"Sweep(scenarios={self.scenarios!r}, robots={self._robot_names!r}, "
            f"humans={self.humans!r}, episodes={self.episodes}, seeds={self.seeds!r})"
        )


def _run_task(robot, human, seed, start, count, horizon, cancel=None):
    """A task, where it runs: the episodes' metrics as numpy columns."""
    return robot.episodes(
        human, seed=seed, start=start, count=count, horizon=horizon, cancel=cancel
    )


def _run_pickled(blob, human, seed, start, count, horizon):
    """A task given its robot as a pickle (made once in the driver, so that a task carries
    it whole: the cluster can always run it again, wherever; a process unpickles a robot it
    has seen without rebuilding it)."""
    return _run_task(pickle.loads(blob), human, seed, start, count, horizon)


def _task_table(task, columns, robot):
    pa = _pyarrow()
    n = len(columns["episode"])
    if n != task.count:
        raise Error(f"task {task.id} returned {n} episodes, not {task.count}")
    horizon = task.horizon if task.horizon is not None else robot.horizon
    data = {
        "scenario": pa.array([task.scenario] * n, pa.string()),
        "robot": pa.array([task.robot] * n, pa.string()),
        "solver": pa.array([robot.solver] * n, pa.string()),
        "human": pa.array([task.human] * n, pa.string()),
        "seed": pa.array([task.seed] * n, pa.uint64()),
        "episode": pa.array(columns["episode"], pa.uint64()),
        "horizon": pa.array([horizon] * n, pa.uint32()),
    }
    for name in (*METRICS, "belief_resets"):
        data[name] = pa.array(columns[name])
    tp = columns.get("type_posterior")
    data["type_posterior"] = pa.array(
        [None] * n if tp is None else tp, pa.float64()
    )
    return pa.table(data)


def _partition(task):
    return "scenario=" + urllib.parse.quote(task.scenario, safe="")


def _task_file(out, task):
    return out / _partition(task) / f"{task.id}.parquet"


def _check_output(out, inputs):
    """Refuses an output that is not a directory or that is one of the sweep's inputs; makes
    the directory if it is new."""
    if out.exists() or out.is_symlink():
        for f in inputs:
            try:
                if os.path.samefile(out, f):
                    raise Error(f"{out} is one of the sweep's inputs: choose another output")
            except FileNotFoundError:
                pass
        if not out.is_dir():
            raise Error(f"{out}: the output of a sweep is a directory, and this is not one")
        # The mode's write bits, not access(2): root may write anywhere, but a directory the
        # user made read-only is not one to add files to.
        if not os.stat(out).st_mode & 0o222 or not os.access(out, os.W_OK | os.X_OK):
            raise Error(f"{out}: permission denied (the dataset's directory is not writable)")
    else:
        try:
            out.mkdir(parents=True)
        except OSError as e:
            raise Error(f"cannot create the output directory {out}: {e.strerror}") from None


def _write_task(out, task, table):
    """Writes a task's rows (without the scenario, which the directory names) to a new file,
    through a temporary file that the dataset's readers skip; an existing file is kept."""
    pq = _pyarrow().parquet
    final = _task_file(out, task)
    final.parent.mkdir(exist_ok=True)
    tmp = final.parent / f".{final.name}.{os.getpid()}.tmp"
    try:
        pq.write_table(table.drop_columns(["scenario"]), tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        try:
            os.link(tmp, final)
        except FileExistsError:
            pass  # another run of the same sweep wrote the same task: keep its file
    except OSError as e:
        raise Error(f"cannot write {final}: {e.strerror}") from None
    finally:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass


def _read_task(path, task):
    pa = _pyarrow()
    try:
        table = pa.parquet.read_table(path)
    except (OSError, pa.ArrowException) as e:
        raise Error(f"{path}: not a task of this sweep ({e}); move it away to run the task again") from None
    if table.num_rows != task.count or "episode" not in table.column_names:
        raise Error(f"{path}: not a task of this sweep (its rows differ); move it away")
    return table.add_column(0, "scenario", pa.array([task.scenario] * table.num_rows, pa.string()))


# -- where tasks run ------------------------------------------------------------------------


class _Threads:
    """Every task on this machine's threads (the episodes run without the GIL)."""

    def __init__(self, workers):
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers)
        self.cancel = _tandem._Cancel()

    def run(self, sweep, tasks):
        futures = {
            self.pool.submit(
                _run_task, sweep.robot(t.scenario, t.robot), t.human, t.seed, t.start, t.count,
                t.horizon, self.cancel,
            ): t
            for t in tasks
        }
        try:
            for f in concurrent.futures.as_completed(futures):
                yield futures[f], f.result()
        except BaseException:
            self.cancel.set()
            for f in futures:
                f.cancel()
            raise

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class _Futures:
    """Any ``concurrent.futures.Executor``: robots pickled with each task."""

    def __init__(self, executor):
        self.executor = executor

    def run(self, sweep, tasks):
        blobs = _blobs(sweep, tasks)
        futures = {
            self.executor.submit(
                _run_pickled, blobs[(t.scenario, t.robot)], t.human, t.seed, t.start, t.count,
                t.horizon,
            ): t
            for t in tasks
        }
        try:
            for f in concurrent.futures.as_completed(futures):
                yield futures[f], f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise

    def close(self):
        pass


class _Dask:
    """A Dask ``distributed.Client``: each robot's pickle goes to the cluster once, as a task
    that unpickles it, which every task of the robot depends on; the robot then moves
    between workers as data, and if the workers that hold it die the scheduler runs that
    task again from its pickle (scattered data would die with its worker), and the tasks
    lost with a worker too."""

    def __init__(self, client):
        self.client = client

    def run(self, sweep, tasks):
        import distributed

        robots = {}
        futures = {}
        for t in tasks:
            key = (t.scenario, t.robot)
            if key not in robots:
                blob = pickle.dumps(sweep.robot(t.scenario, t.robot))
                robots[key] = self.client.submit(
                    pickle.loads, blob, key=f"tandem-robot-{_partition(t)}-{t.id}", retries=3
                )
            f = self.client.submit(
                _run_task, robots[key], t.human, t.seed, t.start, t.count, t.horizon,
                key=f"tandem-{_partition(t)}-{t.id}", retries=3,
            )
            futures[f] = t
        try:
            # Results come in batches (a `result()` per future is a round trip each).
            for f, columns in distributed.as_completed(list(futures), with_results=True):
                yield futures.pop(f), columns
        except BaseException:
            self.client.cancel(list(futures) + list(robots.values()))
            raise

    def close(self):
        pass


class _Ray:
    """Ray: each robot put in the object store once, a remote task of one CPU per task."""

    def __init__(self):
        import ray

        if not ray.is_initialized():
            ray.init()
        self.ray = ray
        self.remote = ray.remote(num_cpus=1, max_retries=3)(_run_task)

    def run(self, sweep, tasks):
        ray = self.ray
        refs = {}
        pending = {}
        for t in tasks:
            key = (t.scenario, t.robot)
            if key not in refs:
                refs[key] = ray.put(sweep.robot(t.scenario, t.robot))
            pending[self.remote.remote(refs[key], t.human, t.seed, t.start, t.count, t.horizon)] = t
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    yield pending.pop(ref), ray.get(ref)
        except BaseException:
            for ref in pending:
                ray.cancel(ref)
            raise

    def close(self):
        pass


class _Pool:
    """A pool with ``apply_async`` (``multiprocessing.Pool``, ``ray.util.multiprocessing``)."""

    def __init__(self, pool):
        self.pool = pool

    def run(self, sweep, tasks):
        blobs = _blobs(sweep, tasks)
        pending = [
            (
                self.pool.apply_async(
                    _run_pickled,
                    (blobs[(t.scenario, t.robot)], t.human, t.seed, t.start, t.count, t.horizon),
                ),
                t,
            )
            for t in tasks
        ]
        while pending:
            still = []
            for result, t in pending:
                if result.ready():
                    yield t, result.get()
                else:
                    still.append((result, t))
            if len(still) == len(pending):
                time.sleep(0.01)
            pending = still

    def close(self):
        pass


def _blobs(sweep, tasks):
    """Each robot of the tasks, pickled once."""
    out = {}
    for t in tasks:
        key = (t.scenario, t.robot)
        if key not in out:
            out[key] = pickle.dumps(sweep.robot(t.scenario, t.robot))
    return out


def _backend(executor):
    if executor is None:
        return _Threads(os.cpu_count() or 1)
    if isinstance(executor, bool):
        raise Error("executor=True: give None, a number of threads or an executor")
    if isinstance(executor, int):
        if executor < 1:
            raise Error(f"executor={executor}: a number of threads is at least 1")
        return _Threads(executor)
    module = type(executor).__module__ or ""
    if executor == "ray" or getattr(executor, "__name__", None) == "ray":
        return _Ray()
    if module.startswith("distributed") and hasattr(executor, "scatter"):
        return _Dask(executor)
    if isinstance(executor, concurrent.futures.Executor):
        return _Futures(executor)
    if hasattr(executor, "apply_async"):
        return _Pool(executor)
    if hasattr(executor, "submit"):
        return _Futures(executor)
    raise Error(
        f"executor={executor!r}: give None, a number of threads, a concurrent.futures.Executor, "
        "a Dask distributed.Client, 'ray', or a pool with apply_async"
    )


# -- summaries ------------------------------------------------------------------------------


def summary(table, by=("scenario", "robot", "human", "seed")):
    """Each group's episodes (in episode order) summarised as ``tandem simulate`` summarises
    a batch: one row per (group, metric) with ``episodes``, ``mean``, ``std``,
    ``ci95_low`` and ``ci95_high``, equal to the last bit to ``tandem simulate --seed S
    --episodes N``'s for the same seed (metrics in its order; ``type_posterior`` too where
    the human is one of the model's types)."""
    pa = _pyarrow()
    by = list(by)
    columns = {name: table.column(name).to_pylist() for name in table.column_names}
    groups = {}
    for i in range(table.num_rows):
        groups.setdefault(tuple(columns[k][i] for k in by), []).append(i)
    rows = {k: [] for k in (*by, "episodes", "metric", "mean", "std", "ci95_low", "ci95_high")}
    for key, idx in groups.items():
        idx.sort(key=lambda i: columns["episode"][i])
        metrics = list(METRICS)
        if any(columns["type_posterior"][i] is not None for i in idx):
            metrics.append("type_posterior")
        for metric in metrics:
            values = [float(columns[metric][i]) for i in idx]
            mean, std, low, high = _tandem._stat(values)
            for k, v in zip(by, key):
                rows[k].append(v)
            rows["episodes"].append(len(idx))
            rows["metric"].append(metric)
            rows["mean"].append(mean)
            rows["std"].append(std)
            rows["ci95_low"].append(low)
            rows["ci95_high"].append(high)
    return pa.table(rows)


# -- the command line -----------------------------------------------------------------------


def _parser():
    p = argparse.ArgumentParser(
        prog="tandem sweep",
        description="Runs a sweep file (scenarios x robots x humans x seeds) and prints the "
        "summary; with -o, writes one row per episode to a Parquet dataset there, "
        "partitioned by scenario, and resumes it.",
    )
    p.add_argument("file", help="the sweep file (TOML)")
    p.add_argument("-o", "--output", help="the dataset's directory (resumed if it exists)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="threads on this machine [default: every core]")
    where.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler's address")
    where.add_argument("--ray", action="store_true", help="on Ray (RAY_ADDRESS, or a local Ray)")
    p.add_argument("--max-memory", help="the most a model or a solve may take [default: 8G]")
    p.add_argument("--json", action="store_true", help="the summary as JSON lines")
    return p


def main(argv=None):
    """``python -m tandem.sweep``: exit code 0, 1 on a failure, 2 on a usage error, 130 on
    Ctrl-C (what finished is in the dataset)."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        memory = args.max_memory
        if memory is not None and memory.isdigit():
            memory = int(memory)
        sweep = Sweep.from_toml(args.file, max_memory=memory)
        executor = args.workers
        client = None
        if args.dask:
            import distributed

            client = executor = distributed.Client(args.dask)
        elif args.ray:
            executor = "ray"
        try:

            def progress(done, n):
                print(f"task {done} of {n}", file=sys.stderr, flush=True)

            table = sweep.run(executor, output=args.output, progress=progress)
        finally:
            if client is not None:
                client.close()
        s = summary(table)
        rows = s.to_pylist()
        if args.json:
            for row in rows:
                print(json.dumps(row))
        else:
            print(
                f"{len(sweep.scenarios)} scenarios x {len(sweep.robots)} robots x "
                f"{len(sweep.humans)} humans x {len(sweep.seeds)} seeds x {sweep.episodes} "
                f"episodes: {table.num_rows} rows, {sweep.computed} of {sweep.total} tasks computed"
                + (f", dataset {args.output}" if args.output else "")
            )
            header = ("scenario", "robot", "human", "seed", "metric", "mean", "95% interval")
            lines = [header] + [
                (
                    r["scenario"], r["robot"], r["human"], str(r["seed"]), r["metric"],
                    f"{r['mean']:.4f}", f"[{r['ci95_low']:.4f}, {r['ci95_high']:.4f}]",
                )
                for r in rows
                if r["metric"] in ("discounted_return", "steps", "conflicts", "completed")
            ]
            widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
            for line in lines:
                print("  ".join(c.ljust(w) for c, w in zip(line, widths)).rstrip())
        return 0
    except Error as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the finished tasks are in the dataset", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
