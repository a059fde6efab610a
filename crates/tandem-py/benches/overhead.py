"""Timing of the Python package against its targets (a script, not a test: run it on an idle
machine, in an environment where the package is installed):

    cargo bench -p tandem-py --bench solve_paper     # the Rust side, first
    python crates/tandem-py/benches/overhead.py

- the overhead of one ``Policy.action`` call from Python on Tiger (target: at most 5 µs);
- ``tandem.solve`` on ``paper`` from Python against the same solve from Rust (criterion's
  median of ``benches/solve_paper.rs``; target: within 5%).

The machine is shared: run both close together, and more than once.
"""

import argparse
import json
import os
import statistics
import sys
import time
import timeit
from pathlib import Path

import tandem

REPO = Path(__file__).resolve().parents[3]


def shared(file):
    base = os.environ.get("TANDEM_SHARED_POMDP") or REPO.parent / "shared" / "pomdp"
    return Path(base) / file


def action_overhead():
    tiger = tandem.load(str(shared("tiger.95.POMDP")))
    policy = tandem.solve(tiger, "qmdp")
    b = tiger.initial_belief()
    n = 200_000
    # The floor: a call of a method of a native object that does nothing but return.
    floor = min(timeit.repeat(lambda: b.x, number=n, repeat=7)) / n
    per_call = min(timeit.repeat(lambda: policy.action(b), number=n, repeat=7)) / n
    print(f"Policy.action on Tiger (QMDP): {per_call * 1e6:.3f} µs a call "
          f"(an attribute read of a Belief: {floor * 1e6:.3f} µs); target ≤ 5 µs")
    return per_call


def rust_median():
    """The median of `cargo bench -p tandem-py --bench solve_paper`, in seconds, from
    criterion's own record of its last run."""
    estimates = REPO / "target" / "criterion" / "rust" / "solve_paper_qmdp" / "new" / "estimates.json"
    if not estimates.exists():
        sys.exit(f"{estimates} is missing: run cargo bench -p tandem-py --bench solve_paper first")
    return json.loads(estimates.read_text())["median"]["point_estimate"] / 1e9


def solve_paper(runs):
    paper = tandem.load("paper")
    tandem.solve(paper, "qmdp")  # warm-up
    wall, inside = [], []
    for _ in range(runs):
        start = time.perf_counter()
        policy = tandem.solve(paper, "qmdp")
        wall.append(time.perf_counter() - start)
        inside.append(policy.report.seconds)
    py, own = statistics.median(wall), statistics.median(inside)
    rs = rust_median()
    print(f"solve(paper, qmdp): Python {py * 1e3:.1f} ms wall, median of {runs} (the solver's "
          f"own clock: {own * 1e3:.1f} ms); Rust (criterion median) {rs * 1e3:.1f} ms: "
          f"{100 * (py / rs - 1):+.1f}%; target within 5%")
    return py, rs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    args = parser.parse_args()
    action_overhead()
    solve_paper(args.runs)


if __name__ == "__main__":
    main()
