//! The ablation matrix: algorithms x tasks x variants x seeds, restricted to the pairs that make sense (DQN on the
//! DoorKey grids, DDPG and SAC on the manipulation tasks).

use std::fmt;

use anyhow::{Result, bail};
use clap::ValueEnum;

pub use super::registry::Registry;

/// A task, spelled as `cairn train --task` knows it; the catalogue ([`Registry`]) says which exist.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TaskName(pub String);

/// An algorithm, spelled as `cairn train --algo` knows it; the catalogue says which tasks it runs on.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Algo(pub String);

macro_rules! named {
    ($($t:ident),*) => {$(
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }
        impl std::str::FromStr for $t {
            type Err = std::convert::Infallible;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Ok(Self(s.to_string()))
            }
        }
    )*};
}
named!(TaskName, Algo);

/// A variant of the paper's ablation, spelled as `cairn train --variant` knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum)]
pub enum Variant {
    /// HER alone.
    Vanilla,
    /// Abstract demonstrations.
    Ad,
    /// Adaptive exploration alone (not in the default matrix; only when asked for explicitly).
    Ae,
    /// Abstract demonstrations and adaptive exploration.
    Adae,
    /// Motion-level demonstrations alone (not in the default matrix).
    Mo,
    /// Abstract and motion-level demonstrations (not in the default matrix).
    Admo,
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.to_possible_value().expect("no skipped values").get_name())
    }
}

impl Variant {
    /// The variants of the default matrix (`ae`, `mo` and `admo` only when asked for).
    pub const DEFAULT: [Variant; 3] = [Variant::Vanilla, Variant::Ad, Variant::Adae];
}

/// The number of seeds when neither `--seeds` nor the profile's `[ablate] seeds` says.
pub const DEFAULT_SEEDS: u32 = 3;

/// The seed of the `i`-th run (from 0), as in the reference: 11, 22, 33, ...
#[must_use]
pub fn seed(i: u32) -> u64 {
    11 * (u64::from(i) + 1)
}

/// One cell of the matrix: one `cairn train` run.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Cell {
    /// The task.
    pub task: TaskName,
    /// The algorithm.
    pub algo: Algo,
    /// The variant.
    pub variant: Variant,
    /// The seed.
    pub seed: u64,
}

impl Cell {
    /// The run directory's name, `task__algo__variant__seed` (docs/run-directory.md).
    #[must_use]
    pub fn name(&self) -> String {
        cairn_run_dir::RunName::new(self.task.to_string(), self.algo.to_string(), self.variant.to_string(), self.seed)
            .to_string()
    }
}

/// Which algorithms, tasks and variants and how many seeds, after command line and profile defaults are merged.
/// `None` means "the default".
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Selection {
    /// Algorithms, or all of them.
    pub algos: Option<Vec<Algo>>,
    /// Tasks, or all of them.
    pub tasks: Option<Vec<TaskName>>,
    /// Variants, or [`Variant::DEFAULT`].
    pub variants: Option<Vec<Variant>>,
    /// Number of seeds, or [`DEFAULT_SEEDS`].
    pub seeds: Option<u32>,
}

impl Selection {
    /// This selection with every unset field taken from `fallback`.
    #[must_use]
    pub fn or(self, fallback: &Selection) -> Selection {
        Selection {
            algos: self.algos.or_else(|| fallback.algos.clone()),
            tasks: self.tasks.or_else(|| fallback.tasks.clone()),
            variants: self.variants.or_else(|| fallback.variants.clone()),
            seeds: self.seeds.or(fallback.seeds),
        }
    }
}

fn dedup<T: PartialEq + Clone>(items: &[T]) -> Vec<T> {
    let mut out = Vec::new();
    for item in items {
        if !out.contains(item) {
            out.push(item.clone());
        }
    }
    out
}

fn list<T: fmt::Display>(items: &[T]) -> String {
    items.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
}

