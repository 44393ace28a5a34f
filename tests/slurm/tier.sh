#!/bin/bash
# The SLURM tier: a real one-node SLURM (Debian's slurmctld, slurmd and
# munge, started here as root without systemd or cgroups) runs
# examples/slurm_batch.sh as a job array with its dependent merge; the merge
# must equal the unsharded batch byte for byte, and a merge missing a shard
# must be refused. Daemons listen on 127.0.0.1, their PIDs are recorded and
# they are stopped on every exit (success, failure, timeout).
#
#   bash tests/slurm/tier.sh [STICKLEG_BINARY]
#
# Needs: apt-get install -y slurmctld slurmd slurm-client munge
set -euo pipefail
# The whole tier is bounded: a hung scheduler fails it (exit 124) after
# 600 s and the daemons are still stopped; it never blocks CI.
if [[ -z ${STICKLEG_TIER_BOUNDED:-} ]]; then
    STICKLEG_TIER_BOUNDED=1 exec timeout --kill-after=30 600 bash "$0" "$@"
fi
cd "$(dirname "$0")/../.."
root=$PWD
bin=$(realpath "${1:-target/release/stickleg}")
[[ -x $bin ]] || { echo "tier.sh: no stickleg binary at $bin (cargo build --release)" >&2; exit 2; }
for tool in slurmctld slurmd munged sbatch squeue sacct; do
    command -v "$tool" >/dev/null || { echo "tier.sh: $tool missing: apt-get install -y slurmctld slurmd slurm-client munge" >&2; exit 2; }
done

work=$(mktemp -d /tmp/stickleg-slurm.XXXXXX)
pids=()
stop() {
    local rc=$?
    for pid in "${pids[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        wait "$pid" 2>/dev/null || true
    done
    if ((rc != 0)); then
        echo "== SLURM tier failed (exit $rc); daemon logs:" >&2
        tail -n 20 "$work"/*.log >&2 2>/dev/null || true
    fi
    rm -rf "$work"
    exit "$rc"
}
trap stop EXIT
trap 'exit 124' TERM INT
# Runs a command in the background and waits for it, so that a timeout's
# TERM reaches the trap at once rather than after the command.
bg() {
    "$@" &
    wait $!
}

host=$(hostname -s)
mkdir -p "$work"/{state,spool,munge}
cat >"$work/slurm.conf" <<EOF
ClusterName=stickleg
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
# Schedule a batch job as soon as it is submitted or a node frees, not on
# the default 3 s batch_sched_delay tick.
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf

munged --force --socket="$work/munge/munge.socket" --pid-file="$work/munge/munged.pid" \
    --log-file="$work/munged.log" --seed-file="$work/munge/seed" --foreground \
    >"$work/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $work/munge/munge.socket ]] && break; sleep 0.1; done
slurmctld -D -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
    sinfo -h -o %t 2>/dev/null | grep -qx idle && break
    sleep 0.2
done
sinfo -h -o %t | grep -qx idle || { echo "tier.sh: the node never became idle" >&2; sinfo >&2 || true; exit 1; }
echo "== SLURM up: $(sinfo -h -o '%P %D %t %c') (at ${SECONDS} s)"

# Waits until every job has left the queue.
drain() {
    while [[ -n $(squeue -h -o %i) ]]; do bg sleep 0.2; done
}
# Submits one job (sbatch flags, then the script and its arguments), waits
# for it and succeeds when it completed with exit 0. Polling squeue here is
# faster than `sbatch --wait`, which checks every few seconds.
job() {
    local id state
    id=$(sbatch --parsable "$@")
    id=${id%%;*}
    drain
    state=$(scontrol -o show job "$id" | grep -o 'JobState=[A-Z]*' | sort -u)
    [[ $state == JobState=COMPLETED ]]
}

study=tests/slurm/study.json
out=$work/study
STICKLEG=$bin bg bash examples/slurm_batch.sh submit "$study" "$out" 4
drain
[[ -f $out/all/results.csv ]] || { echo "tier.sh: the merge job wrote no results"; cat "$out"/slurm/* >&2; exit 1; }
bg "$bin" batch "$study" --out "$work/whole" --quiet
for f in results.csv results.jsonl; do
    cmp "$work/whole/$f" "$out/all/$f" || { echo "tier.sh: merged $f differs from the unsharded batch"; exit 1; }
done
echo "== the merged shards equal the unsharded batch byte for byte (results.csv, results.jsonl) (at ${SECONDS} s)"

# A task resubmitted alone runs its own shard: shard 3 again, nothing to do.
rm -rf "$out/all"
job --array=3 -o "$out/slurm/%x-%A_%a.out" --export=ALL,STICKLEG="$bin" \
    examples/slurm_batch.sh shard "$study" "$out" 4
job -o "$out/slurm/%x-%j.out" --export=ALL,STICKLEG="$bin" \
    examples/slurm_batch.sh merge "$study" "$out" 4
cmp "$work/whole/results.csv" "$out/all/results.csv"
echo "== a single-task resubmission (--array=3) and a second merge give the same results (at ${SECONDS} s)"

# Array ids outside 1..N are refused, and the merge refuses a missing shard.
if job --array=0 -o "$work/zero.out" --export=ALL,STICKLEG="$bin" \
    examples/slurm_batch.sh shard "$study" "$work/zero" 4; then
    echo "tier.sh: array id 0 was accepted"; exit 1
fi
grep -q "array id 0 is not a shard number" "$work/zero.out"
rm -rf "$out/shard-2" "$out/all"
if "$bin" batch merge "$out/shard-1" "$out/shard-3" "$out/shard-4" --out "$out/all" 2>"$work/merge.err"; then
    echo "tier.sh: a merge without shard 2 succeeded"; exit 1
fi
cat "$work/merge.err"
[[ ! -e $out/all/results.csv ]]
echo "== array id 0 refused; a merge missing shard 2 refused and wrote nothing (at ${SECONDS} s)"

# Failing tasks cancel the dependent merge (--kill-on-invalid-dep=yes): the
# queue empties instead of holding the merge forever.
echo '{"format": "stickleg-batch/1"}' >"$work/bad.json"
STICKLEG=$bin bg bash examples/slurm_batch.sh submit "$work/bad.json" "$work/bad" 2
drain
[[ ! -e $work/bad/all ]]
grep -l "error" "$work"/bad/slurm/stickleg-batch-*.out >/dev/null
echo "== failing tasks: the merge was cancelled, not left pending (at ${SECONDS} s)"
echo "== SLURM tier passed (at ${SECONDS} s)"
