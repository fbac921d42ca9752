//! Decompositions inferred from a few successful episodes: abstract demonstrations without writing a
//! decomposition by hand (the paper's first named future work, "automated task decomposition").
//!
//! From k >= 1 successful episodes (per state the observation, the achieved goal and the desired goal, with the
//! env's layouts and success threshold: [`Episodes`]) [`infer`] writes a [`cairn_demo::Decomposition`] in the
//! existing language, whose last subgoal is the final task: the order in which goal components settle at their
//! final values, contacts before an object moves (`{ now = "block", offset = [..] }`), references to observation
//! entries (`{ observation = "key" }`), via-points nearly every episode passes (`{ constant = [..] }`) and values held
//! during a stage (a closed gripper's width). [`to_toml`] writes it with each subgoal's evidence as a comment.
//! Inference is deterministic: the same episodes give the same file. The episodes come from a task's scripted
//! solver ([`record`], clean or noisy) or from a file of recorded episodes ([`Episodes::read_file`], JSON lines).
//!
//! ```
//! use cairn_decompose::{Episodes, RecordedEpisode, infer, to_toml};
//! use cairn_env::Layout;
//!
//! // A pointer that must first visit a fixed station at (1, 1), then reach a goal that varies by episode.
//! let path = |goal: [f32; 2]| -> Vec<Vec<f32>> {
//!     let mut points = Vec::new();
//!     for i in 0..=10 { let s = i as f32 / 10.0; points.push(vec![s, s]); }          // to the station
//!     for _ in 0..3 { points.push(vec![1.0, 1.0]); }                                  // a pause there
//!     for i in 1..=10 { let s = i as f32 / 10.0; points.push(vec![1.0 + s * (goal[0] - 1.0), 1.0 + s * (goal[1] - 1.0)]); }
//!     for _ in 0..3 { points.push(goal.to_vec()); }
//!     points
//! };
//! let episode = |goal: [f32; 2]| {
//!     let achieved = path(goal);
//!     RecordedEpisode {
//!         observations: achieved.clone(),
//!         desired_goals: vec![goal.to_vec(); achieved.len()],
//!         achieved_goals: achieved,
//!         actions: Vec::new(), // inference needs none
//!     }
//! };
//! let episodes = Episodes {
//!     task: Some("station".into()),
//!     observation_layout: Layout::new([("pointer", 2)])?,
//!     goal_layout: Layout::new([("pointer", 2)])?,
//!     success_threshold: 0.05,
//!     action_dim: None,
//!     episodes: vec![episode([2.0, 0.0]), episode([0.0, 2.5]), episode([3.0, 3.0])],
//! };
//! let inferred = infer(&episodes)?;
//! let subgoals = &inferred.decomposition.subgoals;
//! assert_eq!(subgoals.len(), 2, "the station, then the final task");
//! assert_eq!(subgoals[0].goal["pointer"].to_string(), "{ constant = [1.0, 1.0] }");
//! assert!(to_toml(&inferred).contains("in 3 of 3 episodes"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod context;
mod episodes;
mod infer;
mod keyframes;
mod record;

use std::fmt::Write as _;

pub use episodes::{Episodes, FORMAT, RecordedEpisode, VERSION};
pub use infer::{Evidence, Inferred, MERGE, QUORUM, infer};
pub use record::{Acting, RecordOptions, record, record_acting};

