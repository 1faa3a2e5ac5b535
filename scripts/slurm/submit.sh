#!/usr/bin/env bash
# Renders SCENE on a Slurm cluster in N parts and merges them into OUT:
#
#   scripts/slurm/submit.sh SCENE OUTDIR N OUT.exr|OUT.png [snell flags...]
#
# Submits render.sbatch as an array of N tasks (parts in OUTDIR/part-K.exr; --parts N
# is passed on, so a task re-run alone, `sbatch --array=K`, still renders part K of N), then
# merge.sbatch to run once every task has succeeded (afterok). Prints the two job ids,
# the render array's then the merge's, one a line. Job logs go to OUTDIR/logs/.
# The binary is $SNELL if set, else `snell` on PATH (on the compute nodes); sbatch's
# own SBATCH_* variables apply to both jobs (SBATCH_PARTITION, SBATCH_TIMELIMIT...),
# and RENDER_SBATCH_FLAGS adds options to the render array only, e.g.
# RENDER_SBATCH_FLAGS="--cpus-per-task=8 --time=1:00:00".
set -euo pipefail

(($# >= 4)) || { echo "usage: $0 SCENE OUTDIR N OUT.exr|OUT.png [snell flags...]" >&2; exit 2; }
scene=$1 outdir=$2 parts=$3 out=$4
shift 4
[[ $parts =~ ^[1-9][0-9]*$ ]] || { echo "$0: N must be a positive whole number, not '$parts'" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$outdir/logs"

# --parsable prints JOBID (or JOBID;CLUSTER).
# shellcheck disable=SC2086 # RENDER_SBATCH_FLAGS is a list of options
render=$(sbatch --parsable --array="0-$((parts - 1))" --output="$outdir/logs/render-%A_%a.out" \
    ${RENDER_SBATCH_FLAGS:-} "$here/render.sbatch" "$scene" "$outdir" --parts "$parts" "$@")
render=${render%%;*}
merge=$(sbatch --parsable --dependency="afterok:$render" --output="$outdir/logs/merge-%j.out" \
    "$here/merge.sbatch" "$outdir" "$out")
merge=${merge%%;*}
echo "$render"
echo "$merge"
