//! Recorded episodes, the input of inference, and their file format (JSON lines).
//!
//! The file's first line is a header naming the format, the env's layouts and its success threshold; every other
//! line is one step of one episode:
//!
//! ```text
//! {"format": "cairn-episodes", "version": 1, "task": "chest-push", "observation_layout": [["gripper", 3], ...],
//!  "goal_layout": [["door", 1], ["block", 3], ["gripper", 3]], "success_threshold": 0.05}
//! {"episode": 0, "t": 0, "observation": [...], "achieved_goal": [...], "desired_goal": [...], "action": [...]}
//! {"episode": 0, "t": 1, ...}
//! ```
//!
//! Steps of an episode are consecutive and numbered from 0; the desired goal of the last step is the episode's final
//! goal. `action` (optional) is the action taken from the step's state, on every step but an episode's last; the
//! header's `action_dim` (optional) gives its width. Inference needs no actions; motion-level demonstrations (the
//! trainer's `[demonstrations]`, variants `mo` and `admo`) replay them and need them on every step. A user's
//! teleoperated or scripted demonstrations written this way (from any language) are used like the catalogue's.

use std::io::{BufRead, Write};
use std::path::Path;

use cairn_env::{EnvSpec, Layout};
use serde::{Deserialize, Serialize};

use crate::DecomposeError;

/// The format's name in the header.
pub const FORMAT: &str = "cairn-episodes";
/// The format's version.
pub const VERSION: u32 = 1;

/// One recorded episode: per step the observation, the achieved goal and the desired goal, and the actions taken.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordedEpisode {
    /// Observations, one per state (T + 1 for T actions).
    pub observations: Vec<Vec<f32>>,
    /// Achieved goals, one per state.
    pub achieved_goals: Vec<Vec<f32>>,
    /// Desired goals, one per state (the last is the final goal).
    pub desired_goals: Vec<Vec<f32>>,
    /// The actions taken, one per transition (T for T + 1 states), as the env received them; empty where the
    /// source recorded none.
    pub actions: Vec<Vec<f32>>,
}

impl RecordedEpisode {
    /// The number of states.
    #[must_use]
    pub fn len(&self) -> usize {
        self.achieved_goals.len()
    }

    /// Whether it has no state.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.achieved_goals.is_empty()
    }

    /// The final goal: the desired goal of the last state.
    #[must_use]
    pub fn final_goal(&self) -> &[f32] {
        self.desired_goals.last().map_or(&[], Vec::as_slice)
    }

    /// The episode of `cairn_env::Episode` (what the trainer and the demonstrator record).
    #[must_use]
    pub fn of(episode: &cairn_env::Episode) -> Self {
        let states = episode.len() + 1;
        Self {
            observations: (0..states).map(|t| episode.observation(t).to_vec()).collect(),
            achieved_goals: (0..states).map(|t| episode.achieved_goal(t).to_vec()).collect(),
            desired_goals: (0..states).map(|t| episode.desired_goal(t).to_vec()).collect(),
            actions: (0..episode.len()).map(|t| episode.action(t).to_vec()).collect(),
        }
    }

    /// The episode as `cairn_env::Episode`, to be replayed (motion-level demonstrations): every transition with its
    /// action, subtask `subtask`, not terminated (a recorded episode's end is a time limit to the learner).
    ///
    /// # Errors
    /// [`DecomposeError::NoActions`] when it has no actions (`index` names it); [`DecomposeError::Episode`] when
    /// its vectors do not fit `action_dim` or each other.
    pub fn to_episode(
        &self,
        index: usize,
        action_dim: usize,
        subtask: u16,
    ) -> Result<cairn_env::Episode, DecomposeError> {
        if self.actions.is_empty() {
            return Err(DecomposeError::NoActions { episode: index });
        }
        let bad = |step: usize, message: String| DecomposeError::Episode { episode: index, step, message };
        if self.actions.len() + 1 != self.len() {
            return Err(bad(0, format!("has {} actions for {} states", self.actions.len(), self.len())));
        }
        let state = |t: usize| cairn_env::GoalObservation {
            observation: self.observations[t].clone(),
            achieved_goal: self.achieved_goals[t].clone(),
            desired_goal: self.desired_goals[t].clone(),
        };
        let (obs, goal) = (self.observations[0].len(), self.achieved_goals[0].len());
        let mut episode = cairn_env::Episode::start(obs, goal, action_dim, &state(0));
        for (t, action) in self.actions.iter().enumerate() {
            episode.push(action, subtask, &state(t + 1)).map_err(|e| bad(t, e.to_string()))?;
        }
        Ok(episode)
    }
}

/// Episodes of one env, with its layouts and success threshold: what inference needs, and what a file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Episodes {
    /// The task's name, where known.
    pub task: Option<String>,
    /// The observation layout.
    pub observation_layout: Layout,
    /// The goal layout.
    pub goal_layout: Layout,
    /// The distance under which the whole goal counts as reached.
    pub success_threshold: f32,
    /// The width of an action, where known (files written before actions were recorded do not say).
    pub action_dim: Option<usize>,
    /// The episodes.
    pub episodes: Vec<RecordedEpisode>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    task: Option<String>,
    observation_layout: Vec<(String, usize)>,
    goal_layout: Vec<(String, usize)>,
    success_threshold: f32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action_dim: Option<usize>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    episode: usize,
    t: usize,
    observation: Vec<f32>,
    achieved_goal: Vec<f32>,
    desired_goal: Vec<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action: Option<Vec<f32>>,
}

fn pairs(layout: &Layout) -> Vec<(String, usize)> {
    layout.components().iter().map(|c| (c.name.clone(), c.width)).collect()
}

impl Episodes {
    /// No episodes yet, for the env of `spec`.
    #[must_use]
    pub fn for_spec(spec: &EnvSpec) -> Self {
        Self {
            task: Some(spec.name.clone()),
            observation_layout: spec.observation_layout.clone(),
            goal_layout: spec.goal_layout.clone(),
            success_threshold: spec.reward.threshold,
            action_dim: Some(spec.action_space.dim()),
            episodes: Vec::new(),
        }
    }

    /// Checks every episode against the layouts: lengths of every vector, at least two states, finite values.
    ///
    /// # Errors
    /// [`DecomposeError::Episode`] naming the episode, the step and what is wrong.
    pub fn validate(&self) -> Result<(), DecomposeError> {
        let (obs, goal) = (self.observation_layout.dim(), self.goal_layout.dim());
        for (e, episode) in self.episodes.iter().enumerate() {
            let bad = |t: usize, message: String| DecomposeError::Episode { episode: e, step: t, message };
            if episode.len() < 2 {
                return Err(bad(0, format!("has {} state(s); at least 2 are needed", episode.len())));
            }
            if episode.observations.len() != episode.len() || episode.desired_goals.len() != episode.len() {
                return Err(bad(0, "its observations, achieved and desired goals differ in number".into()));
            }
            for t in 0..episode.len() {
                let rows = [
                    ("observation", &episode.observations[t], obs),
                    ("achieved goal", &episode.achieved_goals[t], goal),
                    ("desired goal", &episode.desired_goals[t], goal),
                ];
                for (what, row, width) in rows {
                    if row.len() != width {
                        return Err(bad(t, format!("its {what} has {} values, the layout {width}", row.len())));
                    }
                    if row.iter().any(|v| !v.is_finite()) {
                        return Err(bad(t, format!("its {what} is not finite")));
                    }
                }
            }
            if episode.actions.is_empty() {
                continue;
            }
            if episode.actions.len() + 1 != episode.len() {
                let message = format!(
                    "has {} actions for {} states (one per step but the last)",
                    episode.actions.len(),
                    episode.len()
                );
                return Err(bad(0, message));
            }
            for (t, action) in episode.actions.iter().enumerate() {
                if let Some(width) = self.action_dim
                    && action.len() != width
                {
                    return Err(bad(
                        t,
                        format!("its action has {} values, the header's action_dim {width}", action.len()),
                    ));
                }
                if action.is_empty() || action.iter().any(|v| !v.is_finite()) {
                    return Err(bad(t, "its action is empty or not finite".into()));
                }
            }
        }
        Ok(())
    }

