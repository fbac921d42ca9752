//! Task decompositions as data, and the demonstrator of Cairn's abstract demonstrations (AD).
//!
//! An abstract demonstration hands the agent the right sequence of subgoals instead of actions: "open the lid",
//! "grasp the block", "carry it above the chest", "drop it in". This crate owns the two halves of that idea:
//!
//! - **Decompositions as data.** A [`Decomposition`] is a list of subgoals read from a TOML file; each subgoal says,
//!   per named component of the env's goal vector, where its value comes from. [`Decomposition::bind`] checks it
//!   against an env's goal and observation [`Layout`](cairn_env::Layout)s, and the resulting
//!   [`BoundDecomposition`] computes subgoal `k` in any state without allocating. No task-specific Rust code is
//!   needed to decompose a task; the paper's decompositions ship with their tasks (`cairn-grid`, `cairn-manip`).
//! - **The demonstrator.** [`DemonstratorConfig`] says which episodes of a cycle are demonstrated (the last
//!   `round(eta * n)`, eta = 0.75); an [`EpisodeTracker`] follows one episode, switching to the next subgoal when
//!   the current one is achieved; at the end it turns the recorded [`Episode`](cairn_env::Episode) into the nested
//!   prefix episodes the replay stores. [`Demonstrator`] bundles the two, and a [`Rollout`] (or
//!   [`record_episode`]) makes the calls of one demonstrated episode in their fixed order.
//! - **Tasks.** A [`Task`] pairs a way to build a goal env with its decomposition: what a trainer needs to train
//!   any [`GoalEnv`](cairn_env::GoalEnv) with abstract demonstrations.
//!
//! The crate depends only on `cairn-env` (plus serde, toml and thiserror): the gridworld and the rapier tasks
//! depend on it to ship their decompositions, the trainer to run the demonstrations.
//!
//! # The decomposition format
//!
//! A file is a sequence of `[[subgoal]]` tables, handed over in order; the **last one is the final task** and must
//! take every component from `"final"` (binding checks it). Each subgoal has an optional `name` (for reports and
//! errors) and a `goal` table giving one source per component of the env's goal layout, no more, no fewer. An
//! optional top-level `task` names the task the file was written for. Unknown keys anywhere are errors that name
//! the key and its line.
//!
//! ```toml
//! task = "chest-push"                 # optional, informative
//!
//! [[subgoal]]                          # subgoal 0 (subtask index 0)
//! name = "open-door"                   # optional
//! goal = { door = "final", block = "now", gripper = "now" }
//!
//! [[subgoal]]
//! name = "reach-block"
//! goal = { door = "final", block = "now", gripper = { now = "block", offset = [0.03, 0.0, 0.0] } }
//!
//! [[subgoal]]                          # the last subgoal: the final task
//! name = "push-in"
//! [subgoal.goal]                       # the same table, written out
//! door = "final"
//! block = "final"
//! gripper = "final"
//! ```
//!
//! The sources, for a goal component `c` of width `w`; every value is recomputed in every state, so "now" entries
//! follow the scene:
//!
//! | source | value |
//! |---|---|
//! | `c = "final"` | `c` of the final goal |
//! | `c = "now"` | `c` of the current achieved goal |
//! | `c = { final = "x" }` | goal component `x` of the final goal (`x` must have width `w`) |
//! | `c = { now = "x" }` | goal component `x` of the current achieved goal |
//! | `c = { observation = "x" }` | component `x` of the current *observation* (DoorKey's key and door cells) |
//! | `c = { constant = [..] }` | `w` fixed numbers |
//!
//! Every table form takes an optional `offset = [..]` of `w` numbers, added entrywise. Binding reports, naming the
//! subgoal (index and name) and the component: a component the goal layout does not have, a component without a
//! source, a source that refers to a missing goal or observation component, a referenced component, offset or
//! constant whose width is not `w`, non-finite numbers, and a last subgoal that is not the final goal.
//!
//! # Roles, not objects
//!
//! BlockStack stacks two blocks in a random order. A decomposition over *physical* blocks (block A, block B) would
//! need Rust code, or one file per order, to say which block goes down first. Instead the env names its goal
//! components by *role*: it puts the block that goes down first in `first_block` (target 1, on the table) and the
//! other in `second_block` (target 2, 3 cm above), and randomises which physical block plays which role. The
//! decomposition stays static data: "grasp `first_block`, put it on its target, grasp `second_block`, put it on
//! its target". The scheme extends to more blocks: with three, the env adds `third_block` and the file two more
//! subgoals in the same pattern.
//!
//! # The demonstrator
//!
//! - **Which episodes.** Of each cycle of `episodes_per_cycle` (16) episodes, the last `round(eta * n)` are
//!   demonstrated (eta 0.75: episodes 4 to 15, as in the reference); the others aim at the final goal with the
//!   last subtask index throughout ([`Plan::FinalGoal`]).
//! - **When to switch.** A demonstrated episode starts at subgoal 0. After every env step the current subgoal is
//!   recomputed in the new state and checked with the env's reward function (success: reward 0); if it holds, a
//!   switch is recorded at that step and the next subgoal becomes current, never past the last. At most one switch
//!   happens per step, as in the reference. The tracker gives the goal to show the agent
//!   ([`EpisodeTracker::desired_goal`]) and the subtask index ([`EpisodeTracker::subtask`]) in every state.
//! - **What to store.** For the `K` switches at steps `t_0 < ... < t_{K-1}`, the prefix `s_0 ..= s_{t_j}` labelled
//!   with subgoal `j` is an episode of its own; the whole episode labelled with the last subgoal given is the last
//!   one: `K + 1` nested prefixes. Labelling recomputes the desired goal of every state as that subgoal in that state
//!   (from the *final* goal passed in, since the env's desired goal was replaced during the demonstration) and sets
//!   every subtask index to the subgoal's index. The replay recomputes rewards from these desired goals.
//!
//! # Example
//!
//! Reach a point through the centre of the arena, with the `PointReach` test env of `cairn-env`:
//!
//! ```
//! use cairn_demo::{Decomposition, Demonstrator, DemonstratorConfig, record_episode};
//! use cairn_env::{GoalEnv, envs::PointReach};
//!
//! let decomposition = Decomposition::from_toml_str(r#"
//!     [[subgoal]]
//!     name = "centre"
//!     goal = { position = { constant = [0.0, 0.0] } }
//!
//!     [[subgoal]]
//!     name = "goal"
//!     goal = { position = "final" }
//! "#)?;
//! let mut env = PointReach::new();
//! let spec = env.spec().clone();
//! let demo = Demonstrator::new(
//!     DemonstratorConfig::default(),
//!     decomposition.bind(&spec.goal_layout, &spec.observation_layout)?,
//! )?;
//! assert!(!demo.is_demonstrated(0) && demo.is_demonstrated(15));
//!
//! // A perfect policy: straight at whatever goal it is shown.
//! let policy = |o: &cairn_env::GoalObservation| -> Vec<f32> {
//!     (0..2).map(|i| (o.desired_goal[i] - o.achieved_goal[i]) * 10.0).collect()
//! };
//! let (rollout, stored) = record_episode(&mut env, &demo, demo.plan(15), 7, policy)?;
//! // The centre is at most 10 steps away, so the switch happened; two episodes are stored.
//! let tracker = rollout.tracker();
//! let episode = rollout.episode().unwrap();
//! assert_eq!(tracker.switches().len(), 1);
//! assert_eq!(stored.len(), 2);
//! assert_eq!(stored[0].len(), tracker.switches()[0]);
//! assert!(stored[0].desired_goals.iter().all(|&v| v == 0.0)); // labelled "centre"
//! assert!(stored[0].subtasks.iter().all(|&k| k == 0));
//! assert_eq!(stored[1].len(), episode.len()); // the whole episode, labelled with the final goal
//! assert_eq!(stored[1].desired_goal(0), rollout.final_goal());
//! assert!(stored[1].subtasks.iter().all(|&k| k == 1));
//! assert_eq!(episode.terminated, false); // PointReach never terminates: its episodes are truncated
//! # Ok::<(), cairn_demo::DemoError>(())
//! ```

#![warn(missing_docs)]

mod bound;
mod config;
mod decomposition;
mod demonstrator;
mod error;
mod rollout;
mod task;

pub use bound::BoundDecomposition;
pub use config::DemonstratorConfig;
pub use decomposition::{Decomposition, Origin, Source, Subgoal};
pub use demonstrator::{Demonstrator, EpisodeTracker, Plan};
pub use error::DemoError;
pub use rollout::{Recording, Rollout, RolloutStep, record_episode};
pub use task::{ExpertEnv, Task};
