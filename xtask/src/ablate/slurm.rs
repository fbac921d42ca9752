//! `--emit slurm`: the matrix as a Slurm job array.
//!
//! Writes, under `OUT/slurm/`:
//! - `ablate.sbatch`: `#SBATCH --array=0-(N-1)`; array task `i` reads line `i + 1` of `cells.tsv`, skips its cell
//!   when `summary.json` says finished, resumes it (`cairn train --resume RUN_DIR`) when it has `checkpoints/`, and
//!   otherwise starts it, appending the trainer's output to `RUN_DIR/train.log`. Resubmitting the same script after
//!   a time-out or failure therefore continues the matrix. SIGINT or SIGTERM to the batch shell (`scancel`, or
//!   Slurm's `--signal=B:INT@120` two minutes before the time limit) is forwarded to the trainer as SIGINT, so it
//!   checkpoints.
//! - `cells.tsv`: one line per cell, `name task algo variant seed`, tab separated, no header.
//! - `manifest.json`: the profile, the `cairn` binary, the directories, and every cell with its arguments and run
//!   directory.
//! - `logs/`: the batch shells' own output (`%a.out`, by array index); the trainer's goes to the run directories.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::Invocation;
use super::matrix::Cell;

/// The `#SBATCH` options that the command line sets.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// `--partition`, or the cluster's default.
    pub partition: Option<String>,
    /// `--time`, or the partition's.
    pub time: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: u32,
    /// `--mem`, or the partition's.
    pub mem: Option<String>,
    /// Times an array task requeues itself after its time limit interrupted the cell (0: never).
    pub max_requeues: u32,
}

/// The files [`emit`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// `OUT/slurm/ablate.sbatch`.
    pub sbatch: PathBuf,
    /// `OUT/slurm/cells.tsv`.
    pub cells_tsv: PathBuf,
    /// `OUT/slurm/manifest.json`.
    pub manifest: PathBuf,
}

/// A word quoted for bash, unquoted when it is plain.
#[must_use]
pub fn sh_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=+,@%".contains(c)) {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The lines of `cells.tsv`.
#[must_use]
pub fn cells_tsv(cells: &[Cell]) -> String {
    cells.iter().map(|c| format!("{}\t{}\t{}\t{}\t{}\n", c.name(), c.task, c.algo, c.variant, c.seed)).collect()
}

