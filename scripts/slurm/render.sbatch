#!/usr/bin/env bash
# One part of a snell render, as one task of a Slurm job array:
#
#   sbatch --array=0-$((N - 1)) scripts/slurm/render.sbatch SCENE OUTDIR [snell flags...]
#
# Task K of an array of N runs
#   snell render SCENE --part auto -o OUTDIR/part-K.exr --resume [snell flags...]
# (`--part auto` reads K and N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT).
# The binary is $SNELL if set (sbatch passes the submitting shell's environment on),
# else `snell` on PATH. With --cpus-per-task, snell renders on that many threads.
#
# Time limits, preemption and requeues: snell writes its finished tiles to
# OUTDIR/part-K.partial.exr now and then, on SIGUSR1 (sent 120 s before the time
# limit, below) and on SIGTERM (scancel, preemption); a requeued or re-run task starts
# again with --resume and renders only the tiles that file lacks, so it ends with the
# same part. Re-run failed tasks with `scontrol requeue JOBID_K`.
#SBATCH --job-name=snell-render
#SBATCH --signal=B:USR1@120
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

(($# >= 2)) || { echo "usage: sbatch --array=0-(N-1) render.sbatch SCENE OUTDIR [snell flags...]" >&2; exit 2; }
scene=$1 outdir=$2
shift 2
mkdir -p "$outdir"

threads=()
[[ -n ${SLURM_CPUS_PER_TASK:-} ]] && threads=(--threads "$SLURM_CPUS_PER_TASK")

# exec: snell is the batch shell, so the B: signal above reaches it.
exec "${SNELL:-snell}" render "$scene" --part auto -o "$outdir/part-{part}.exr" --resume "${threads[@]}" "$@"
