//! The `[ablate]` table of a profile file `profiles/<name>.toml`.
//!
//! The profile file belongs to the trainer (`cairn train --profile NAME` reads its per-task epochs and trainer
//! overrides); `cargo xtask ablate` reads only its optional `[ablate]` table, the default matrix for that profile.
//! Every key is optional; the command line's `--algos`, `--tasks`, `--variants` and `--seeds` override it key by key:
//!
//! ```toml
//! [ablate]
//! # Tasks of the default matrix, as `cairn train --task` spells them (default: all six).
//! tasks = ["door-key-15"]
//! # Algorithms: "dqn", "ddpg", "sac" (default: all three; each is paired only with the tasks it runs on).
//! algos = ["dqn"]
//! # Variants: "vanilla", "ad", "ae", "adae", "mo", "admo" (default: vanilla, ad, adae).
//! variants = ["vanilla", "ad", "adae"]
//! # Number of seeds: N gives seeds 11, 22, ..., 11 * N (default: 3).
//! seeds = 1
//! ```
//!
//! Any other key in `[ablate]`, or a value of the wrong type or spelling, is an error that names the key.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::ValueEnum;

use super::matrix::{Algo, Selection, TaskName};

/// The path of profile `name` under `profiles_dir`.
#[must_use]
pub fn path(profiles_dir: &Path, name: &str) -> PathBuf {
    profiles_dir.join(format!("{name}.toml"))
}

/// Reads the `[ablate]` table of profile `name` (an empty selection when the file has none).
///
/// # Errors
///
/// When the file is missing (the error names its path), is not TOML, or its `[ablate]` table has an unknown key or
/// a bad value.
pub fn read(profiles_dir: &Path, name: &str) -> Result<Selection> {
    let path = path(profiles_dir, name);
    if !path.is_file() {
        bail!("profile `{name}` not found: no file {}", path.display());
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("could not read {}", path.display()))?;
    parse(&text).with_context(|| format!("in profile {}", path.display()))
}

/// Parses the `[ablate]` table out of a profile file's text.
///
/// # Errors
///
/// As [`read`], less the file's absence.
pub fn parse(text: &str) -> Result<Selection> {
    let doc: toml::Table = text.parse().context("not valid TOML")?;
    let Some(table) = doc.get("ablate") else {
        return Ok(Selection::default());
    };
    let table = table.as_table().context("`ablate` must be a table")?;
    let mut sel = Selection::default();
    for (key, value) in table {
        match key.as_str() {
            "tasks" => sel.tasks = Some(strings(key, value)?.into_iter().map(TaskName).collect()),
            "algos" => sel.algos = Some(strings(key, value)?.into_iter().map(Algo).collect()),
            "variants" => sel.variants = Some(names(key, value)?),
            "seeds" => {
                let n =
                    value.as_integer().with_context(|| format!("`ablate.seeds` must be an integer, not {value}"))?;
                if n < 1 || n > i64::from(u32::MAX) {
                    bail!("`ablate.seeds` must be at least 1, not {n}");
                }
                sel.seeds = Some(n as u32);
            }
            other => bail!("unknown key `ablate.{other}` (known: tasks, algos, variants, seeds)"),
        }
    }
    Ok(sel)
}

/// An array of strings (task and algorithm names: the catalogue checks them when the matrix is expanded).
fn strings(key: &str, value: &toml::Value) -> Result<Vec<String>> {
    let items = value.as_array().with_context(|| format!("`ablate.{key}` must be an array of strings"))?;
    items
        .iter()
        .map(|item| {
            item.as_str().map(str::to_string).with_context(|| format!("`ablate.{key}` must be an array of strings"))
        })
        .collect()
}

fn names<T: ValueEnum>(key: &str, value: &toml::Value) -> Result<Vec<T>> {
    let items = value.as_array().with_context(|| format!("`ablate.{key}` must be an array of strings"))?;
    items
        .iter()
        .map(|item| {
            let s = item.as_str().with_context(|| format!("`ablate.{key}` must be an array of strings"))?;
            T::from_str(s, false).map_err(|_| {
                let known: Vec<_> = T::value_variants()
                    .iter()
                    .filter_map(|v| v.to_possible_value())
                    .map(|p| p.get_name().to_owned())
                    .collect();
                anyhow::anyhow!("`ablate.{key}`: unknown name `{s}` (known: {})", known.join(", "))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ablate::matrix::Variant;

    #[test]
    fn reads_every_key() {
        let sel = parse(
            r#"
            [trainer]
            epochs = 2
            [ablate]
            tasks = ["door-key-15", "chest-push"]
            algos = ["dqn"]
            variants = ["vanilla", "ae"]
            seeds = 2
            "#,
        )
        .unwrap();
        assert_eq!(sel.tasks, Some(vec![TaskName("door-key-15".into()), TaskName("chest-push".into())]));
        assert_eq!(sel.algos, Some(vec![Algo("dqn".into())]));
        assert_eq!(sel.variants, Some(vec![Variant::Vanilla, Variant::Ae]));
        assert_eq!(sel.seeds, Some(2));
    }

    #[test]
    fn no_table_is_no_selection() {
        assert_eq!(parse("[door-key-15]\nepochs = 3\n").unwrap(), Selection::default());
        assert_eq!(parse("").unwrap(), Selection::default());
    }

    #[test]
    fn errors_name_the_key() {
        let err = format!("{:#}", parse("[ablate]\nseed = 1\n").unwrap_err());
        assert!(err.contains("ablate.seed"), "{err}");
        let err = format!("{:#}", parse("[ablate]\nvariants = [\"vanila\"]\n").unwrap_err());
        assert!(err.contains("ablate.variants") && err.contains("vanila"), "{err}");
        let err = format!("{:#}", parse("[ablate]\ntasks = [1]\n").unwrap_err());
        assert!(err.contains("ablate.tasks"), "{err}");
        let err = format!("{:#}", parse("[ablate]\nseeds = 0\n").unwrap_err());
        assert!(err.contains("ablate.seeds"), "{err}");
        let err = format!("{:#}", parse("[ablate]\nalgos = \"dqn\"\n").unwrap_err());
        assert!(err.contains("ablate.algos"), "{err}");
    }

    #[test]
    fn a_missing_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let err = read(dir.path(), "nope").unwrap_err().to_string();
        assert!(err.contains(&dir.path().join("nope.toml").display().to_string()), "{err}");
    }
}