/// The text of `ablate.sbatch` for `n` cells.
#[must_use]
pub fn sbatch_text(n: usize, inv: &Invocation, opts: &SlurmOptions) -> String {
    let slurm_dir = inv.out.join("slurm");
    let mut s = String::new();
    let _ = writeln!(s, "#!/usr/bin/env bash");
    let _ = writeln!(s, "#SBATCH --job-name=cairn-ablate-{}", inv.profile);
    let _ = writeln!(s, "#SBATCH --array=0-{}", n.saturating_sub(1));
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", opts.cpus_per_task);
    let _ = writeln!(s, "#SBATCH --output={}/logs/%a.out", slurm_dir.display());
    let _ = writeln!(s, "#SBATCH --signal=B:INT@120");
    let _ = writeln!(s, "#SBATCH --requeue");
    for (key, value) in [("partition", &opts.partition), ("time", &opts.time), ("mem", &opts.mem)] {
        if let Some(v) = value {
            let _ = writeln!(s, "#SBATCH --{key}={v}");
        }
    }
    let epochs = inv.epochs.map_or_else(String::new, |e| format!("--epochs {e}"));
    let epochs_n = inv.epochs.map_or_else(String::new, |e| e.to_string());
    let _ = write!(
        s,
        r#"#
# The Cairn ablation matrix, profile {profile}: {n} cells, one array task each. Written by
# `cargo xtask ablate --emit slurm`; submit with `sbatch {sbatch}`. Resubmitting is safe: finished cells are
# skipped and interrupted ones resume from their checkpoints. Cells: {tsv} (line i + 1 = array task i).
set -euo pipefail

cairn={cairn}
out={out}
workdir={workdir}
profile={profile_q}
extra=({epochs})
epochs={epochs_n}
max_requeues={max_requeues}

: "${{SLURM_ARRAY_TASK_ID:?run this script with sbatch (or set SLURM_ARRAY_TASK_ID)}}"
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$out/slurm/cells.tsv")
if [[ -z $line ]]; then
    echo "no cell for array task $SLURM_ARRAY_TASK_ID in $out/slurm/cells.tsv" >&2
    exit 2
fi
IFS=$'\t' read -r name task algo variant seed <<<"$line"
run_dir=$out/$name

summary_finished() {{ grep -Eq '"finished"[[:space:]]*:[[:space:]]*true' "$run_dir/summary.json" 2>/dev/null; }}
# Finished, with at least the epochs asked for (a finished run with fewer is trained further from its checkpoint).
finished() {{
    summary_finished || return 1
    [[ -z $epochs ]] && return 0
    local epochs_done
    epochs_done=$(grep -Eo '"epochs_done"[[:space:]]*:[[:space:]]*[0-9]+' "$run_dir/summary.json" | grep -Eo '[0-9]+$')
    [[ ${{epochs_done:-0}} -ge $epochs ]]
}}
if finished; then
    echo "$name skipped (finished)"
    exit 0
fi
mkdir -p "$run_dir"
if [[ -d $run_dir/checkpoints ]]; then
    args=(train --resume "$run_dir" "${{extra[@]}}")
elif summary_finished; then
    echo "$name finished fewer epochs than $epochs and holds no checkpoint to train it further from" >&2
    exit 2
else
    # New, or killed before its first checkpoint: `cairn train` clears what such a run left, under the run's lock
    # (a duplicate submission of a live cell is refused there, and removes nothing).
    args=(train --task "$task" --algo "$algo" --variant "$variant" --seed "$seed" --profile "$profile" --out "$out" "${{extra[@]}}")
fi
echo "==> slurm job ${{SLURM_ARRAY_JOB_ID:-?}}_${{SLURM_ARRAY_TASK_ID}} on $(hostname): $cairn ${{args[*]}}" | tee -a "$run_dir/train.log"

cd "$workdir"
export RAYON_NUM_THREADS=${{SLURM_CPUS_PER_TASK:-1}}
# Job control on: the trainer runs in its own process group and does not inherit an ignored SIGINT; a signal to
# this shell is forwarded to it as SIGINT (the trainer checkpoints and exits), then we wait for it to end.
set -m +e
"$cairn" "${{args[@]}}" >>"$run_dir/train.log" 2>&1 &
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
if [[ $status -eq 130 && -n ${{SLURM_ARRAY_JOB_ID:-}} ]]; then
    restarts=${{SLURM_RESTART_COUNT:-0}}
    if [[ $restarts -lt $max_requeues ]]; then
        echo "$name: interrupted with a checkpoint; requeueing array task ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}} (restart $((restarts + 1)) of $max_requeues)" | tee -a "$run_dir/train.log"
        scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
        exit 0
    fi
    echo "$name: interrupted with a checkpoint after $restarts requeues; resubmit the array to resume it" | tee -a "$run_dir/train.log"
fi
if [[ $status -eq 0 ]] && ! finished; then
    echo "$name: cairn exited 0 but $run_dir/summary.json does not say finished" | tee -a "$run_dir/train.log" >&2
    status=1
fi
echo "$name: cairn ended with status $status"
exit "$status"
"#,
        profile = inv.profile,
        sbatch = slurm_dir.join("ablate.sbatch").display(),
        tsv = slurm_dir.join("cells.tsv").display(),
        cairn = sh_quote(&inv.cairn.display().to_string()),
        out = sh_quote(&inv.out.display().to_string()),
        workdir = sh_quote(&inv.workdir.display().to_string()),
        profile_q = sh_quote(&inv.profile),
        max_requeues = opts.max_requeues,
    );
    s
}

/// The manifest: what the array runs, for people and for `cargo xtask report`.
#[must_use]
pub fn manifest(cells: &[Cell], inv: &Invocation, opts: &SlurmOptions) -> serde_json::Value {
    let slurm_dir = inv.out.join("slurm");
    let cells: Vec<_> = cells
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let run_dir = inv.out.join(c.name());
            serde_json::json!({
                "array_index": i,
                "name": c.name(),
                "task": c.task.to_string(),
                "algo": c.algo.to_string(),
                "variant": c.variant.to_string(),
                "seed": c.seed,
                "run_dir": run_dir,
                "args": inv.fresh_args(c),
                "resume_args": inv.resume_args(&run_dir),
            })
        })
        .collect();
    serde_json::json!({
        "written_by": "cargo xtask ablate --emit slurm",
        "profile": inv.profile,
        "epochs": inv.epochs,
        "cairn": inv.cairn,
        "workdir": inv.workdir,
        "out": inv.out,
        "sbatch": slurm_dir.join("ablate.sbatch"),
        "cells_tsv": slurm_dir.join("cells.tsv"),
        "slurm": {
            "partition": opts.partition,
            "time": opts.time,
            "cpus_per_task": opts.cpus_per_task,
            "mem": opts.mem,
        },
        "cells": cells,
    })
}