/// What can go wrong while recording, reading or inferring.
#[derive(Debug, thiserror::Error)]
pub enum DecomposeError {
    /// No episode ends at its final goal, so nothing shows how the task is done.
    #[error("no successful episode among {episodes}: inference needs at least one that ends at its final goal")]
    NoSuccessfulEpisode {
        /// The episodes given.
        episodes: usize,
    },
    /// An episode that does not fit the layouts, or is too short.
    #[error("episode {episode}, step {step}: {message}")]
    Episode {
        /// The episode (from 0).
        episode: usize,
        /// The step (from 0).
        step: usize,
        /// What is wrong.
        message: String,
    },
    /// A file of episodes that does not parse.
    #[error("`{file}`, line {line}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The line (from 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file that cannot be read or written.
    #[error("`{path}`: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The task has no scripted solver to record from.
    #[error("task `{task}` has no scripted solver: record episodes another way and pass them as a file")]
    NoSolver {
        /// The task.
        task: String,
    },
    /// The task has no closed-loop expert to record from (`--closed-loop`).
    #[error("task `{task}` has no closed-loop expert: record it open loop (its plan replayed), or from a file")]
    NoExpert {
        /// The task.
        task: String,
    },
    /// Too few of the solver's episodes succeeded (noisy actions make open-loop solvers fail).
    #[error("task `{task}`: {got} of {wanted} episodes succeeded in {tried} tries; lower the noise or ask for fewer")]
    TooFewSuccesses {
        /// The task.
        task: String,
        /// Episodes asked for.
        wanted: usize,
        /// Episodes that succeeded.
        got: usize,
        /// Seeds tried.
        tried: usize,
    },
    /// An episode without actions where they are needed (motion-level demonstrations replay them).
    #[error(
        "episode {episode} has no actions: motion-level demonstrations replay the action of every step (record \
         them with `cairn record`, or write `action` on every step but the last)"
    )]
    NoActions {
        /// The episode (from 0).
        episode: usize,
    },
    /// The inferred decomposition does not bind against the env (a bug of inference; the message says why).
    #[error("the inferred decomposition does not bind: {0}")]
    Bind(String),
}

/// The decomposition as a TOML file, each subgoal with its evidence as a comment.
#[must_use]
pub fn to_toml(inferred: &Inferred) -> String {
    let mut out = String::new();
    let task = inferred.decomposition.task.as_deref().unwrap_or("an env");
    let _ = writeln!(
        out,
        "# Inferred by cairn-decompose from {} successful episode(s) of {task}{}.",
        inferred.used,
        if inferred.unsuccessful > 0 {
            format!(" ({} unsuccessful passed over)", inferred.unsuccessful)
        } else {
            String::new()
        }
    );
    let _ = writeln!(out, "# Each subgoal says what it rests on: what was seen, in how many episodes, where in them.");
    if let Some(task) = &inferred.decomposition.task {
        let _ = writeln!(out, "task = \"{task}\"");
    }
    for (subgoal, evidence) in inferred.decomposition.subgoals.iter().zip(&inferred.evidence) {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "# {}: in {} of {} episodes, at {:.0} % of the episode (spread {:.0} %).",
            evidence.what,
            evidence.episodes,
            evidence.of,
            100.0 * evidence.at,
            100.0 * evidence.spread
        );
        let _ = writeln!(out, "[[subgoal]]");
        if let Some(name) = &subgoal.name {
            let _ = writeln!(out, "name = \"{name}\"");
        }
        let _ = writeln!(out, "[subgoal.goal]");
        for (component, source) in &subgoal.goal {
            let _ = writeln!(out, "{component} = {source}");
        }
    }
    out
}

/// Infers a decomposition from `episodes` and checks it binds against their layouts: the decomposition and its
/// TOML text.
///
/// # Errors
/// As [`infer`]; [`DecomposeError::Bind`] if the result does not bind (which would be a bug of inference).
pub fn decompose(episodes: &Episodes) -> Result<(Inferred, String), DecomposeError> {
    let inferred = infer(episodes)?;
    let text = to_toml(&inferred);
    let parsed = cairn_demo::Decomposition::from_toml_str(&text).map_err(|e| DecomposeError::Bind(e.to_string()))?;
    parsed
        .bind(&episodes.goal_layout, &episodes.observation_layout)
        .map_err(|e| DecomposeError::Bind(e.to_string()))?;
    Ok((inferred, text))
}
