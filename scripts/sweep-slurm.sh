#!/usr/bin/env bash
# A sweep as a Slurm job array: one array task per shard, then one merge.
#
#   N=8; OUT=$PWD/kv
#   jid=$(sbatch --parsable --array=1-$N scripts/sweep-slurm.sh $N $OUT \
#         --scenario assets/curved-r300.toml --vary sleeper.k_v=20e6:60e6:5e6 --vary mu=0.2,0.4)
#   sbatch --dependency=afterok:$jid --wrap \
#     "railmodes merge $OUT/modes-shard-*-of-$N.csv --out $OUT/modes.csv --plots $OUT"
#
# Each task runs `railmodes sweep ARGS --out OUT --shard $SLURM_ARRAY_TASK_ID/N`
# on the cores Slurm gives it (rayon uses them all). Not run in CI: the same
# shard-and-merge path is tested with GNU parallel (scripts/sweep-shards.sh).
#SBATCH --job-name=railmodes-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=8G
#SBATCH --time=02:00:00
set -euo pipefail
n=$1 out=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=1-N}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-4}"
mkdir -p "$out"
"${RAILMODES:-railmodes}" sweep "$@" --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$n" --quiet
