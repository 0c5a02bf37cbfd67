#!/bin/bash
# mmocic train on a SLURM cluster: 2 nodes x 48 cores, one MPI rank per core (the trainer's
# threads per rank default to SLURM's --cpus-per-task, here 1). Submit from the repository:
#   sbatch docs/train.sbatch missions/nets/team4/train.yaml runs/team4
# A run that stops (time limit, node failure) goes on with the same command plus --resume,
# on any number of nodes; the run directory is the same byte for byte.
#SBATCH --job-name=mmocic-train
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=48
#SBATCH --cpus-per-task=1
#SBATCH --time=48:00:00
#SBATCH --output=%x-%j.out
set -euo pipefail
CONFIG=${1:?usage: sbatch docs/train.sbatch CONFIG OUT_DIR [mmocic train flags]}
OUT=${2:?usage: sbatch docs/train.sbatch CONFIG OUT_DIR [mmocic train flags]}
shift 2
# Built once on a login node: cargo build --release -p mmocic --features mpi
MMOCIC=${MMOCIC:-target/release/mmocic}
RESUME=()
[ -f "$OUT/config.json" ] && RESUME=(--resume)
# srun starts the ranks through PMI; `mpirun "$MMOCIC" ...` works the same inside the job.
srun --cpu-bind=cores "$MMOCIC" train "$CONFIG" --out "$OUT" "${RESUME[@]}" "$@"
