#!/usr/bin/env bash
# The body of `cargo xtask ablate --emit slurm`'s `ablate.sbatch`, after its `#SBATCH` lines. xtask replaces each
# `@NAME@` word below with a quoted value; the file is a script of its own so that shellcheck sees it (`.ci/run`).
#
# The Cairn ablation matrix, profile @PROFILE_NAME@, one array task per cell. Resubmitting is safe: `cairn train
# --continue` decides from the run directory's files (cairn_run_dir::RunDir::state) whether a cell is new, to
# resume, finished (left as it is) or refused, the same decision the trainer and `cargo xtask ablate` make.
set -euo pipefail

cairn=@CAIRN@
out=@OUT@
workdir=@WORKDIR@
profile=@PROFILE@
extra=(@EXTRA@)
max_requeues=@MAX_REQUEUES@

: "${SLURM_ARRAY_TASK_ID:?run this script with sbatch (or set SLURM_ARRAY_TASK_ID)}"
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$out/slurm/cells.tsv")
if [[ -z $line ]]; then
    echo "no cell for array task $SLURM_ARRAY_TASK_ID in $out/slurm/cells.tsv" >&2
    exit 2
fi
IFS=$'\t' read -r name task algo variant seed <<<"$line"
run_dir=$out/$name
mkdir -p "$run_dir"
args=(train --task "$task" --algo "$algo" --variant "$variant" --seed "$seed" --profile "$profile" --out "$out"
    --continue "${extra[@]}")
echo "==> slurm job ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} on $(hostname): $cairn ${args[*]}" | tee -a "$run_dir/train.log"

cd "$workdir"
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# Job control on: the trainer runs in its own process group and does not inherit an ignored SIGINT; a signal to
# this shell is forwarded to it as SIGINT (the trainer checkpoints and exits), then we wait for it to end.
set -m +e
"$cairn" "${args[@]}" >>"$run_dir/train.log" 2>&1 &
child=$!
trap 'got_signal=1; kill -INT "$child" 2>/dev/null' INT TERM
while :; do
    # A trapped signal interrupts `wait` (status > 128): wait again for the trainer's own exit status.
    got_signal=0
    wait "$child"
    status=$?
    [[ $got_signal -eq 1 ]] || break
done
# 130: the trainer was interrupted (the time limit's signal) and wrote a checkpoint: requeue this array task, which
# resumes the cell, up to max_requeues times; after that (or when run outside Slurm), resubmitting resumes it.
if [[ $status -eq 130 && -n ${SLURM_ARRAY_JOB_ID:-} ]]; then
    restarts=${SLURM_RESTART_COUNT:-0}
    if [[ $restarts -lt $max_requeues ]]; then
        echo "$name: interrupted with a checkpoint; requeueing array task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} (restart $((restarts + 1)) of $max_requeues)" | tee -a "$run_dir/train.log"
        scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
        exit 0
    fi
    echo "$name: interrupted with a checkpoint after $restarts requeues; resubmit the array to resume it" | tee -a "$run_dir/train.log"
fi
echo "$name: cairn ended with status $status"
exit "$status"
