#!/bin/bash
# A mimesis sweep as a Slurm job array: each task runs one deterministic shard of the grid on the
# cores Slurm gives it, and a dependent job merges the shards into the table the whole sweep prints.
#
#   sbatch --array=1-8 examples/sweep.slurm                  # 8 shards
#   sbatch --dependency=afterok:<array job id> --export=MERGE=8 examples/sweep.slurm
#
# Edit SWEEP to your grid; every task must use the same one (the shards' rows name their sweep and
# `--merge` refuses rows of different sweeps, missing runs or a shard merged twice).
#SBATCH --job-name=mimesis-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=sweep-%A_%a.out
set -euo pipefail
MIMESIS=${MIMESIS:-mimesis}
OUT=${OUT:-sweep-parts}
SWEEP=(sweep scenes/sequence1.ron --scenes scenes/sequence3.ron
       --epsilon 0.05,0.1,0.2 --noise 0,0.001,0.003 --grid theta=1.5,2,3 --seeds 1,2,3,4,5)
mkdir -p "$OUT"
if [ -n "${MERGE:-}" ]; then
  files=()
  for i in $(seq 1 "$MERGE"); do files+=("$OUT/part$i.jsonl"); done
  "$MIMESIS" sweep --merge "${files[@]}" > "$OUT/table.md"
  cat "$OUT/table.md"
else
  N=${SLURM_ARRAY_TASK_COUNT:?submit with --array=1-N}
  I=${SLURM_ARRAY_TASK_ID:?submit with --array=1-N}
  "$MIMESIS" "${SWEEP[@]}" --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard "$I/$N" --json "$OUT/part$I.jsonl"
fi
