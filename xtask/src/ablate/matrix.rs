//! The ablation matrix: algorithms x tasks x variants x seeds, restricted to the pairs that make sense (DQN on the
//! DoorKey grids, DDPG and SAC on the manipulation tasks).

use std::fmt;

use anyhow::{Result, bail};
use clap::ValueEnum;

/// A task, spelled as `cairn train --task` knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum)]
pub enum Task {
    /// DoorKey on a 15 x 15 grid.
    #[value(name = "door-key-15")]
    DoorKey15,
    /// DoorKey on a 25 x 25 grid.
    #[value(name = "door-key-25")]
    DoorKey25,
    /// DoorKey on a 35 x 35 grid.
    #[value(name = "door-key-35")]
    DoorKey35,
    /// Open a chest's lid, push the block in.
    ChestPush,
    /// Open a chest's lid, pick the block and place it in.
    ChestPick,
    /// Stack two blocks.
    BlockStack,
}

/// An algorithm, spelled as `cairn train --algo` knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum)]
pub enum Algo {
    /// DQN, for the discrete DoorKey tasks.
    Dqn,
    /// DDPG, for the continuous manipulation tasks.
    Ddpg,
    /// SAC, for the continuous manipulation tasks.
    Sac,
}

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
}

macro_rules! display_as_value {
    ($($t:ty),*) => {$(
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.to_possible_value().expect("no skipped values").get_name())
            }
        }
    )*};
}
display_as_value!(Task, Algo, Variant);

impl Task {
    /// Every task, in the matrix's order.
    pub const ALL: [Task; 6] =
        [Task::DoorKey15, Task::DoorKey25, Task::DoorKey35, Task::ChestPush, Task::ChestPick, Task::BlockStack];

    /// Whether the task is a DoorKey grid (discrete actions) rather than a manipulation task.
    #[must_use]
    pub fn is_door_key(self) -> bool {
        matches!(self, Task::DoorKey15 | Task::DoorKey25 | Task::DoorKey35)
    }
}

impl Algo {
    /// Every algorithm, in the matrix's order.
    pub const ALL: [Algo; 3] = [Algo::Dqn, Algo::Ddpg, Algo::Sac];

    /// Whether this algorithm runs on this task: DQN only on DoorKey, DDPG and SAC only on manipulation tasks.
    #[must_use]
    pub fn pairs_with(self, task: Task) -> bool {
        match self {
            Algo::Dqn => task.is_door_key(),
            Algo::Ddpg | Algo::Sac => !task.is_door_key(),
        }
    }
}

