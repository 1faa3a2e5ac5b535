#!/usr/bin/env bash
# Merges the parts that render.sbatch wrote into one image, after the render array:
#
#   sbatch --dependency=afterok:JOBID scripts/slurm/merge.sbatch OUTDIR OUT.exr|OUT.png
#
# runs `snell merge OUTDIR/part-*.exr -o OUT` (the finished parts only, not the
# part-K.partial.exr checkpoints); snell checks that the parts are all there and agree.
# The binary is $SNELL if set, else `snell` on PATH.
#SBATCH --job-name=snell-merge
set -euo pipefail
shopt -s extglob nullglob

(($# == 2)) || { echo "usage: sbatch merge.sbatch OUTDIR OUT.exr|OUT.png" >&2; exit 2; }
outdir=$1 out=$2

parts=("$outdir"/part-+([0-9]).exr)
((${#parts[@]} > 0)) || { echo "snell merge: no part-K.exr in $outdir" >&2; exit 1; }
exec "${SNELL:-snell}" merge "${parts[@]}" -o "$out"