    /// Writes the episodes as JSON lines (the header, then one line per step).
    ///
    /// # Errors
    /// [`DecomposeError::Io`] when writing fails.
    pub fn write(&self, out: &mut impl Write) -> Result<(), DecomposeError> {
        let io = |e: std::io::Error| DecomposeError::Io { path: "<output>".into(), message: e.to_string() };
        let header = Header {
            format: FORMAT.into(),
            version: VERSION,
            task: self.task.clone(),
            observation_layout: pairs(&self.observation_layout),
            goal_layout: pairs(&self.goal_layout),
            success_threshold: self.success_threshold,
            action_dim: self.action_dim,
        };
        // Plain data: serialising cannot fail.
        writeln!(out, "{}", serde_json::to_string(&header).unwrap()).map_err(io)?;
        for (e, episode) in self.episodes.iter().enumerate() {
            for t in 0..episode.len() {
                let line = Line {
                    episode: e,
                    t,
                    observation: episode.observations[t].clone(),
                    achieved_goal: episode.achieved_goals[t].clone(),
                    desired_goal: episode.desired_goals[t].clone(),
                    action: episode.actions.get(t).cloned(),
                };
                writeln!(out, "{}", serde_json::to_string(&line).unwrap()).map_err(io)?;
            }
        }
        Ok(())
    }

    /// Writes the episodes to `path`.
    ///
    /// # Errors
    /// [`DecomposeError::Io`] naming the file.
    pub fn write_file(&self, path: &Path) -> Result<(), DecomposeError> {
        let io = |e: std::io::Error| DecomposeError::Io { path: path.display().to_string(), message: e.to_string() };
        let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        self.write(&mut file)?;
        file.flush().map_err(io)
    }

    /// Reads episodes from JSON lines, checking them against the header's layouts.
    ///
    /// # Errors
    /// [`DecomposeError::Parse`] naming the line for a line that does not parse, a missing or foreign header, or
    /// steps out of order; [`DecomposeError::Episode`] for vectors of the wrong length.
    pub fn read(input: impl BufRead, name: &str) -> Result<Self, DecomposeError> {
        let parse = |line: usize, message: String| DecomposeError::Parse { file: name.into(), line, message };
        let mut lines = input.lines().enumerate().filter(|(_, l)| l.as_ref().map_or(true, |l| !l.trim().is_empty()));
        let (_, first) = lines.next().ok_or_else(|| parse(1, "the file is empty".into()))?;
        let first = first.map_err(|e| parse(1, e.to_string()))?;
        let header: Header = serde_json::from_str(&first).map_err(|e| parse(1, format!("not a header: {e}")))?;
        if header.format != FORMAT || header.version != VERSION {
            return Err(parse(
                1,
                format!("format `{}` version {}, not `{FORMAT}` {VERSION}", header.format, header.version),
            ));
        }
        let layout = |parts: Vec<(String, usize)>| Layout::new(parts).map_err(|e| parse(1, e.to_string()));
        let mut episodes = Self {
            task: header.task,
            observation_layout: layout(header.observation_layout)?,
            goal_layout: layout(header.goal_layout)?,
            success_threshold: header.success_threshold,
            action_dim: header.action_dim,
            episodes: Vec::new(),
        };
        for (i, line) in lines {
            let text = line.map_err(|e| parse(i + 1, e.to_string()))?;
            let step: Line = serde_json::from_str(&text).map_err(|e| parse(i + 1, e.to_string()))?;
            if step.episode == episodes.episodes.len() && step.t == 0 {
                episodes.episodes.push(RecordedEpisode::default());
            }
            let expected = episodes.episodes.last().map_or(0, RecordedEpisode::len);
            if step.episode + 1 != episodes.episodes.len() || step.t != expected {
                return Err(parse(
                    i + 1,
                    format!(
                        "step {} of episode {} is out of order (expected episodes and steps numbered from 0 in order)",
                        step.t, step.episode
                    ),
                ));
            }
            // `episodes` has the step's episode: pushed above or by an earlier step.
            let episode = episodes.episodes.last_mut().unwrap();
            episode.observations.push(step.observation);
            episode.achieved_goals.push(step.achieved_goal);
            episode.desired_goals.push(step.desired_goal);
            // An action belongs to every step but the last: one seen after a step without one is out of place.
            match step.action {
                Some(action) if episode.actions.len() + 1 == episode.len() => episode.actions.push(action),
                Some(_) => {
                    return Err(parse(
                        i + 1,
                        "an action after a step without one (write it on every step but the last, or on none)".into(),
                    ));
                }
                None => {}
            }
        }
        episodes.validate()?;
        Ok(episodes)
    }

