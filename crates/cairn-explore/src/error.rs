//! The error type of the exploration crate.

/// What can go wrong when configuring or using an exploration strategy.
///
/// Every variant names the offending key or value. A method that returns an error leaves its inputs (the actions
/// to perturb, the adaptive record) exactly as they were.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExploreError {
    /// A configuration value or argument is outside its allowed range.
    #[error("`{key}` = {value} is out of range: {allowed}")]
    InvalidParameter {
        /// The configuration key or argument name.
        key: &'static str,
        /// Its value.
        value: f64,
        /// The allowed values, in words.
        allowed: &'static str,
    },
    /// A subtask index is not below the number of subtasks.
    #[error("subtask index {index} is out of range: there are {num_subtasks} subtasks (0..{num_subtasks})")]
    SubtaskOutOfRange {
        /// The index given.
        index: usize,
        /// Number of subtasks.
        num_subtasks: usize,
    },
    /// A success rate handed to the adaptive record is NaN, infinite or outside `[0, 1]`.
    #[error("success of subtask {index} is {value}, which is not a number in [0, 1]")]
    InvalidSuccess {
        /// The subtask.
        index: usize,
        /// The value given.
        value: f32,
    },
    /// The adaptive record was given a different number of success rates than it has subtasks.
    #[error("{got} success rates given, the adaptive record has {expected} subtasks")]
    SuccessCount {
        /// Number of subtasks of the record.
        expected: usize,
        /// Number of success rates given.
        got: usize,
    },
    /// An action has the wrong number of entries.
    #[error("action has {got} entries, the action space expects {expected}")]
    ActionLength {
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A policy action entry is NaN or infinite.
    #[error("action entry {index} is {value}, which is not a finite number")]
    NonFiniteAction {
        /// Index of the bad entry (within the batch for batched calls).
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A greedy discrete action is not below the number of actions.
    #[error("discrete action {action} is not in 0..{n}")]
    InvalidDiscreteAction {
        /// The action given.
        action: usize,
        /// Number of actions.
        n: usize,
    },
    /// An action box has a bound that is not finite, a lower bound above its upper bound, or bound vectors of
    /// different lengths.
    #[error("action box entry {index} has bounds [{low}, {high}], which is not a finite interval")]
    InvalidBounds {
        /// The entry.
        index: usize,
        /// Its lower bound (NaN when the lower bound vector is too short).
        low: f32,
        /// Its upper bound (NaN when the upper bound vector is too short).
        high: f32,
    },
    /// A batched call got a number of subtask indices that does not match the number of actions.
    #[error("{subtasks} subtask indices given for a batch of {actions} actions")]
    BatchLength {
        /// Number of actions in the batch.
        actions: usize,
        /// Number of subtask indices given.
        subtasks: usize,
    },
    /// The strategy does not act on this kind of action (a continuous strategy asked for a discrete action, or the
    /// reverse).
    #[error("strategy `{strategy}` acts on {handles} actions, not on {asked} ones")]
    WrongActionKind {
        /// The configured strategy.
        strategy: crate::Strategy,
        /// The kind of action it handles.
        handles: &'static str,
        /// The kind of action it was asked for.
        asked: &'static str,
    },
    /// An adaptive record restored from a checkpoint does not fit the explorer.
    #[error("the adaptive record does not fit this explorer: {reason}")]
    RecordMismatch {
        /// What differs, with both values.
        reason: String,
    },
}
