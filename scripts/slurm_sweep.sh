#!/usr/bin/env bash
# A flexcut parameter sweep spread over a Slurm job array: each array task runs one shard of
# the grid (grid points i with i mod N = K - 1), writing sweep/sweep_K_of_N.csv; a dependent
# job merges the shards into sweep/sweep.csv.
#
#   sbatch --array=1-8 scripts/slurm_sweep.sh            # 8 shards
#   sbatch --dependency=afterok:<jobid> --wrap "flexcut sweep --merge sweep --out sweep/sweep.csv"
#
# The grid below (supply pressure x valve frequency, study 000's sweeps) is an example: put the
# model, parameters and metrics of your study here. Each task uses the CPUs Slurm gives it.
#SBATCH --job-name=flexcut-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=sweep/slurm-%A_%a.out
set -euo pipefail
N=${SLURM_ARRAY_TASK_COUNT:?run this as a Slurm array job (sbatch --array=1-N)}
K=${SLURM_ARRAY_TASK_ID:?}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
mkdir -p sweep
flexcut sweep models/demo_boom/boom.urdf \
    --param lift.damping=1e4,2e4,4e4 \
    --param cut.pk=400e6,485e6,570e6 \
    --metric "cut.power [W]" --metric "lift.force [N]" \
    --duration 1.0 --skip 0.5 \
    --out sweep --shard "$K/$N"
