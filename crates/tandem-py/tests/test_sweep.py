"""tandem.sweep: a sweep of 2 scenarios x 3 robots x 2 humans x 200 episodes gives the same
table locally, on a Dask LocalCluster of two worker processes (one of them killed mid-sweep
too) and on a local Ray of two CPUs; a rerun after an interruption computes only what is
missing; the summary is `tandem simulate`'s; the dataset reads back; `tandem sweep` runs a
sweep file."""

import json
import os
import signal
import subprocess
import sys

import pytest

from conftest import TYPED, require, run_cli

pa = require("pyarrow")
require("pyarrow.dataset")
distributed = require("distributed")
ray = require("ray")

import tandem  # noqa: E402
from tandem.sweep import METRICS, Sweep, summary  # noqa: E402


SWEEP_FILE = """
scenarios = ["paper", "typed.toml"]
robots = ["qmdp", "mmdp", "greedy"]
humans = ["closest-first", "random"]
episodes = 200
seeds = [0]
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "typed.toml").write_text(TYPED)
    (d / "sweep.toml").write_text(SWEEP_FILE)
    return d / "sweep.toml"


@pytest.fixture(scope="module")
def sweep(sweep_file):
    return Sweep.from_toml(sweep_file)


@pytest.fixture(scope="module")
def local(sweep):
    return sweep.run()


def test_the_table_has_a_row_per_episode_with_every_parameter_and_metric(sweep, local):
    assert len(sweep.tasks()) == 2 * 3 * 2 * 4
    assert local.num_rows == 2 * 3 * 2 * 200
    assert local.column_names[:7] == [
        "scenario", "robot", "solver", "human", "seed", "episode", "horizon",
    ]
    assert set(METRICS) | {"belief_resets", "type_posterior"} <= set(local.column_names)
    first = local.slice(0, 1).to_pylist()[0]
    assert (first["scenario"], first["robot"], first["human"], first["episode"]) == (
        "paper", "qmdp", "closest-first", 0,
    )
    typed = local.filter(pa.compute.equal(local["scenario"], "typed.toml"))
    closest = typed.filter(pa.compute.equal(typed["human"], "closest-first"))
    # The typed scenario knows the true type of closest-first; paper has one type.
    assert closest["type_posterior"].null_count == 0
    assert local.filter(pa.compute.equal(local["scenario"], "paper"))["type_posterior"].null_count == 1200


def test_the_summary_is_tandem_simulates(local, paper, cli, cli_solve):
    s = summary(local).to_pylist()
    rows = {(r["scenario"], r["robot"], r["human"], r["metric"]): r for r in s}
    policy = tandem.solve(paper, "qmdp")
    sim = tandem.simulate(paper, policy, human="random", episodes=200, seed=0)
    for name, metric in sim.metrics.items():
        row = rows[("paper", "qmdp", "random", name)]
        assert (row["mean"], row["std"], (row["ci95_low"], row["ci95_high"])) == (
            metric.mean, metric.std, metric.ci95,
        ), name
    path, _ = cli_solve("paper", "mmdp")
    out = run_cli(
        cli, "simulate", "paper", "--policy", str(path), "--human", "closest-first",
        "--episodes", "200", "--seed", "0",
    )
    for name, metric in out["metrics"].items():
        row = rows[("paper", "mmdp", "closest-first", name)]
        assert [row["mean"], row["std"], [row["ci95_low"], row["ci95_high"]]] == [
            metric["mean"], metric["std"], metric["ci95"],
        ], name


def test_the_same_table_on_a_dask_cluster_of_two_processes(sweep, local):
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert sweep.run(client).equals(local)


def test_a_dask_worker_killed_mid_sweep_changes_nothing(sweep, local):
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_one(done, total):
            if done == 3 and not killed:
                killed.append(pids[0])
                os.kill(pids[0], signal.SIGKILL)

        table = sweep.run(client, progress=kill_one)
        assert killed
        assert table.equals(local)


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_the_same_table_on_a_local_ray_of_two_cpus(sweep, local, local_ray):
    assert sweep.run("ray").equals(local)


def test_the_same_table_on_two_threads_and_in_two_processes(sweep, local):
    import concurrent.futures

    assert sweep.run(2).equals(local)
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        assert sweep.run(pool).equals(local)


def small_sweep():
    return Sweep(["paper"], ["qmdp", "greedy"], ["random"], episodes=40, chunk=10)


def test_the_same_table_on_pools_of_multiprocessing_and_of_ray_util(local_ray):
    import multiprocessing

    from ray.util.multiprocessing import Pool as RayPool

    sweep = small_sweep()
    reference = sweep.run(1)
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        assert sweep.run(pool).equals(reference)
    with RayPool(processes=2) as pool:
        assert sweep.run(pool).equals(reference)


def test_ctrl_c_stops_tandem_sweep_keeping_the_finished_tasks(tmp_path):
    (tmp_path / "long.toml").write_text(
        'scenarios = ["paper"]\nrobots = [{solver = "online", simulations = 300}]\n'
        'humans = ["random"]\nepisodes = 400\nchunk = 2\n'
    )
    out = tmp_path / "out"
    run = subprocess.Popen(
        [sys.executable, "-m", "tandem.sweep", str(tmp_path / "long.toml"), "-o", str(out),
         "--workers", "2"],
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )
    try:
        for line in run.stderr:
            if line.startswith("task 2 of"):
                break
        run.send_signal(signal.SIGINT)
        _, stderr = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 130, stderr
    assert "interrupted: the finished tasks are in the dataset" in stderr
    done = len(list(out.rglob("*.parquet")))
    assert 2 <= done < 200
    assert not list(out.rglob(".*"))
    assert len(Sweep.from_toml(tmp_path / "long.toml").missing(out)) == 200 - done


def test_a_rerun_after_an_interruption_computes_only_what_is_missing(sweep, local, tmp_path):
    out = tmp_path / "results"

    def stop_after_five(done, total):
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run(1, output=out, progress=stop_after_five)
    files = sorted(out.rglob("*.parquet"))
    assert len(files) == 5
    assert not list(out.rglob(".*"))  # no temporary file left behind
    missing = sweep.missing(out)
    assert len(missing) == len(sweep.tasks()) - 5
    before = {f: f.stat().st_mtime_ns for f in files}
    table = sweep.run(output=out)
    assert sweep.computed == len(missing)
    assert table.equals(local)
    assert {f: f.stat().st_mtime_ns for f in files} == before  # kept, not rewritten
    assert sweep.missing(out) == []
    again = sweep.run(output=out)
    assert sweep.computed == 0 and again.equals(local)


def test_the_dataset_reads_back_partitioned_by_scenario(sweep, local, tmp_path):
    import pyarrow.dataset as ds

    out = tmp_path / "data"
    sweep.run(output=out)
    assert sorted(p.name for p in out.iterdir()) == ["scenario=paper", "scenario=typed.toml"]
    table = ds.dataset(out, format="parquet", partitioning="hive").to_table()
    keys = [("scenario", "ascending"), ("robot", "ascending"), ("human", "ascending"),
            ("episode", "ascending")]
    got = table.select(local.column_names).sort_by(keys)
    assert got.equals(local.sort_by(keys))


def test_outputs_that_are_not_new_directories_of_outputs_are_refused(sweep, sweep_file, tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("mine")
    with pytest.raises(tandem.Error, match="is a directory, and this is not one"):
        sweep.run(output=a_file)
    assert a_file.read_text() == "mine"
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(tandem.Error, match="not one"):
        sweep.run(output=fifo)
    for own in (sweep_file, sweep_file.parent / "typed.toml"):
        link = tmp_path / f"link-to-{own.name}"
        link.symlink_to(own)
        for output in (own, link):
            with pytest.raises(tandem.Error, match="is one of the sweep's inputs"):
                sweep.run(output=output)
    assert sweep_file.read_text() == SWEEP_FILE
    read_only = tmp_path / "read-only"
    read_only.mkdir()
    read_only.chmod(0o555)
    with pytest.raises(tandem.Error, match="permission denied"):
        sweep.run(output=read_only)


def test_bad_sweeps_are_tandem_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('scenarios = ["paper"]\nrobots = ["qmdp"]\nhumans = ["random"]\nepisode = 3\n')
    with pytest.raises(tandem.Error, match="unknown key `episode`"):
        Sweep.from_toml(bad)
    with pytest.raises(tandem.Error, match="no such file"):
        Sweep.from_toml(tmp_path / "missing.toml")
    with pytest.raises(tandem.Error, match="episodes=0"):
        Sweep(["paper"], ["qmdp"], ["random"], episodes=0)
    with pytest.raises(tandem.Error, match="twice"):
        Sweep(["paper"], ["qmdp", "qmdp"], ["random"])
    with pytest.raises(tandem.Error, match="unknown setting simulatons="):
        Sweep(["paper"], [{"solver": "online", "simulatons": 3}], ["random"], episodes=1).run()
    with pytest.raises(tandem.Error, match="human="):
        Sweep(["paper"], ["greedy"], ["nobody"], episodes=1).run()
    robot = tandem.Robot("paper", "greedy")
    with pytest.raises(tandem.Error, match="acts in paper only"):
        Sweep(["paper", "grid-3"], [robot], ["random"])
    assert Sweep(["paper"], [robot], ["random"], episodes=2).run(1).num_rows == 2


def test_tandem_sweep_runs_a_sweep_file(cli, tmp_path):
    (tmp_path / "s.toml").write_text(
        'scenarios = ["paper"]\nrobots = ["greedy", {solver = "online", simulations = 20}]\n'
        'humans = ["random"]\nepisodes = 6\nchunk = 4\n'
    )
    env = dict(os.environ, TANDEM_PYTHON=sys.executable)
    run = subprocess.run(
        [cli, "sweep", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "--json"],
        capture_output=True, text=True, env=env,
    )
    assert run.returncode == 0, run.stderr
    rows = [json.loads(line) for line in run.stdout.splitlines()]
    assert {r["robot"] for r in rows} == {"greedy", "online(simulations=20)"}
    assert len(list((tmp_path / "out" / "scenario=paper").glob("*.parquet"))) == 4
    table = Sweep.from_toml(tmp_path / "s.toml").run(output=tmp_path / "out")
    assert summary(table).to_pylist() == rows
    missing = subprocess.run(
        [cli, "sweep", str(tmp_path / "s.toml")],
        capture_output=True, text=True, env=dict(os.environ, TANDEM_PYTHON="/nonexistent/python"),
    )
    assert missing.returncode == 1
    assert "cannot run /nonexistent/python" in missing.stderr
    assert "pip install ./crates/tandem-py" in missing.stderr
