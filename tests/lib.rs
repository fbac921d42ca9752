//! Cairn's end-to-end tests, as a user's own crate sees Cairn: only the public APIs of the library crates and the
//! `cairn` and `cargo xtask` commands. What belongs here and what stays beside a crate is in `ARCHITECTURE.md`
//! ("Tests"). The tests:
//!
//! - `own_goal_env.rs`: a goal env written in this crate ([`button_room`]), checked with `check_env`, bound to its
//!   own decomposition file, its episodes in a HER replay, and trained through `Trainer` with and without
//!   abstract demonstrations;
//! - `inferred_decomposition.rs`: the same env given only its recorded episodes (through a file): the decomposition
//!   `cairn-decompose` infers from them binds, and trains abstract demonstrations ahead of vanilla HER;
//! - `readme_flow.rs`: the README's main job on the smoke profile, `ablate` then `report`;
//! - `train_kill_resume_eval.rs`: `cairn train` killed, resumed and evaluated;
//! - `committed_runs.rs`: every run directory under `docs/results/` reads with today's code, and every committed
//!   `report.md` is what `cargo xtask report` writes from its runs today;
//! - `results_text.rs`: the tables of `docs/results.md` marked `<!-- check: ... -->` say what the committed runs'
//!   files say (final, last-5 and best success, first epochs at a threshold, final evaluations).
//!
//! The Python package's tests are pytest's, in `crates/cairn-py/tests/python/` (run by
//! `crates/cairn-py/tests/python.sh`, which `.ci/run` calls after `cargo test --workspace`).
//!
//! ```
//! let room = cairn_tests::button_room::ButtonRoom::new();
//! assert_eq!(cairn_env::GoalEnv::spec(&room).goal_dim(), 3);
//! ```

#![warn(missing_docs)]

pub mod button_room;
pub mod room_runs;

use std::path::PathBuf;

/// A binary of the workspace that `cargo test --workspace` builds beside the test binaries (`target/debug/NAME`):
/// `cairn` and `xtask`. Building one with `-p` would unify features differently and rebuild burn, so the tests
/// use these and say how to make them when one is missing.
///
/// # Panics
/// When the binary is missing.
#[must_use]
pub fn workspace_binary(name: &str) -> PathBuf {
    let test = std::env::current_exe().expect("the test binary's path");
    // target/debug/deps/<test>-<hash> -> target/debug/<name>
    let path = test.parent().and_then(std::path::Path::parent).expect("target/debug").join(name);
    assert!(path.is_file(), "{} is missing: run the end-to-end tests with `cargo test --workspace`", path.display());
    path
}

/// The workspace's root directory.
#[must_use]
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the workspace root").to_path_buf()
}
