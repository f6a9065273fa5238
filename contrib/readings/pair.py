"""One paired difference between any two planners' committed trials, wherever they ran: A − B of
the last-20% mean return over planned episodes, per seed both finished, its mean and 95% t
interval. For the comparisons no report table holds, e.g. iCEM (which clips to the action bounds)
against the clipped-CEM reading's CEM rather than its base's unclipped one:

    .venv/bin/python contrib/readings/pair.py results/halfcheetah_run-2core-clip:cem results/halfcheetah_run-2core:cem
    .venv/bin/python contrib/readings/pair.py results/baselines_halfcheetah_run-2core:icem results/halfcheetah_run-2core-clip:cem  # once run

A and B are `<results directory>:<planner label>`; the environment is the one both directories
hold (or `<results directory>:<planner label>:<env>`). Pairing by seed is valid across manifests
because environment resets and seed episodes are keyed on (seed, environment).

Run it with the project's `.venv` (its pinned scipy gives the t quantile, as reading_numbers.py says).
"""
import sys

from reading_numbers import interval, last20, planner_spec, trials


def planner_trials(spec):
    """{env: {seed: planned rows}} of one `<dir>:<planner>[:<env>]`."""
    root, planner, env = planner_spec(spec)
    found = {e: seeds for (e, p), seeds in trials(root).items() if p == planner and env in (None, e)}
    if not found:
        sys.exit(f"{spec}: no finished trial of planner {planner!r} under {root}")
    return found


def main(a, b):
    ours, theirs = planner_trials(a), planner_trials(b)
    envs = sorted(set(ours) & set(theirs))
    if not envs:
        sys.exit(f"{a} ({', '.join(sorted(ours))}) and {b} ({', '.join(sorted(theirs))}) share no environment")
    for env in envs:
        seeds = sorted(set(ours[env]) & set(theirs[env]))
        if not seeds:
            sys.exit(f"{env}: {a} and {b} share no finished seed")
        diffs = [last20(ours[env][s]) - last20(theirs[env][s]) for s in seeds]
        m, lo, hi = interval(diffs)
        ci = "" if lo is None else f" [{lo:.1f}, {hi:.1f}]"
        print(f"{env}: {a} − {b}, last-20% return per seed (seeds {seeds}) " + ", ".join(f"{d:.1f}" for d in diffs) + f"; mean {m:.1f}{ci} (n = {len(seeds)})")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
