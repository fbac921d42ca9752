//! The error type of the crate.

/// What can go wrong when reading, binding or running a decomposition, or when configuring the demonstrator.
///
/// Every variant names the offending value: the subgoal (by its 0-based index, which is also its subtask index, and
/// its name when it has one), the goal component, the configuration key or the input. Bad input is always one of
/// these errors, never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemoError {
    /// The TOML text is not valid TOML or does not follow the decomposition schema (an unknown key, a source that
    /// is neither a keyword nor a table, a value of the wrong type).
    #[error("cannot parse `{origin}`: {message}")]
    Parse {
        /// Where the text came from: a file path or `<string>`.
        origin: String,
        /// The parser's message, with the line and column.
        message: String,
    },
    /// A decomposition file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The decomposition lists no subgoal.
    #[error("the decomposition has no subgoal (it needs at least one `[[subgoal]]`)")]
    NoSubgoals,
    /// More subgoals than a `u16` subtask index can count.
    #[error("the decomposition has {count} subgoals, at most {max} are supported")]
    TooManySubgoals {
        /// Subgoals given.
        count: usize,
        /// The most allowed.
        max: usize,
    },
    /// A subgoal gives a source for a component the goal layout does not have.
    #[error("{subgoal}: the goal layout has no component `{component}` (it has: {known})")]
    UnknownComponent {
        /// The subgoal, e.g. ``subgoal 1 (`grasp`)``.
        subgoal: String,
        /// The component named in the file.
        component: String,
        /// The goal layout's components, comma separated.
        known: String,
    },
    /// A subgoal gives no source for a component of the goal layout.
    #[error("{subgoal}: goal component `{component}` has no source (every component of the goal layout needs one)")]
    MissingComponent {
        /// The subgoal, e.g. ``subgoal 1 (`grasp`)``.
        subgoal: String,
        /// The goal layout's component without a source.
        component: String,
    },
    /// A source refers to a component that the goal or observation layout does not have.
    #[error(
        "{subgoal}, component `{component}`: the source refers to {layout} component `{name}`, which the {layout} layout does not have (it has: {known})"
    )]
    UnknownSource {
        /// The subgoal, e.g. ``subgoal 1 (`grasp`)``.
        subgoal: String,
        /// The goal component whose source is wrong.
        component: String,
        /// `goal` or `observation`.
        layout: &'static str,
        /// The component the source refers to.
        name: String,
        /// The layout's components, comma separated.
        known: String,
    },
    /// An offset, a constant or a referenced component does not have the width of the component it fills.
    #[error("{subgoal}, component `{component}`: {what} has width {got}, but `{component}` has width {expected}")]
    WidthMismatch {
        /// The subgoal, e.g. ``subgoal 1 (`grasp`)``.
        subgoal: String,
        /// The goal component being filled.
        component: String,
        /// What has the wrong width, e.g. `` `offset` `` or ``goal component `finger` (from `now`)``.
        what: String,
        /// Its width.
        got: usize,
        /// The width of `component`.
        expected: usize,
    },
    /// An offset or constant entry is NaN or infinite.
    #[error("{subgoal}, component `{component}`: `{what}` entry {index} is {value}, which is not a finite number")]
    NonFinite {
        /// The subgoal, e.g. ``subgoal 1 (`grasp`)``.
        subgoal: String,
        /// The goal component.
        component: String,
        /// `offset` or `constant`.
        what: &'static str,
        /// Index of the bad entry.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// The last subgoal is not the final goal.
    #[error(
        "{subgoal} is the last one and must be the final task, but its component `{component}` is `{source_text}` instead of `final`"
    )]
    LastNotFinal {
        /// The last subgoal, e.g. ``subgoal 3 (`release`)``.
        subgoal: String,
        /// The component that does not come from the final goal.
        component: String,
        /// Its source, in TOML.
        source_text: String,
    },
    /// An input slice has the wrong number of entries.
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        /// The input, e.g. `achieved goal`.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A subgoal index is not below the number of subgoals.
    #[error("subgoal index {index} is out of range: the decomposition has {count} subgoals (0..{count})")]
    SubgoalIndex {
        /// The index asked for.
        index: usize,
        /// Number of subgoals.
        count: usize,
    },
    /// A configuration value is out of range.
    #[error("`{key}` = {value} is out of range: {allowed}")]
    InvalidConfig {
        /// The key, as written in TOML.
        key: &'static str,
        /// Its value, in words.
        value: String,
        /// The allowed values, in words.
        allowed: &'static str,
    },
    /// An error of the decomposition read from `path`: its validation or its binding to an env's layouts.
    #[error("`{path}`: {source}")]
    InFile {
        /// The decomposition file.
        path: String,
        /// What is wrong with it.
        source: Box<DemoError>,
    },
    /// The env refused a call made while demonstrating an episode (see [`crate::Rollout`]).
    #[error(transparent)]
    Env(#[from] cairn_env::EnvError),
    /// A recorded episode does not fit the decomposition or the tracker that followed it.
    #[error("episode does not match: {0}")]
    Episode(String),
    /// A task's scripted solver failed, or the task has none ([`crate::Task::scripted`]).
    #[error("the scripted solver of task `{task}`: {message}")]
    Scripted {
        /// The task.
        task: String,
        /// What went wrong.
        message: String,
    },
    /// A task has no view of this name ([`crate::Task::make_view`]).
    #[error("task `{task}` has no view `{view}` (its views: {known})")]
    UnknownView {
        /// The task.
        task: String,
        /// The view asked for.
        view: String,
        /// The task's views, comma separated.
        known: String,
    },
}

/// How a subgoal is named in errors: ``subgoal 2 (`grasp`)``, or `subgoal 2` when it has no name.
pub(crate) fn subgoal_label(index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("subgoal {index} (`{name}`)"),
        None => format!("subgoal {index}"),
    }
}

/// Line and column (1-based) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

impl DemoError {
    /// A [`DemoError::Parse`] from a TOML error on `text`, with the line and column.
    pub(crate) fn from_toml(text: &str, origin: &str, error: &toml::de::Error) -> Self {
        let message = match error.span() {
            Some(span) => {
                let (line, column) = line_column(text, span.start);
                format!("line {line}, column {column}: {}", error.message())
            }
            None => error.message().to_string(),
        };
        Self::Parse { origin: origin.to_string(), message }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 99), (1, 3));
    }
}
