#!/bin/bash
# Renders jobs.jsonl over a Slurm job array: 16 tasks, each its own shard (illume reads
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT), on CPU nodes through
# lavapipe. Requeued or restarted tasks resume: --skip-existing skips every complete image, and an
# interrupted image is never left half-written at its output path.
#SBATCH --job-name=illume
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=logs/illume-%A_%a.out
set -euo pipefail
# lavapipe's rasteriser threads: one per CPU Slurm gave the task.
export LP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-8}"
# Each task keeps its own Mesa shader cache (the first frame JITs the pipelines once per cache).
export MESA_SHADER_CACHE_DIR="${TMPDIR:-/tmp}/illume-mesa-cache-${SLURM_ARRAY_TASK_ID}"
srun illume batch jobs.jsonl --skip-existing --json > "logs/illume-${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.jsonl"
# Exit status: 0 all done, 1 some images failed (see the JSON lines), 2 a manifest error,
# 3 the device failed (resubmit: every image written so far is complete).
