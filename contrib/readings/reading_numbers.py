"""The numbers experiments/explanations.md quotes for a reading, re-derived from the committed
CSVs (results/<manifest>/<env>/<planner>/seed-<k>.csv): per planner and seed, the last-20% mean
return over the planned episodes and the means over planned episodes of the diagnostics columns
(experiments/README.md lists them); then, per planner the reading and its base both ran, the
paired differences reading − base per seed, their mean and 95% t interval. On Sparse Mountain
Car, the report's success figures too (its planned episodes split into an early half, the first
⌈P/2⌉, and a late one; a miss counts the episode's 500 raw steps) and the mean steps over every
planned episode, each paired as well.

    .venv/bin/python contrib/readings/reading_numbers.py results/halfcheetah_run-2core-sims100 results/halfcheetah_run-2core

Run it with the project's `.venv` (`make smoke` or `make test` makes it): the t quantile comes from
its pinned scipy (tests/fixtures/requirements.txt), exact for any number of seeds, as the report's.
"""
import csv
import json
import math
import os
import statistics
import sys

from scipy import stats

DIAGNOSTICS = ["sigma0", "mu0_distance", "off_mean_fraction", "child_action_std", "child_q_std", "tree_nodes", "tree_depth",
               "model_evals", "model_error"]


def finished(trial_dir, seed):
    """Whether seed-<k>.json records the trial complete (as the report reads it: a running,
    interrupted or failed trial is left out)."""
    try:
        with open(os.path.join(trial_dir, f"seed-{seed}.json")) as f:
            return json.load(f).get("status") == "complete"
    except FileNotFoundError:
        return False


def trials(root):
    """{(env, planner): {seed: planned rows}} of every finished trial."""
    out = {}
    for env in sorted(os.listdir(root)):
        env_dir = os.path.join(root, env)
        if not os.path.isdir(env_dir):
            continue
        for planner in sorted(os.listdir(env_dir)):
            d = os.path.join(env_dir, planner)
            for name in sorted(os.listdir(d)):
                if name.startswith("seed-") and name.endswith(".csv"):
                    seed = int(name[5:-4])
                    if not finished(d, seed):
                        continue
                    with open(os.path.join(d, name)) as f:
                        rows = [r for r in csv.DictReader(f) if r["phase"] == "plan"]
                    out.setdefault((env, planner), {})[seed] = rows
    return out


def planner_spec(spec):
    """(results directory, planner label, env or None) of `<dir>:<planner>[:<env>]`."""
    root, planner, *env = spec.split(":")
    if not os.path.isdir(root):
        sys.exit(f"{spec}: no results directory {root}")
    return root, planner, env[0] if env else None


def last20(rows):
    k = max(1, math.ceil(0.2 * len(rows)))
    return statistics.fmean(float(r["return"]) for r in rows[-k:])


def success(rows):
    """{figure: value} of one Sparse Mountain Car trial's planned rows (none elsewhere), as the
    report's success table reads them."""
    if not rows or "reached_goal" not in rows[0] or not rows[0]["reached_goal"]:
        return {}
    early, late = rows[: (len(rows) + 1) // 2], rows[(len(rows) + 1) // 2 :]
    rate = lambda part: statistics.fmean(float(r["reached_goal"]) for r in part)
    steps = lambda part: statistics.fmean(float(r["steps"]) for r in part)
    return {"early success rate": rate(early), "late success rate": rate(late),
            "late mean steps (500 when missed)": steps(late), "mean steps, every planned episode": steps(rows)}


def mean_of(rows, column):
    values = [float(r[column]) for r in rows if r.get(column, "") != ""]
    return statistics.fmean(values) if values else None


def interval(diffs):
    m = statistics.fmean(diffs)
    if len(diffs) < 2:
        return m, None, None
    # Student's t, its exact 97.5% quantile at n − 1 degrees of freedom, as the report's intervals.
    half = stats.t.ppf(0.975, len(diffs) - 1) * statistics.stdev(diffs) / math.sqrt(len(diffs))
    return m, m - half, m + half


def show(root):
    print(f"## {root}")
    for (env, planner), seeds in trials(root).items():
        print(f"{env} / {planner} (seeds {sorted(seeds)}): last-20% return " + ", ".join(f"{last20(seeds[s]):.1f}" for s in sorted(seeds)))
        for column in DIAGNOSTICS:
            values = [mean_of(seeds[s], column) for s in sorted(seeds)]
            if any(v is not None for v in values):
                print(f"    {column}: " + ", ".join("-" if v is None else f"{v:.3f}" for v in values))
        for figure in success(next(iter(seeds.values()))):
            print(f"    {figure}: " + ", ".join(f"{success(seeds[s])[figure]:.2f}" for s in sorted(seeds)))


def main(reading, base):
    show(reading)
    show(base)
    ours, theirs = trials(reading), trials(base)
    print(f"## {reading} − {base}, paired by seed")
    for key in sorted(set(ours) & set(theirs)):
        seeds = sorted(set(ours[key]) & set(theirs[key]))
        diffs = [last20(ours[key][s]) - last20(theirs[key][s]) for s in seeds]
        m, lo, hi = interval(diffs)
        ci = "" if lo is None else f" [{lo:.1f}, {hi:.1f}]"
        print(f"{key[0]} / {key[1]}: last-20% return, reading − base per seed " + ", ".join(f"{d:.1f}" for d in diffs) + f"; mean {m:.1f}{ci} (n = {len(seeds)})")
        for figure in success(ours[key][seeds[0]]) if seeds else []:
            diffs = [success(ours[key][s])[figure] - success(theirs[key][s])[figure] for s in seeds]
            m, lo, hi = interval(diffs)
            ci = "" if lo is None else f" [{lo:.2f}, {hi:.2f}]"
            print(f"    {figure}, reading − base per seed " + ", ".join(f"{d:.2f}" for d in diffs) + f"; mean {m:.2f}{ci}")


if __name__ == "__main__":
    if len(sys.argv) != 3 or {"-h", "--help"} & set(sys.argv[1:]):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
