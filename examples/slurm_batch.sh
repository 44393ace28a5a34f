#!/bin/bash
# A stickleg batch on a SLURM cluster: a job array runs one shard per task,
# and a dependent job merges the shards once every task has succeeded.
#
#   bash examples/slurm_batch.sh submit SPEC OUT N [SBATCH_FLAGS...]
#
# submits both: `sbatch --array=1-N` of this script in `shard` mode, then
# the merge with `--dependency=afterok:<array>` and `--kill-on-invalid-dep=yes`
# (a failed task cancels the merge instead of leaving it pending forever).
# Shard K writes OUT/shard-K, the merge OUT/all, SLURM's logs OUT/slurm/.
# Flags after N go to both sbatch calls (e.g. --partition=long).
#
# Array ids are the shard numbers, 1 to N. N is given, never inferred from
# the array, so a task resubmitted alone runs the right shard:
#
#   sbatch --array=3 -o 'OUT/slurm/%x-%A_%a.out' examples/slurm_batch.sh shard SPEC OUT N
#
# reruns shard 3 of N; the runs it finished before are skipped. Then merge:
#
#   sbatch -o 'OUT/slurm/%x-%j.out' examples/slurm_batch.sh merge SPEC OUT N
#
# An id of 0 or above N (`--array=0-3`, `--array=1-8:2` with N = 4) is
# refused with a message; the merge refuses a missing shard.
#
# The binary: $STICKLEG, else `stickleg` on PATH (resolved to an absolute
# path at submission and exported to the jobs).
#SBATCH --job-name=stickleg-batch
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail

usage="usage: slurm_batch.sh submit|shard|merge SPEC OUT N [SBATCH_FLAGS...]"
mode=${1:?$usage}
spec=${2:?$usage}
out=${3:?$usage}
n=${4:?$usage}
shift 4
fail() {
    echo "slurm_batch.sh: $*" >&2
    exit 2
}
[[ $n =~ ^[1-9][0-9]*$ ]] || fail "N must be the shard count, a whole number >= 1, got '$n'"

STICKLEG=${STICKLEG:-stickleg}
bin=$(command -v "$STICKLEG") ||
    fail "no stickleg binary: '$STICKLEG' is not on PATH; set STICKLEG=/path/to/stickleg"

case $mode in
submit)
    [[ -f $spec ]] || fail "no batch spec at $spec"
    mkdir -p "$out/slurm"
    export STICKLEG=$bin
    spec=$(realpath "$spec")
    out=$(realpath "$out")
    script=$(realpath "$0")
    array=$(sbatch --parsable --export=ALL --array="1-$n" \
        --output="$out/slurm/%x-%A_%a.out" "$@" \
        "$script" shard "$spec" "$out" "$n")
    array=${array%%;*}
    merge=$(sbatch --parsable --export=ALL --job-name=stickleg-merge \
        --dependency="afterok:$array" --kill-on-invalid-dep=yes \
        --output="$out/slurm/%x-%j.out" "$@" \
        "$script" merge "$spec" "$out" "$n")
    echo "array job $array (shards 1-$n), merge job ${merge%%;*}; results in $out/all"
    ;;
shard)
    k=${SLURM_ARRAY_TASK_ID:?shard mode runs as an array task: sbatch --array=1-$n}
    ((k >= 1 && k <= n)) ||
        fail "array id $k is not a shard number: ids run 1 to N = $n (sbatch --array=1-$n)"
    "$bin" batch "$spec" --out "$out/shard-$k" --shard "$k/$n" \
        --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet
    ;;
merge)
    # stickleg checks N (the limit every face shares) before it names a shard.
    "$bin" batch merge "$out" --shards "$n" --out "$out/all"
    ;;
*)
    fail "unknown mode '$mode'; $usage"
    ;;
esac
