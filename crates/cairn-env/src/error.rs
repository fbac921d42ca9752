//! The error type of every environment.

/// What can go wrong when talking to a goal-conditioned environment.
///
/// Every variant names the offending value, so a caller can report it without more context. An environment that
/// returns an error leaves its state exactly as it was before the call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// The action has the wrong number of entries.
    #[error("action has {got} entries, the action space `{space}` expects {expected}")]
    ActionLength {
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
        /// The action space, in words.
        space: String,
    },
    /// An action entry is NaN or infinite.
    #[error("action entry {index} is {value}, which is not a finite number")]
    NonFiniteAction {
        /// Index of the bad entry.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A discrete action is not an integer in `0..n`.
    #[error("discrete action {value} is not an integer in 0..{n}")]
    InvalidDiscreteAction {
        /// The value given.
        value: f32,
        /// Number of actions.
        n: usize,
    },
    /// A goal has the wrong number of entries.
    #[error("goal has {got} entries, the goal layout expects {expected}")]
    GoalLength {
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A goal entry is NaN or infinite.
    #[error("goal entry {index} is {value}, which is not a finite number")]
    NonFiniteGoal {
        /// Index of the bad entry.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// `step` was called on an episode that already ended (terminated or truncated) and has not been reset.
    ///
    /// Only `step` raises it: `set_desired_goal` and `observe` stay allowed until the next reset.
    #[error("the episode ended after {steps} steps; call reset before stepping again")]
    EpisodeOver {
        /// Steps taken in the finished episode.
        steps: usize,
    },
    /// A call that needs an episode (`step`, `set_desired_goal`, `observe`, or a helper reading the env's state) was
    /// made before the first `reset`.
    ///
    /// ```
    /// use cairn_env::EnvError;
    /// let err = EnvError::NotReset { call: "set_desired_goal" };
    /// assert_eq!(err.to_string(), "set_desired_goal called before the first reset");
    /// ```
    #[error("{call} called before the first reset")]
    NotReset {
        /// The call that failed, e.g. `step` or `set_desired_goal`.
        call: &'static str,
    },
    /// A goal layout names the same component twice or has a zero-width component.
    #[error("invalid layout: {0}")]
    InvalidLayout(String),
    /// A component name is not part of a layout.
    #[error("layout has no component named `{name}` (it has: {known})")]
    UnknownComponent {
        /// The name asked for.
        name: String,
        /// The names the layout has, comma separated.
        known: String,
    },
    /// An environment parameter is outside its allowed range.
    #[error("parameter `{name}` = {value} is out of range: {allowed}")]
    InvalidParameter {
        /// The parameter.
        name: String,
        /// Its value, in words.
        value: String,
        /// The allowed values, in words.
        allowed: String,
    },
    /// An environment broke the [`crate::GoalEnv`] contract (reported by [`crate::conformance::check_env`]).
    #[error("contract violated: {0}")]
    Contract(String),
}
