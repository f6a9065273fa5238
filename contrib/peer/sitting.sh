#!/usr/bin/env bash
# The same-sitting speed comparison with rl-inference (Tschantz et al. 2020, "Reinforcement
# Learning through Active Inference"), which report/bench.md's "Same sitting" table reads:
# this project's benchmarks and the peer's timing script interleaved — ours, theirs, ours,
# theirs — on one machine, 2 threads each. Only ratios from one sitting mean anything on a
# shared machine, so stop every background run first (the machine's busy cores before each leg
# are recorded in legs.csv, and the report prints them).
#
# usage: [LEGS=2] contrib/peer/sitting.sh PEER_DIR   (LEGS pairs of legs, ours then theirs)
#   contrib/peer/time_plan.py times one CEM + information-gain planning call and one training
#   epoch of rl-inference, built as its scripts/train.py builds it, at this project's Sparse
#   Mountain Car and HalfCheetah sizes. PEER_DIR holds what it needs and is never committed: a
#   Python virtual environment venv/ (`python3 -m venv venv && venv/bin/pip install torch numpy
#   scipy`) and rl-inference's public source (github.com/alec-tschantz/rl-inference) unpacked in
#   rl-inference/.
# Writes results/bench/sitting/: ours-<i>-{plan,model}.json, peer-<i>.json, legs.csv, peer-torch.txt.
set -euo pipefail
peer=${1:?usage: $0 PEER_DIR (holding venv/ and rl-inference/)}
python=$peer/venv/bin/python
[ -x "$python" ] && [ -d "$peer/rl-inference/pmbrl" ] || { echo "$peer: expected venv/bin/python and rl-inference/pmbrl" >&2; exit 2; }
export RL_INFERENCE=$peer/rl-inference
out=results/bench/sitting
cargo bench --locked --bench envs --bench model --bench plan --no-run
rm -rf "$out" && mkdir -p "$out"

# Busy cores of the whole machine over two seconds (/proc/stat: all but idle and iowait).
busy_cores() {
  local a b
  a=$(head -1 /proc/stat); sleep 2; b=$(head -1 /proc/stat)
  awk -v a="$a" -v b="$b" -v hz="$(getconf CLK_TCK)" 'BEGIN {
    n = split(a, x); split(b, y); busy = 0
    for (i = 2; i <= n; i++) if (i != 5 && i != 6) busy += y[i] - x[i]
    printf "%.2f", busy / hz / 2 }'
}

echo "leg,started,busy_cores_before" > "$out/legs.csv"
for i in $(seq "${LEGS:-2}"); do
  echo "leg,$(date -u +%FT%TZ),$(busy_cores)" | sed "s/^leg/ours-$i/" >> "$out/legs.csv"
  cargo bench --locked --bench envs --bench model --bench plan
  cp results/bench/plan.json "$out/ours-$i-plan.json"
  cp results/bench/model.json "$out/ours-$i-model.json"
  echo "leg,$(date -u +%FT%TZ),$(busy_cores)" | sed "s/^leg/peer-$i/" >> "$out/legs.csv"
  "$python" contrib/peer/time_plan.py --threads 2 --configs a b --reps 5 --train --json "$out/peer-$i.json"
done
"$python" -c 'import torch; print("torch", torch.__version__); print(torch.__config__.show()); print(torch.__config__.parallel_info())' > "$out/peer-torch.txt"
# The bench tables of report/bench.md come from our leg with the machine least disturbed: the
# highest best-matmul rate of its plan bench (the host's other tenants show only there).
best=$("$python" -c '
import json, sys
legs = sys.argv[1:]
rate = lambda p: max(r["peak_gflops"] for r in json.load(open(p)))
print(max(legs, key=rate))' "$out"/ours-*-plan.json)
cp "$best" results/bench/plan.json
cp "${best%-plan.json}-model.json" results/bench/model.json
echo "bench tables from $(basename "${best%-plan.json}")" | tee "$out/tables-from.txt"
cargo run --release --locked --quiet -- bench-report
