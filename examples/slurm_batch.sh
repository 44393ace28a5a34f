#!/bin/bash
# A batch spread over a SLURM job array: each array task runs one shard
# into its own folder; a last job merges them once all tasks are done.
#
#   sbatch --array=1-8 examples/slurm_batch.sh examples/switch_study.json study
#   sbatch --dependency=afterok:<array job id> --wrap \
#       "stickleg batch merge study/shard-* --out study/all"
#
# A task that is killed (time limit, preemption) resumes where it stopped
# when resubmitted with the same array index: finished runs are skipped.
#SBATCH --job-name=stickleg-batch
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail
spec=${1:?usage: slurm_batch.sh SPEC OUT_DIR}
out=${2:?usage: slurm_batch.sh SPEC OUT_DIR}
k=${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=1-N)}
n=${SLURM_ARRAY_TASK_COUNT:?}
stickleg batch "$spec" --out "$out/shard-$k" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet
