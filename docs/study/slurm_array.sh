#!/usr/bin/env bash
# A carina study split over a Slurm job array, then merged into one study folder.
#
# From the repository root, on the cluster's login node:
#   cargo build --release -p carina   # once
#   make venv                         # once: ONNX Runtime for the perception model
#   bash docs/study/slurm_array.sh    # submits the array and the merge job
#
# Run like that (role `submit`), the script submits itself twice: a job array of SHARDS tasks,
# task K running `carina study --shard K/SHARDS` into OUT/shard_K (the models whose index
# % SHARDS == K-1), and a merge job that starts when every task has succeeded (afterok) and
# writes the whole study to OUT/merged (study.csv, study_summary.md, plots, runs/).
#
# Settings, from the environment:
#   MODELS (1000)  SEED (1)  SHARDS (20)  JOBS (4: cores per task, also the study's --jobs)
#   OUT (sim_results/study_slurm)  CARINA (target/release/carina)
#   STUDY_FLAGS  extra `carina study` flags, e.g. "--cuts 6 --perception truth"
#   SBATCH_FLAGS extra sbatch flags, e.g. "--partition=cpu --time=02:00:00"
set -euo pipefail

MODELS="${MODELS:-1000}"
SEED="${SEED:-1}"
SHARDS="${SHARDS:-20}"
JOBS="${JOBS:-4}"
OUT="${OUT:-sim_results/study_slurm}"
CARINA="${CARINA:-target/release/carina}"
STUDY_FLAGS="${STUDY_FLAGS:-}"
SBATCH_FLAGS="${SBATCH_FLAGS:-}"
export MODELS SEED SHARDS JOBS OUT CARINA STUDY_FLAGS

# Word-split the flag lists on purpose.
read -r -a study_flags <<<"$STUDY_FLAGS"
read -r -a sbatch_flags <<<"$SBATCH_FLAGS"

case "${1:-submit}" in
submit)
  mkdir -p "$OUT"
  array_id=$(sbatch --parsable "${sbatch_flags[@]}" --job-name=carina-study \
    --array="1-${SHARDS}" --cpus-per-task="$JOBS" --output="$OUT/slurm-%A_%a.out" \
    --export=ALL "$0" shard)
  array_id="${array_id%%;*}"
  merge_id=$(sbatch --parsable "${sbatch_flags[@]}" --job-name=carina-study-merge \
    --dependency="afterok:${array_id}" --cpus-per-task=1 \
    --output="$OUT/slurm-merge-%j.out" --export=ALL "$0" merge)
  echo "shards: job array ${array_id}; merge: job ${merge_id%%;*}; results in $OUT/merged"
  ;;
shard)
  k="${SLURM_ARRAY_TASK_ID:?the shard role runs as a Slurm array task}"
  "$CARINA" study --models "$MODELS" --seed "$SEED" --shard "${k}/${SHARDS}" \
    --jobs "$JOBS" --out "$OUT/shard_${k}" "${study_flags[@]}"
  ;;
merge)
  shards=()
  for k in $(seq 1 "$SHARDS"); do
    shards+=("$OUT/shard_${k}")
  done
  "$CARINA" study merge "${shards[@]}" --out "$OUT/merged"
  ;;
*)
  echo "usage: $0 [submit|shard|merge]" >&2
  exit 2
  ;;
esac