/// The matrix's cells, and notes about explicitly chosen algorithms or tasks that pair with nothing chosen.
///
/// Order: seed-major (every configuration of seed 11 first, then 22, ...), then task, algorithm and variant in the
/// order given, so a partial run already covers the whole matrix once.
///
/// # Errors
///
/// When no valid cell remains (e.g. `--algos dqn --tasks chest-push`), a task or an algorithm the catalogue does
/// not know, or `seeds` is 0 or a list is empty.
pub fn expand(selection: &Selection, registry: &Registry) -> Result<(Vec<Cell>, Vec<String>)> {
    let algos = dedup(&selection.algos.clone().unwrap_or_else(|| registry.algorithms()));
    let tasks = dedup(&selection.tasks.clone().unwrap_or_else(|| registry.paper_tasks()));
    let variants = dedup(selection.variants.as_deref().unwrap_or(&Variant::DEFAULT));
    let seeds = selection.seeds.unwrap_or(DEFAULT_SEEDS);
    if algos.is_empty() || tasks.is_empty() || variants.is_empty() {
        bail!("the algorithm, task and variant lists must not be empty");
    }
    if seeds == 0 {
        bail!("the number of seeds must be at least 1");
    }
    registry.check(&tasks, &algos)?;
    let pairs: Vec<(TaskName, Algo)> = tasks
        .iter()
        .flat_map(|t| algos.iter().filter(|a| registry.pairs(t, a)).map(|a| (t.clone(), a.clone())))
        .collect();
    if pairs.is_empty() {
        let runs: Vec<String> = algos.iter().map(|a| format!("{a} runs on {}", registry.tasks_of(a))).collect();
        bail!("no valid cell: algorithms {} with tasks {} ({})", list(&algos), list(&tasks), runs.join("; "));
    }
    let mut notes = Vec::new();
    if selection.algos.is_some() {
        for a in algos.iter().filter(|a| !pairs.iter().any(|(_, pa)| pa == *a)) {
            notes.push(format!("{a} pairs with none of the chosen tasks ({}): no cell for it", list(&tasks)));
        }
    }
    if selection.tasks.is_some() {
        for t in tasks.iter().filter(|t| !pairs.iter().any(|(pt, _)| pt == *t)) {
            notes.push(format!("{t} pairs with none of the chosen algorithms ({}): no cell for it", list(&algos)));
        }
    }
    // Motion-level demonstrations need continuous actions and a scripted solver to record from.
    let motion = |v: &Variant| matches!(v, Variant::Mo | Variant::Admo);
    if variants.iter().any(motion) {
        let mut without: Vec<&TaskName> = pairs.iter().map(|(t, _)| t).filter(|t| !registry.demonstrable(t)).collect();
        without.dedup();
        for t in without {
            notes.push(format!("{t} cannot replay motion-level demonstrations: no mo or admo cell for it"));
        }
    }
    let mut cells = Vec::new();
    for i in 0..seeds {
        for (task, algo) in &pairs {
            for &variant in variants.iter().filter(|v| !motion(v) || registry.demonstrable(task)) {
                cells.push(Cell { task: task.clone(), algo: algo.clone(), variant, seed: seed(i) });
            }
        }
    }
    if cells.is_empty() {
        bail!("no valid cell: the chosen variants need tasks with continuous actions and a scripted solver");
    }
    Ok((cells, notes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ablate::registry::paper_registry;

    fn task(name: &str) -> TaskName {
        TaskName(name.into())
    }

    fn algo(name: &str) -> Algo {
        Algo(name.into())
    }

    #[test]
    fn default_matrix_is_the_papers() {
        let (cells, notes) = expand(&Selection::default(), &paper_registry()).unwrap();
        // (3 DoorKey x DQN + 3 manipulation x 2) x 3 variants x 3 seeds.
        assert_eq!(cells.len(), (3 + 6) * 3 * 3);
        assert!(notes.is_empty());
        assert_eq!(cells[0].name(), "door-key-15__dqn__vanilla__11");
        assert_eq!(cells.last().unwrap().name(), "block-stack__sac__adae__33");
        assert!(cells.iter().all(|c| paper_registry().pairs(&c.task, &c.algo)));
        assert!(cells.iter().all(|c| c.variant != Variant::Ae));
        let mut names: Vec<_> = cells.iter().map(Cell::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cells.len());
    }

    #[test]
    fn seeds_are_the_references() {
        let sel =
            Selection { algos: Some(vec![algo("dqn")]), tasks: Some(vec![task("door-key-15")]), ..Default::default() };
        let sel = Selection { variants: Some(vec![Variant::Ad]), seeds: Some(5), ..sel };
        let (cells, _) = expand(&sel, &paper_registry()).unwrap();
        assert_eq!(cells.iter().map(|c| c.seed).collect::<Vec<_>>(), [11, 22, 33, 44, 55]);
    }

    #[test]
    fn filters_restrict_and_pair() {
        let sel = Selection {
            algos: Some(vec![algo("sac"), algo("dqn"), algo("sac")]),
            tasks: Some(vec![task("chest-push"), task("door-key-25")]),
            variants: Some(vec![Variant::Ae]),
            seeds: Some(1),
        };
        let (cells, notes) = expand(&sel, &paper_registry()).unwrap();
        let names: Vec<_> = cells.iter().map(Cell::name).collect();
        assert_eq!(names, ["chest-push__sac__ae__11", "door-key-25__dqn__ae__11"]);
        assert!(notes.is_empty());
    }

    #[test]
    fn an_algo_with_no_task_is_noted() {
        let sel = Selection {
            algos: Some(vec![algo("dqn"), algo("ddpg")]),
            tasks: Some(vec![task("door-key-15")]),
            seeds: Some(1),
            ..Default::default()
        };
        let (cells, notes) = expand(&sel, &paper_registry()).unwrap();
        assert_eq!(cells.len(), 3);
        assert_eq!(notes.len(), 1);
        assert!(notes[0].starts_with("ddpg pairs with none"), "{notes:?}");
    }

    #[test]
    fn no_valid_cell_is_an_error() {
        let sel =
            Selection { algos: Some(vec![algo("dqn")]), tasks: Some(vec![task("chest-push")]), ..Default::default() };
        let err = expand(&sel, &paper_registry()).unwrap_err().to_string();
        assert!(err.contains("no valid cell"), "{err}");
        assert!(err.contains("dqn") && err.contains("chest-push"), "{err}");
    }

    #[test]
    fn zero_seeds_and_empty_lists_are_errors() {
        assert!(expand(&Selection { seeds: Some(0), ..Default::default() }, &paper_registry()).is_err());
        assert!(expand(&Selection { variants: Some(vec![]), ..Default::default() }, &paper_registry()).is_err());
        // Motion-level demonstrations: no DoorKey cell (discrete), no point-reach cell (no solver), each said.
        let motion =
            Selection { variants: Some(vec![Variant::Ad, Variant::Admo]), seeds: Some(1), ..Default::default() };
        let (cells, notes) = expand(&motion, &paper_registry()).unwrap();
        assert_eq!(cells.iter().filter(|c| c.variant == Variant::Admo).count(), 3 * 2, "{cells:?}");
        assert_eq!(cells.iter().filter(|c| c.variant == Variant::Ad).count(), 3 + 3 * 2);
        assert_eq!(notes.iter().filter(|n| n.contains("motion-level")).count(), 3, "{notes:?}");
        let dqn_only =
            Selection { algos: Some(vec![algo("dqn")]), variants: Some(vec![Variant::Mo]), ..Default::default() };
        assert!(expand(&dqn_only, &paper_registry()).is_err());
    }

    #[test]
    fn names_match_the_cli_spelling() {
        assert_eq!(task("door-key-35").to_string(), "door-key-35");
        assert_eq!("chest-pick".parse::<TaskName>().unwrap(), task("chest-pick"));
        assert_eq!(Variant::Adae.to_string(), "adae");
        assert_eq!(algo("ddpg").to_string(), "ddpg");
    }

    #[test]
    fn unknown_names_are_errors_naming_the_catalogues() {
        let sel = Selection { tasks: Some(vec![task("door-key-45")]), ..Default::default() };
        let err = expand(&sel, &paper_registry()).unwrap_err().to_string();
        assert!(err.contains("door-key-45") && err.contains("door-key-35"), "{err}");
    }

    #[test]
    fn selection_falls_back_field_by_field() {
        let cli = Selection { seeds: Some(2), ..Default::default() };
        let profile = Selection { seeds: Some(1), tasks: Some(vec![task("door-key-15")]), ..Default::default() };
        let merged = cli.or(&profile);
        assert_eq!(merged.seeds, Some(2));
        assert_eq!(merged.tasks, Some(vec![task("door-key-15")]));
        assert_eq!(merged.algos, None);
    }
}
