//! `cairn render`: an episode of any catalogue task drawn through its env's own [`GoalEnv::render`], acted by a
//! trained run's policy or by the task's scripted solver. Pictures become an animated GIF (or the last frame as a
//! PNG); text pictures (DoorKey) are written one state after another.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use cairn_env::{ActionSpace, Frame, GoalEnv};
use cairn_train::Task;

/// How long each frame of a GIF shows, in milliseconds.
const GIF_FRAME_MS: u32 = 100;

/// One episode to draw: its task, the view to draw it from, the reset seed and the actions.
pub struct Episode {
    /// The task whose env replays the actions.
    pub task: Task,
    /// A view of the task ([`Task::views`]); `None`: the task's own env.
    pub view: Option<String>,
    /// The reset seed the actions were chosen for.
    pub seed: u64,
    /// The actions, one per step.
    pub actions: Vec<Vec<f32>>,
}

/// A drawn state and what led to it.
struct Drawn {
    frame: Frame,
    /// The action of the step that led here (`None` for the reset state).
    action: Option<Vec<f32>>,
}

/// Replays `episode` in a fresh env of its task and draws the reset state and every step's, up to the step that
/// ends the episode; also how it ended, and the env's action space (what the text labels).
fn replay(episode: &Episode) -> Result<(Vec<Drawn>, Option<&'static str>, ActionSpace)> {
    let mut env = match &episode.view {
        Some(view) => episode.task.make_view(view)?,
        None => episode.task.make_env(),
    };
    env.reset(episode.seed);
    let space = env.spec().action_space.clone();
    let draw = |env: &dyn GoalEnv| {
        env.render()
            .with_context(|| format!("task `{}` cannot draw itself (its env has no render)", episode.task.name()))
    };
    let mut drawn = vec![Drawn { frame: draw(env.as_ref())?, action: None }];
    for action in &episode.actions {
        let step = env.step(action)?;
        drawn.push(Drawn { frame: draw(env.as_ref())?, action: Some(action.clone()) });
        if step.terminated {
            return Ok((drawn, Some("reached the goal"), space));
        }
        if step.truncated {
            return Ok((drawn, Some("out of time"), space));
        }
    }
    Ok((drawn, None, space))
}

/// Draws `episode` and writes it to `out`: pictures as a `.gif` (every state) or a `.png` (the last), text to the
/// file or, without `out`, to standard output.
pub fn write(episode: &Episode, out: Option<PathBuf>) -> Result<()> {
    let (drawn, ending, space) = replay(episode)?;
    let name = episode.task.name();
    if drawn.iter().all(|d| matches!(d.frame, Frame::Text(_))) {
        let text = as_text(&drawn, &space, &episode.task, ending);
        return match out {
            Some(path) => std::fs::write(&path, text).with_context(|| format!("writing {}", path.display())),
            None => {
                print!("{text}");
                Ok(())
            }
        };
    }
    let out = out.context("an episode of pictures is written as an animated GIF: give --out episode.gif")?;
    let images = drawn.iter().map(|d| as_image(&d.frame)).collect::<Result<Vec<_>>>()?;
    let extension = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (seed, frames) = (episode.seed, images.len());
    match extension.as_deref() {
        Some("gif") => {
            cairn_manip::render::save_gif(&images, &out, GIF_FRAME_MS)?;
            println!("{frames} frames of a {name} episode (seed {seed}) written to {}", out.display());
        }
        Some("png") => {
            let last = images.last().context("an episode has at least its first frame")?;
            cairn_manip::render::save_png(last, &out)?;
            println!("the last of {frames} frames of a {name} episode (seed {seed}) written to {}", out.display());
        }
        _ => bail!("--out {}: write an animated `.gif` or the last frame as `.png`", out.display()),
    }
    Ok(())
}

/// The states one after another, each headed by its step and, for discrete actions, the action's name (or index).
fn as_text(drawn: &[Drawn], space: &ActionSpace, task: &Task, ending: Option<&str>) -> String {
    let mut text = String::new();
    for (t, d) in drawn.iter().enumerate() {
        let label = match (&d.action, space) {
            (Some(action), ActionSpace::Discrete { .. }) => match task.action_name(action[0] as usize) {
                Some(name) => format!(" ({name})"),
                None => format!(" (action {})", action[0]),
            },
            _ => String::new(),
        };
        let picture = match &d.frame {
            Frame::Text(picture) => picture.as_str(),
            Frame::Rgb { .. } => "",
        };
        text.push_str(&format!("step {t}{label}\n{picture}\n\n"));
    }
    if let Some(ending) = ending {
        text.push_str(ending);
        text.push('\n');
    }
    text
}

fn as_image(frame: &Frame) -> Result<image::RgbImage> {
    match frame {
        Frame::Rgb { width, height, pixels } => image::RgbImage::from_raw(*width, *height, pixels.clone())
            .with_context(|| format!("a {width} x {height} picture of {} bytes", pixels.len())),
        Frame::Text(_) => bail!("the env drew text and pictures in one episode"),
    }
}
