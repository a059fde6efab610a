"""Timing of tandem in the Python research stack against issue 27's targets (a script, not a
test: run it on an idle machine, in an environment where the package and the stack are
installed):

    python crates/tandem-py/benches/stack.py

- steps per second through ``env.step`` on ``paper`` with a random robot (actions drawn
  beforehand with numpy) against closest-first, on one core: through ``tandem.env.make``
  (the environment itself; target at least 200,000/s) and through ``gymnasium.make``
  (with Gymnasium's checking wrappers);
- a sweep's speed-up from 1 to 2 workers (target at least 1.8x), on local threads and on a
  Dask LocalCluster of 1 and 2 worker processes: tasks of online planning (tenths of a
  second each), and tasks of QMDP's episodes (a tenth of a millisecond each), where the
  overhead shows;
- the per-task overhead of a sweep: the same episodes as tasks of one episode each, against
  one ``Robot.episodes`` call that runs them all.

The machine is shared: run it more than once and quote the best.
"""

import argparse
import os
import time

import numpy as np

import tandem
import tandem.env
from tandem.sweep import Sweep


def steps_per_second(env, steps):
    actions = np.random.default_rng(0).integers(0, 5, size=steps)
    env.reset(seed=0)
    step, reset = env.step, env.reset
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    return steps / (time.perf_counter() - start)


def env_figures(steps, repeat):
    own = max(steps_per_second(tandem.env.make("paper", human="closest-first"), steps)
              for _ in range(repeat))
    import gymnasium

    wrapped = gymnasium.make(tandem.env.ENV_ID, scenario="paper", human="closest-first")
    gym = max(steps_per_second(wrapped, steps) for _ in range(repeat))
    belief = max(steps_per_second(
        tandem.env.make("paper", human="closest-first", belief=True), steps) for _ in range(repeat))
    big = max(steps_per_second(tandem.env.make("grid-10-k8", human="closest-first"), steps)
              for _ in range(repeat))
    print(f"env.step, paper, random robot, closest-first: {own:,.0f} steps/s (target 200,000); "
          f"with belief=True {belief:,.0f}/s; through gymnasium.make's wrappers {gym:,.0f}/s; "
          f"grid-10-k8 (generative) {big:,.0f}/s")


def timed(run):
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def speedup(sweep, label, repeat):
    sweep.robot(sweep.scenarios[0], sweep._robot_names[0])  # solved once, outside the timings
    one = min(timed(lambda: sweep.run(1)) for _ in range(repeat))
    two = min(timed(lambda: sweep.run(2)) for _ in range(repeat))
    print(f"sweep {label} ({len(sweep.tasks())} tasks) on threads: 1 worker {one:.2f} s, "
          f"2 workers {two:.2f} s: {one / two:.2f}x (target 1.8x)")
    import distributed

    times = {}
    for n in (1, 2):
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            sweep.run(client)  # warm: each worker unpickles the robot once
            times[n] = min(timed(lambda: sweep.run(client)) for _ in range(repeat))
    print(f"  on Dask worker processes: 1 worker {times[1]:.2f} s, 2 workers {times[2]:.2f} s: "
          f"{times[1] / times[2]:.2f}x")


def sweep_figures(episodes, repeat):
    # Tasks of real work (online planning, a few tenths of a second each), then tasks of
    # almost none (QMDP's episodes take 0.1 ms), where the per-task overhead shows.
    online = {"solver": "online", "simulations": 200}
    speedup(Sweep(["paper"], [online], ["random"], episodes=40, chunk=2),
            "of 40 episodes of online(simulations=200) on paper against random", repeat)
    speedup(Sweep(["paper"], ["qmdp"], ["random"], episodes=episodes, chunk=25),
            f"of {episodes} episodes of qmdp on paper against random", repeat)


def overhead_figures(tasks, repeat):
    robot = tandem.Robot("paper", "qmdp")
    direct = min(timed(lambda: robot.episodes("random", count=tasks)) for _ in range(repeat))
    sweep = Sweep(["paper"], [robot], ["random"], episodes=tasks, chunk=1)
    local = min(timed(lambda: sweep.run(1)) for _ in range(repeat))
    print(f"per-task overhead, {tasks} tasks of one episode: threads "
          f"{(local - direct) / tasks * 1e3:.2f} ms a task (the episodes alone "
          f"{direct / tasks * 1e3:.2f} ms each)", end="")
    import distributed

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        sweep.run(client)
        dask = min(timed(lambda: sweep.run(client)) for _ in range(repeat))
    print(f"; Dask (one worker process) {(dask - direct) / tasks * 1e3:.2f} ms a task")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--episodes", type=int, default=4000)
    parser.add_argument("--tasks", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; tandem {tandem.__version__}")
    env_figures(args.steps, args.repeat)
    sweep_figures(args.episodes, args.repeat)
    overhead_figures(args.tasks, args.repeat)


if __name__ == "__main__":
    main()