    /// Reads episodes from the file at `path`.
    ///
    /// # Errors
    /// As [`Episodes::read`], or [`DecomposeError::Io`] when the file cannot be opened.
    pub fn read_file(path: &Path) -> Result<Self, DecomposeError> {
        let file = std::fs::File::open(path)
            .map_err(|e| DecomposeError::Io { path: path.display().to_string(), message: e.to_string() })?;
        Self::read(std::io::BufReader::new(file), &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episodes() -> Episodes {
        let state = |x: f32| vec![x, 1.0 - x];
        Episodes {
            task: Some("line".into()),
            observation_layout: Layout::new([("point", 2)]).unwrap(),
            goal_layout: Layout::new([("point", 2)]).unwrap(),
            success_threshold: 0.05,
            action_dim: None,
            episodes: vec![RecordedEpisode {
                observations: vec![state(0.0), state(0.5), state(1.0)],
                achieved_goals: vec![state(0.0), state(0.5), state(1.0)],
                desired_goals: vec![state(1.0); 3],
                actions: Vec::new(),
            }],
        }
    }

    #[test]
    fn a_file_reads_back_as_it_was_written() {
        let mut text = Vec::new();
        episodes().write(&mut text).unwrap();
        let read = Episodes::read(text.as_slice(), "memory").unwrap();
        assert_eq!(read, episodes());
        assert_eq!(read.episodes[0].final_goal(), [1.0, 0.0]);
    }

    #[test]
    fn bad_files_are_errors_that_name_the_line() {
        let mut text = Vec::new();
        episodes().write(&mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        // A step out of order.
        let swapped = [lines[0], lines[2], lines[1], lines[3]].join("\n");
        let e = Episodes::read(swapped.as_bytes(), "f").unwrap_err();
        assert!(matches!(e, DecomposeError::Parse { line: 2, .. }), "{e}");
        // A foreign header, an empty file, a line that is not JSON.
        assert!(Episodes::read("{\"format\": \"x\", \"version\": 1, \"observation_layout\": [], \"goal_layout\": [], \"success_threshold\": 1}".as_bytes(), "f").is_err());
        assert!(matches!(Episodes::read("".as_bytes(), "f"), Err(DecomposeError::Parse { line: 1, .. })));
        let cut = format!("{}\n{{\"episode\": 0, \"t\"", lines[0]);
        assert!(matches!(Episodes::read(cut.as_bytes(), "f"), Err(DecomposeError::Parse { line: 2, .. })));
        // A vector of the wrong length.
        let mut wrong = episodes();
        wrong.episodes[0].achieved_goals[1].push(0.0);
        let e = wrong.validate().unwrap_err();
        assert!(e.to_string().contains("achieved goal has 3 values"), "{e}");
        // Too short.
        let mut short = episodes();
        short.episodes[0] = RecordedEpisode {
            observations: vec![vec![0.0, 1.0]],
            achieved_goals: vec![vec![0.0, 1.0]],
            desired_goals: vec![vec![1.0, 0.0]],
            actions: Vec::new(),
        };
        assert!(short.validate().unwrap_err().to_string().contains("at least 2"));
    }

    #[test]
    fn actions_read_back_and_make_an_episode_to_replay_and_their_absence_is_named() {
        let mut with = episodes();
        with.action_dim = Some(1);
        with.episodes[0].actions = vec![vec![0.5], vec![0.5]];
        let mut text = Vec::new();
        with.write(&mut text).unwrap();
        let read = Episodes::read(text.as_slice(), "memory").unwrap();
        assert_eq!(read, with);
        let episode = read.episodes[0].to_episode(0, 1, 2).unwrap();
        assert_eq!((episode.len(), episode.action(1), episode.subtasks[0]), (2, &[0.5][..], 2));
        assert_eq!(episode.achieved_goal(2), [1.0, 0.0]);

        let e = episodes().episodes[0].to_episode(3, 1, 0).unwrap_err();
        assert!(matches!(e, DecomposeError::NoActions { episode: 3 }), "{e}");
        assert!(e.to_string().contains("cairn record"), "{e}");
        // An action of the wrong width, one missing in the middle of an episode.
        let mut wide = with.clone();
        wide.episodes[0].actions[1] = vec![0.5, 0.5];
        assert!(wide.validate().unwrap_err().to_string().contains("action_dim 1"));
        let text = String::from_utf8(text).unwrap();
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let first_without = lines[1].replace(",\"action\":[0.5]", "");
        assert_ne!(first_without, lines[1]);
        let gap = [lines[0].clone(), first_without, lines[2].clone(), lines[3].clone()].join("\n");
        let e = Episodes::read(gap.as_bytes(), "f").unwrap_err();
        assert!(matches!(e, DecomposeError::Parse { line: 3, .. }), "{e}");
    }
}
