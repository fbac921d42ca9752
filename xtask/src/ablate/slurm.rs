//! `--emit slurm`: the matrix as a Slurm job array.
//!
//! Writes, under `OUT/slurm/`:
//! - `ablate.sbatch`: `#SBATCH --array=0-(N-1)`; array task `i` reads line `i + 1` of `cells.tsv` and runs `cairn
//!   train ... --continue` for its cell, which starts it, resumes it or leaves it finished as its run directory's
//!   files say (`cairn_run_dir::RunDir::state`), appending the trainer's output to `RUN_DIR/train.log`. The script's
//!   body is `ablate.sbatch.sh` beside this file. Resubmitting the same script after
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

/// The body of `ablate.sbatch` after its `#SBATCH` lines, with `@NAME@` words to fill in.
const BODY: &str = include_str!("ablate.sbatch.sh");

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
    let extra = inv.epochs.map_or_else(String::new, |e| format!("--epochs {e}"));
    // The body is a script of its own (checked by shellcheck in CI); its `@NAME@` words are filled in here. Its
    // first line (the shebang) is this file's.
    let body = BODY.split_once('\n').map_or(BODY, |(_, rest)| rest);
    let filled = [
        ("@PROFILE_NAME@", inv.profile.clone()),
        ("@CAIRN@", sh_quote(&inv.cairn.display().to_string())),
        ("@OUT@", sh_quote(&inv.out.display().to_string())),
        ("@WORKDIR@", sh_quote(&inv.workdir.display().to_string())),
        ("@PROFILE@", sh_quote(&inv.profile)),
        ("@EXTRA@", extra),
        ("@MAX_REQUEUES@", opts.max_requeues.to_string()),
    ]
    .iter()
    .fold(body.to_string(), |text, (word, value)| text.replace(word, value));
    s.push_str(&filled);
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
    use crate::ablate::matrix::{Algo, TaskName, Variant};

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
            .map(|variant| Cell { task: TaskName("door-key-15".into()), algo: Algo("dqn".into()), variant, seed: 11 })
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
        assert!(text.contains(r#"--continue "${extra[@]}")"#), "{text}");
        let words = ["@PROFILE_NAME@", "@CAIRN@", "@OUT@", "@WORKDIR@", "@PROFILE@", "@EXTRA@", "@MAX_REQUEUES@"];
        assert!(words.iter().all(|w| BODY.contains(w) && !text.contains(w)), "every word filled in:\n{text}");
        assert!(text.contains(r#"scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}""#));
        assert!(text.contains(r#""$run_dir/train.log""#));
        // The #SBATCH lines must all come before the first command, or sbatch ignores them.
        let first_command = text.lines().position(|l| l.starts_with("set ")).unwrap();
        assert!(text.lines().skip(first_command).all(|l| !l.starts_with("#SBATCH")));
    }

    #[test]
    fn the_written_script_passes_shellcheck_where_it_is_installed() {
        let Ok(version) = std::process::Command::new("shellcheck").arg("--version").output() else {
            eprintln!("shellcheck is not installed; skipped (CI installs it)");
            return;
        };
        assert!(version.status.success());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ablate.sbatch");
        std::fs::write(&path, sbatch_text(3, &inv(), &SlurmOptions { cpus_per_task: 1, ..Default::default() }))
            .unwrap();
        let out = std::process::Command::new("shellcheck").arg(&path).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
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
