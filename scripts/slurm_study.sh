#!/usr/bin/env bash
# A flexcut design study spread over a Slurm job array. Every array task K of N runs the study
# with --shard K/N on the same output directory (a file system all tasks see): task K runs the
# designs i of each batch with i mod N = K - 1, waits for the other tasks' designs of the batch
# (their result.json files) before the next generation, and task 1 writes the tables, plots
# and report. The tasks must run at the same time (ask for no more tasks than the partition
# runs at once): a task waits at most --wait seconds (here STUDY_WAIT, default 86400) for the
# others.
#
#   sbatch --array=1-4 scripts/slurm_study.sh models/ebz75/study.toml out/ebz75_study
#
# FLEXCUT names the flexcut binary (default: flexcut on the PATH). Each task runs as many
# designs at once as the CPUs Slurm gives it. scripts/slurm_check.sh runs this script on a
# one-node cluster in CI and checks the study's table against the same study run locally.
#SBATCH --job-name=flexcut-study
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
N=${SLURM_ARRAY_TASK_COUNT:?run this as a Slurm array job (sbatch --array=1-N)}
K=${SLURM_ARRAY_TASK_ID:?}
FLEXCUT=${FLEXCUT:-flexcut}
STUDY=${1:?usage: sbatch --array=1-N slurm_study.sh STUDY.toml OUT}
OUT=${2:?usage: sbatch --array=1-N slurm_study.sh STUDY.toml OUT}
CPUS=${SLURM_CPUS_PER_TASK:-1}
export RAYON_NUM_THREADS=$CPUS

"$FLEXCUT" study "$STUDY" --out "$OUT" --shard "$K/$N" --jobs "$CPUS" --wait "${STUDY_WAIT:-86400}"