/// Writes `OUT/slurm/{ablate.sbatch, cells.tsv, manifest.json}` and creates `OUT/slurm/logs/`.
///
/// # Errors
///
/// When there are no cells, the output directory's path has characters an `#SBATCH` line cannot hold, or a file
/// cannot be written.
pub fn emit(cells: &[Cell], inv: &Invocation, opts: &SlurmOptions) -> Result<Written> {
    if cells.is_empty() {
        bail!("no cells to emit");
    }
    let out_str = inv.out.display().to_string();
    if out_str.chars().any(|c| c.is_whitespace() || c == '%') {
        bail!("--out {out_str}: a Slurm output path cannot hold whitespace or `%`");
    }
    let slurm_dir = inv.out.join("slurm");
    std::fs::create_dir_all(slurm_dir.join("logs"))
        .with_context(|| format!("could not create {}", slurm_dir.display()))?;
    let written = Written {
        sbatch: slurm_dir.join("ablate.sbatch"),
        cells_tsv: slurm_dir.join("cells.tsv"),
        manifest: slurm_dir.join("manifest.json"),
    };
    write(&written.cells_tsv, &cells_tsv(cells))?;
    write(&written.manifest, &(serde_json::to_string_pretty(&manifest(cells, inv, opts))? + "\n"))?;
    write(&written.sbatch, &sbatch_text(cells.len(), inv, opts))?;
    set_executable(&written.sbatch)?;
    Ok(written)
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("could not write {}", path.display()))
}

fn set_executable(path: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
        .with_context(|| format!("could not make {} executable", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ablate::matrix::{Algo, Task, Variant};

    fn inv() -> Invocation {
        Invocation {
            cairn: "/opt/cairn/bin/cairn".into(),
            workdir: "/src/cairn".into(),
            out: "/scratch/runs".into(),
            profile: "smoke".into(),
            epochs: Some(2),
        }
    }

    fn cells() -> Vec<Cell> {
        [Variant::Vanilla, Variant::Ad, Variant::Adae]
            .into_iter()
            .map(|variant| Cell { task: Task("door-key-15".into()), algo: Algo("dqn".into()), variant, seed: 11 })
            .collect()
    }

    #[test]
    fn sbatch_has_the_array_and_options() {
        let opts = SlurmOptions {
            partition: Some("gpu".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: 1,
            mem: Some("4G".into()),
            max_requeues: 7,
        };
        let text = sbatch_text(3, &inv(), &opts);
        assert!(text.starts_with("#!/usr/bin/env bash\n"));
        for line in [
            "#SBATCH --array=0-2",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --partition=gpu",
            "#SBATCH --time=1:00:00",
            "#SBATCH --mem=4G",
            "#SBATCH --output=/scratch/runs/slurm/logs/%a.out",
            "cairn=/opt/cairn/bin/cairn",
            "out=/scratch/runs",
            "workdir=/src/cairn",
            "extra=(--epochs 2)",
            "#SBATCH --requeue",
            "max_requeues=7",
        ] {
            assert!(text.lines().any(|l| l == line), "missing `{line}` in:\n{text}");
        }
        assert!(text.contains(r#"args=(train --resume "$run_dir" "${extra[@]}")"#));
        assert!(text.lines().any(|l| l == "epochs=2"), "{text}");
        assert!(text.contains(r#"scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}""#));
        assert!(text.contains(r#""$run_dir/train.log""#));
        // The #SBATCH lines must all come before the first command, or sbatch ignores them.
        let first_command = text.lines().position(|l| l.starts_with("set ")).unwrap();
        assert!(text.lines().skip(first_command).all(|l| !l.starts_with("#SBATCH")));
    }

    #[test]
    fn sbatch_leaves_out_unset_options() {
        let text = sbatch_text(
            1,
            &Invocation { epochs: None, ..inv() },
            &SlurmOptions { cpus_per_task: 1, ..Default::default() },
        );
        assert!(text.contains("#SBATCH --array=0-0"));
        assert!(!text.contains("--partition") && !text.contains("--time=") && !text.contains("--mem"));
        assert!(text.contains("extra=()"));
    }

    #[test]
    fn cells_tsv_lines_match_array_indices() {
        let tsv = cells_tsv(&cells());
        let lines: Vec<_> = tsv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[1], "door-key-15__dqn__ad__11\tdoor-key-15\tdqn\tad\t11");
    }

    #[test]
    fn manifest_lists_cells_with_arguments() {
        let m = manifest(&cells(), &inv(), &SlurmOptions::default());
        assert_eq!(m["profile"], "smoke");
        assert_eq!(m["cairn"], "/opt/cairn/bin/cairn");
        let c = &m["cells"][2];
        assert_eq!(c["array_index"], 2);
        assert_eq!(c["run_dir"], "/scratch/runs/door-key-15__dqn__adae__11");
        let args: Vec<_> = c["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
        assert_eq!(
            args,
            [
                "train",
                "--task",
                "door-key-15",
                "--algo",
                "dqn",
                "--variant",
                "adae",
                "--seed",
                "11",
                "--profile",
                "smoke",
                "--out",
                "/scratch/runs",
                "--epochs",
                "2"
            ]
        );
    }

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("/a/b-c_d.e"), "/a/b-c_d.e");
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), r"'it'\''s'");
        assert_eq!(sh_quote(""), "''");
    }
}