impl Variant {
    /// The variants of the default matrix (`ae` only when asked for).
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Cell {
    /// The task.
    pub task: Task,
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
    pub tasks: Option<Vec<Task>>,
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

fn dedup<T: PartialEq + Copy>(items: &[T]) -> Vec<T> {
    let mut out = Vec::new();
    for &item in items {
        if !out.contains(&item) {
            out.push(item);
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
/// When no valid cell remains (e.g. `--algos dqn --tasks chest-push`), or `seeds` is 0 or a list is empty.
pub fn expand(selection: &Selection) -> Result<(Vec<Cell>, Vec<String>)> {
    let algos = dedup(selection.algos.as_deref().unwrap_or(&Algo::ALL));
    let tasks = dedup(selection.tasks.as_deref().unwrap_or(&Task::ALL));
    let variants = dedup(selection.variants.as_deref().unwrap_or(&Variant::DEFAULT));
    let seeds = selection.seeds.unwrap_or(DEFAULT_SEEDS);
    if algos.is_empty() || tasks.is_empty() || variants.is_empty() {
        bail!("the algorithm, task and variant lists must not be empty");
    }
    if seeds == 0 {
        bail!("the number of seeds must be at least 1");
    }
    let pairs: Vec<(Task, Algo)> =
        tasks.iter().flat_map(|&t| algos.iter().filter(move |a| a.pairs_with(t)).map(move |&a| (t, a))).collect();
    if pairs.is_empty() {
        bail!(
            "no valid cell: algorithms {} with tasks {} (dqn pairs only with door-key-15/25/35, ddpg and sac only \
             with chest-push, chest-pick and block-stack)",
            list(&algos),
            list(&tasks)
        );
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
    let mut cells = Vec::new();
    for i in 0..seeds {
        for &(task, algo) in &pairs {
            for &variant in &variants {
                cells.push(Cell { task, algo, variant, seed: seed(i) });
            }
        }
    }
    Ok((cells, notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matrix_is_the_papers() {
        let (cells, notes) = expand(&Selection::default()).unwrap();
        // (3 DoorKey x DQN + 3 manipulation x 2) x 3 variants x 3 seeds.
        assert_eq!(cells.len(), (3 + 6) * 3 * 3);
        assert!(notes.is_empty());
        assert_eq!(cells[0].name(), "door-key-15__dqn__vanilla__11");
        assert_eq!(cells.last().unwrap().name(), "block-stack__sac__adae__33");
        assert!(cells.iter().all(|c| c.algo.pairs_with(c.task)));
        assert!(cells.iter().all(|c| c.variant != Variant::Ae));
        let mut names: Vec<_> = cells.iter().map(Cell::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cells.len());
    }

    #[test]
    fn seeds_are_the_references() {
        let sel = Selection { algos: Some(vec![Algo::Dqn]), tasks: Some(vec![Task::DoorKey15]), ..Default::default() };
        let sel = Selection { variants: Some(vec![Variant::Ad]), seeds: Some(5), ..sel };
        let (cells, _) = expand(&sel).unwrap();
        assert_eq!(cells.iter().map(|c| c.seed).collect::<Vec<_>>(), [11, 22, 33, 44, 55]);
    }

    #[test]
    fn filters_restrict_and_pair() {
        let sel = Selection {
            algos: Some(vec![Algo::Sac, Algo::Dqn, Algo::Sac]),
            tasks: Some(vec![Task::ChestPush, Task::DoorKey25]),
            variants: Some(vec![Variant::Ae]),
            seeds: Some(1),
        };
        let (cells, notes) = expand(&sel).unwrap();
        let names: Vec<_> = cells.iter().map(Cell::name).collect();
        assert_eq!(names, ["chest-push__sac__ae__11", "door-key-25__dqn__ae__11"]);
        assert!(notes.is_empty());
    }

    #[test]
    fn an_algo_with_no_task_is_noted() {
        let sel = Selection {
            algos: Some(vec![Algo::Dqn, Algo::Ddpg]),
            tasks: Some(vec![Task::DoorKey15]),
            seeds: Some(1),
            ..Default::default()
        };
        let (cells, notes) = expand(&sel).unwrap();
        assert_eq!(cells.len(), 3);
        assert_eq!(notes.len(), 1);
        assert!(notes[0].starts_with("ddpg pairs with none"), "{notes:?}");
    }

    #[test]
    fn no_valid_cell_is_an_error() {
        let sel = Selection { algos: Some(vec![Algo::Dqn]), tasks: Some(vec![Task::ChestPush]), ..Default::default() };
        let err = expand(&sel).unwrap_err().to_string();
        assert!(err.contains("no valid cell"), "{err}");
        assert!(err.contains("dqn") && err.contains("chest-push"), "{err}");
    }

    #[test]
    fn zero_seeds_and_empty_lists_are_errors() {
        assert!(expand(&Selection { seeds: Some(0), ..Default::default() }).is_err());
        assert!(expand(&Selection { variants: Some(vec![]), ..Default::default() }).is_err());
    }

    #[test]
    fn names_match_the_cli_spelling() {
        assert_eq!(Task::DoorKey35.to_string(), "door-key-35");
        assert_eq!(Task::BlockStack.to_string(), "block-stack");
        assert_eq!(Task::from_str("chest-pick", false).unwrap(), Task::ChestPick);
        assert_eq!(Variant::Adae.to_string(), "adae");
        assert_eq!(Algo::Ddpg.to_string(), "ddpg");
    }

    #[test]
    fn selection_falls_back_field_by_field() {
        let cli = Selection { seeds: Some(2), ..Default::default() };
        let profile = Selection { seeds: Some(1), tasks: Some(vec![Task::DoorKey15]), ..Default::default() };
        let merged = cli.or(&profile);
        assert_eq!(merged.seeds, Some(2));
        assert_eq!(merged.tasks, Some(vec![Task::DoorKey15]));
        assert_eq!(merged.algos, None);
    }
}
