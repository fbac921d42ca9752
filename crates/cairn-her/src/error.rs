//! The error type of the replay buffer.

use std::path::PathBuf;

use crate::Shapes;

/// What can go wrong when configuring, filling, sampling, saving or loading a replay buffer.
///
/// Every variant names the offending value. An operation that returns an error leaves the buffer exactly as it was.
#[derive(Debug, thiserror::Error)]
pub enum HerError {
    /// A configuration value is out of range.
    #[error("configuration key `{key}` = {value} is out of range: {allowed}")]
    InvalidConfig {
        /// The key, as written in a configuration file.
        key: &'static str,
        /// The value given, in words.
        value: String,
        /// The allowed values, in words.
        allowed: &'static str,
    },
    /// A buffer shape is zero or too large.
    #[error("shape `{name}` = {value} is out of range: {allowed}")]
    InvalidShape {
        /// The shape field (`observation_dim`, `goal_dim`, `action_dim`).
        name: &'static str,
        /// Its value.
        value: usize,
        /// The allowed values, in words.
        allowed: &'static str,
    },
    /// The episode's vectors do not have the buffer's widths.
    #[error("episode has shapes ({found}), the buffer stores ({expected})")]
    EpisodeShape {
        /// The buffer's shapes.
        expected: Shapes,
        /// The episode's shapes.
        found: Shapes,
    },
    /// One of the episode's arrays does not have the length its transition count implies.
    #[error("episode array `{array}` has {got} entries, {len} transitions imply {expected}")]
    EpisodeArrayLength {
        /// The array (`observations`, `achieved_goals`, ...).
        array: &'static str,
        /// Entries present.
        got: usize,
        /// Entries implied.
        expected: usize,
        /// The episode's transition count (from its actions).
        len: usize,
    },
    /// The episode has no transition.
    #[error("episode has no transition; an episode needs at least one to be stored")]
    EmptyEpisode,
    /// The episode needs more state rows than the whole buffer has.
    #[error("episode of {len} transitions needs {} state rows, the buffer's capacity is {capacity} rows", len + 1)]
    EpisodeTooLong {
        /// The episode's transition count.
        len: usize,
        /// The buffer's capacity in state rows.
        capacity: usize,
    },
    /// An episode entry is NaN or infinite.
    #[error("episode array `{array}` entry {index} is {value}, which is not a finite number")]
    NonFinite {
        /// The array (`observations`, `achieved_goals`, `desired_goals`, `actions`).
        array: &'static str,
        /// Index of the entry in the flat array.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// Sampling was asked of a buffer that holds nothing.
    #[error("the buffer holds no transition to sample from")]
    EmptyBuffer,
    /// The storage could not be allocated.
    #[error("cannot allocate {bytes} bytes for {rows} state rows of shapes ({shapes})")]
    Allocation {
        /// Bytes asked for (`usize::MAX` when the size itself overflows).
        bytes: usize,
        /// State rows asked for.
        rows: usize,
        /// The shapes of a row.
        shapes: Shapes,
    },
    /// Reading or writing a file failed.
    #[error("{action} `{}`: {source}", path.display())]
    Io {
        /// What was being done (`cannot write`, ...).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the buffer format's magic bytes.
    #[error("`{}` is not a Cairn replay buffer file (its first bytes are {found:?})", path.display())]
    NotABufferFile {
        /// The file.
        path: PathBuf,
        /// The bytes found where the magic bytes belong.
        found: Vec<u8>,
    },
    /// The file is of a format version this build cannot read.
    #[error("`{}` has format version {found}, this build reads version {supported}", path.display())]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },
    /// A batch to append to holds rows of other shapes than the buffer's.
    #[error("cannot append rows of shapes ({buffer}) to a batch of shapes {batch:?}")]
    BatchShapes {
        /// The shapes of the batch's rows.
        batch: Option<Shapes>,
        /// The buffer's shapes.
        buffer: Shapes,
    },
    /// The file holds a buffer of other shapes than the one asked for.
    #[error("`{}` holds a buffer of shapes ({found}), expected ({expected})", path.display())]
    ShapeMismatch {
        /// The file.
        path: PathBuf,
        /// The shapes asked for.
        expected: Shapes,
        /// The shapes in the file.
        found: Shapes,
    },
    /// The file holds a buffer of another configuration (capacity, relabelling) than the one asked for; refused
    /// before anything is allocated for it.
    #[error("`{}` holds a buffer configured {found:?}, expected {expected:?}", path.display())]
    ConfigMismatch {
        /// The file.
        path: PathBuf,
        /// The configuration asked for.
        expected: crate::HerConfig,
        /// The configuration in the file's header.
        found: crate::HerConfig,
    },
    /// The file is damaged: a checksum does not match, it is truncated or too long, or its contents are inconsistent.
    #[error("`{}` is corrupt: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What was found wrong.
        reason: String,
    },
}
