"""The control-cost numbers experiments/explanations.md and the clip readings' headers quote,
re-derived from the committed trajectory files (results/<manifest>/<env>/<planner>/trajectory-<k>.csv)
of HalfCheetah's finished trials.

HalfCheetah charges 0.1·Σa² per raw step on the action as the planner gave it (rl-inference's reward,
and ours), while MuJoCo clamps the control to [−1, 1]. Per planner and seed, over the window the
claims use (the last 20% of the planned episodes, last-20% returns), this prints the mean per episode of
    control cost   Σ_decisions raw_steps · 0.1 · Σ_i a_i²
    out of bounds  the part of it charged on the excess, raw_steps · 0.1 · Σ_i (a_i² − clip(a_i)²)
    progress       the episode's return plus its control cost (the reward's other term)
and the share of all planned decisions with some action dimension outside [−1, 1]. Then the paired
differences by seed of each quantity (mean, 95% t interval): MCTS-CEM − CEM within each results
directory (where it holds both: a reading's planners paired from its base are not read here), and,
with two directories, first − second for every planner both ran. A trial counts once its
seed-<k>.json says complete, as in the report.

    .venv/bin/python contrib/readings/control_cost.py results/halfcheetah_run-2core
    .venv/bin/python contrib/readings/control_cost.py results/halfcheetah_run-2core-clip results/halfcheetah_run-2core-sims100

With --pair, two planners of any directories, `<results directory>:<planner label>` as in
pair.py, e.g. iCEM (which clips) against the clipped reading's CEM:

    .venv/bin/python contrib/readings/control_cost.py --pair results/baselines_halfcheetah_run-2core:icem results/halfcheetah_run-2core-clip:cem

Run it with the project's `.venv` (its pinned scipy gives the t quantile, as reading_numbers.py says).
"""
import csv
import math
import os
import statistics
import sys

from reading_numbers import finished, interval, planner_spec

CTRL_COST = 0.1
BOUND = 1.0
QUANTITIES = ["control cost", "out of bounds", "progress"]


def episodes(path):
    """{episode: (phase, [(raw_steps, action)], return)} of one trajectory file."""
    out = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            if row["action_0"] == "":
                continue  # an episode's last observation: no action taken from it
            action = [float(row[k]) for k in row if k.startswith("action_")]
            phase, decisions, ret = out.setdefault(int(row["episode"]), (row["phase"], [], [0.0]))
            decisions.append((int(row["raw_steps"]), action))
            ret[0] += float(row["reward"])
    return out


def per_seed(root):
    """{(env, planner): {seed: {quantity: window mean}}} of every finished HalfCheetah trial."""
    out = {}
    for env in sorted(os.listdir(root)):
        if not env.startswith("halfcheetah") or not os.path.isdir(os.path.join(root, env)):
            continue
        for planner in sorted(os.listdir(os.path.join(root, env))):
            d = os.path.join(root, env, planner)
            for name in sorted(os.listdir(d)):
                if not (name.startswith("trajectory-") and name.endswith(".csv")):
                    continue
                seed = int(name[len("trajectory-"):-4])
                if not finished(d, seed):
                    continue
                planned = [e for _, e in sorted(episodes(os.path.join(d, name)).items()) if e[0] == "plan"]
                if not planned:
                    continue  # a trial of seed episodes only: nothing planned to measure
                window = planned[-max(1, math.ceil(0.2 * len(planned))):]
                rows = []
                for _, decisions, ret in window:
                    cost = sum(r * CTRL_COST * sum(a * a for a in act) for r, act in decisions)
                    excess = sum(r * CTRL_COST * sum(a * a - BOUND * BOUND for a in act if abs(a) > BOUND) for r, act in decisions)
                    rows.append({"control cost": cost, "out of bounds": excess, "progress": ret[0] + cost})
                values = {q: statistics.fmean(r[q] for r in rows) for q in QUANTITIES}
                for label, span in (("decisions out of bounds, window", window), ("decisions out of bounds, planned", planned)):
                    acts = [act for _, decisions, _ in span for _, act in decisions]
                    values[label] = sum(any(abs(a) > BOUND for a in act) for act in acts) / len(acts)
                out.setdefault((env, planner), {})[seed] = values
    return out


def paired(label, ours, theirs):
    seeds = sorted(set(ours) & set(theirs))
    if not seeds:
        print(f"  {label}: no seed finished by both")
        return
    for q in QUANTITIES:
        diffs = [ours[s][q] - theirs[s][q] for s in seeds]
        m, lo, hi = interval(diffs)
        ci = "" if lo is None else f" [{lo:.1f}, {hi:.1f}]"
        print(f"  {label}, {q}: per seed " + ", ".join(f"{d:.1f}" for d in diffs) + f"; mean {m:.1f}{ci} (n = {len(seeds)})")


def show(root):
    print(f"## {root} (window: the last 20% of planned episodes; per-episode means)")
    table = per_seed(root)
    for (env, planner), seeds in table.items():
        print(f"{env} / {planner} (seeds {sorted(seeds)})")
        for q in QUANTITIES + ["decisions out of bounds, window", "decisions out of bounds, planned"]:
            print(f"    {q}: " + ", ".join(f"{seeds[s][q]:.3f}" for s in sorted(seeds)))
    for env in sorted({e for e, _ in table}):
        if (env, "mcts-cem") in table and (env, "cem") in table:
            paired(f"{env}: mcts-cem − cem", table[(env, "mcts-cem")], table[(env, "cem")])
    return table


def pair(a, b):
    """A − B of each quantity per seed, A and B `<dir>:<planner>[:<env>]`, in every environment both ran."""
    (root_a, planner_a, env_a), (root_b, planner_b, env_b) = (planner_spec(spec) for spec in (a, b))
    ours, theirs = per_seed(root_a), per_seed(root_b)
    envs = sorted({e for e, p in ours if p == planner_a and env_a in (None, e)} & {e for e, p in theirs if p == planner_b and env_b in (None, e)})
    if not envs:
        sys.exit(f"{a} and {b}: no environment where both have a finished trial")
    print(f"## {a} − {b}, paired by seed (window: the last 20% of planned episodes; per-episode means)")
    for env in envs:
        paired(env, ours[(env, planner_a)], theirs[(env, planner_b)])


def main(roots):
    if {"-h", "--help"} & set(roots) or len(roots) not in ((3,) if roots[:1] == ["--pair"] else (1, 2)):
        sys.exit(__doc__)
    if roots[0] == "--pair":
        return pair(roots[1], roots[2])
    tables = [show(root) for root in roots]
    if len(tables) == 2:
        print(f"## {roots[0]} − {roots[1]}, paired by seed")
        for key in sorted(set(tables[0]) & set(tables[1])):
            paired(f"{key[0]} / {key[1]}", tables[0][key], tables[1][key])


if __name__ == "__main__":
    main(sys.argv[1:])
