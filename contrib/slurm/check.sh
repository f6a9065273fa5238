#!/usr/bin/env bash
# `make check-slurm`: a single-node Slurm cluster in a scratch directory runs the committed job
# array (contrib/slurm/replicate.sbatch) on experiments/smoke.toml and checks the results against
# an unsharded run byte for byte: per-task trees merged, one shared tree, a task cancelled mid-run
# and resubmitted, and a merge missing a shard. Every daemon it starts is stopped by process id,
# and the scratch directory removed, pass or fail (KEEP_SCRATCH=1 keeps it, to look inside).
# Fails (never skips) when Slurm cannot start.
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${MCTS_CEM_BIN:-target/release/mcts-cem}
MANIFEST=experiments/smoke.toml
SHARDS=4
started=$(date +%s)

fail() { echo "check-slurm: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "$BIN is missing (make build)"
if ! command -v sbatch >/dev/null || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "check-slurm: installing Slurm (apt-get install slurm-wlm)"
  { apt-get install -y slurm-wlm >/dev/null 2>&1 || { apt-get update >/dev/null 2>&1 && apt-get install -y slurm-wlm >/dev/null 2>&1; }; } \
    || fail "cannot install slurm-wlm with apt-get (no root, or no Debian package registry here)"
fi

S=$(mktemp -d /tmp/check-slurm.XXXXXX)
chmod 755 "$S"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done; kill -9 "$pid" 2>/dev/null || true; done
  [ -n "${KEEP_SCRATCH:-}" ] || rm -rf "$S"
}
trap cleanup EXIT

# munge, private to this check: its own key, socket and files, run as the munge user.
# Its key in a private directory, its socket in one every user can reach.
mkdir -p "$S/munge" "$S/munge-run"
dd if=/dev/urandom of="$S/munge/munge.key" bs=1 count=1024 2>/dev/null
chown -R munge:munge "$S/munge" "$S/munge-run" 2>/dev/null || fail "no munge user (slurm-wlm installs it)"
chmod 700 "$S/munge"; chmod 400 "$S/munge/munge.key"; chmod 755 "$S/munge-run"
su -s /bin/sh munge -c "/usr/sbin/munged --key-file=$S/munge/munge.key --socket=$S/munge-run/munge.sock --pid-file=$S/munge-run/munged.pid --log-file=$S/munge/munged.log --seed-file=$S/munge/munged.seed" \
  || fail "munged did not start: $(tail -3 "$S/munge/munged.log" 2>/dev/null)"
for _ in $(seq 50); do [ -s "$S/munge-run/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$S/munge-run/munged.pid")")

# One controller and one node on ports of their own.
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
mkdir -p "$S/state" "$S/spool"
cat > "$S/slurm.conf" <<CONF
ClusterName=mctscem
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$S/munge-run/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$S/slurm.conf
slurmctld || fail "slurmctld did not start: $(tail -5 "$S/slurmctld.log" 2>/dev/null)"
for _ in $(seq 50); do [ -s "$S/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$S/slurmctld.pid")")
slurmd || fail "slurmd did not start: $(tail -5 "$S/slurmd.log" 2>/dev/null)"
for _ in $(seq 50); do [ -s "$S/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$S/slurmd.pid")")
for _ in $(seq 100); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 0.2; done
sinfo -h -o %t | grep -q idle || fail "the node never became idle: $(sinfo 2>&1; tail -5 "$S/slurmd.log")"
echo "check-slurm: Slurm up ($(sinfo -V)), node $host, scratch $S"

submit() { sbatch --parsable --output="$S/slurm-%A_%a.out" "$@"; }
# The trials' bytes: every seed-<k>.csv and trajectory-<k>.csv under a results root.
same() {
  diff -r --exclude='*.json' --exclude='timing-*' --exclude='*.ckpt' "$1/smoke" "$2/smoke" >/dev/null \
    || fail "$3: the results differ from the unsharded run ($(diff -rq --exclude='*.json' --exclude='timing-*' "$1/smoke" "$2/smoke" | head -3))"
  echo "check-slurm: ok: $3"
}

"$BIN" run "$MANIFEST" --results "$S/reference" --threads 2 >/dev/null

# 1. Per-task trees (as separate machines would keep them), merged.
submit --wait --array=0-$((SHARDS - 1)) contrib/slurm/replicate.sbatch "$MANIFEST" "$SHARDS" "$S/task-{task}" >/dev/null \
  || fail "the array over per-task trees failed: $(cat "$S"/slurm-*.out | tail -5)"
"$BIN" merge "$S/merged" $(for i in $(seq 0 $((SHARDS - 1))); do echo "$S/task-$i"; done) --manifest "$MANIFEST" >/dev/null
same "$S/reference" "$S/merged" "4 tasks, one tree each, merged"

# 2. One shared tree (a shared filesystem).
submit --wait --array=0-$((SHARDS - 1)) contrib/slurm/replicate.sbatch "$MANIFEST" "$SHARDS" "$S/shared" >/dev/null \
  || fail "the array over one shared tree failed: $(cat "$S"/slurm-*.out | tail -5)"
same "$S/reference" "$S/shared" "4 tasks, one shared tree"

# 3. A task cancelled mid-run (held at its 7th training epoch by the stall hook), resubmitted alone.
submit --wait --array=0,1,3 contrib/slurm/replicate.sbatch "$MANIFEST" "$SHARDS" "$S/fault-{task}" >/dev/null
job=$(submit --array=2 --export=ALL,MCTS_CEM_STALL=train:7 contrib/slurm/replicate.sbatch "$MANIFEST" "$SHARDS" "$S/fault-{task}")
for _ in $(seq 300); do grep -qs "stalled at train" "$S/slurm-${job}_2.out" && break; sleep 0.2; done
grep -qs "stalled at train" "$S/slurm-${job}_2.out" || fail "task 2 never reached the stall: $(tail -5 "$S/slurm-${job}_2.out")"
scancel "$job"
for _ in $(seq 100); do [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break; sleep 0.2; done
before=$(find "$S/fault-2" -name 'seed-*.csv' | wc -l)
again=$(submit --wait --array=2 contrib/slurm/replicate.sbatch "$MANIFEST" "$SHARDS" "$S/fault-{task}")
resumed=$(grep -o '([0-9]* resumed)' "$S/slurm-${again}_2.out")
[ "$resumed" != "(0 resumed)" ] || fail "the resubmitted task resumed nothing: $(cat "$S/slurm-${again}_2.out")"
"$BIN" merge "$S/fault-merged" "$S/fault-0" "$S/fault-1" "$S/fault-2" "$S/fault-3" --manifest "$MANIFEST" >/dev/null
same "$S/reference" "$S/fault-merged" "task 2 cancelled with $before trial file(s) written, resubmitted $resumed, merged"

# 4. A merge missing a shard names what is missing.
if out=$("$BIN" merge "$S/incomplete" "$S/task-0" "$S/task-1" "$S/task-2" --manifest "$MANIFEST" 2>&1); then
  fail "a merge without shard 3 succeeded"
fi
echo "$out" | grep -q "seed-" || fail "the failed merge does not name the missing trials: $out"
echo "check-slurm: ok: a merge missing shard 3 fails: $(echo "$out" | head -1 | cut -c1-160)"
echo "check-slurm: passed in $(( $(date +%s) - started )) s"
