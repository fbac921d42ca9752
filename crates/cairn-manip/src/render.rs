//! Headless rendering on the CPU: a small software rasteriser and PNG / GIF output.
//!
//! Boxes are projected with a pinhole camera, filled as triangles with a z-buffer and flat-shaded by a fixed light
//! direction; the desired goal's block positions are drawn last as translucent markers (alpha-blended, depth-tested,
//! not writing depth), like the paper's figure. No GPU, no display: the frame is an RGB buffer that the `image`
//! crate encodes.
//!
//! ```
//! use cairn_env::GoalEnv;
//! use cairn_manip::{ManipEnv, ManipTask, render::{Camera, render_env}};
//! let mut env = ManipEnv::new(ManipTask::CHEST_PICK).unwrap();
//! env.reset(1);
//! let frame = render_env(&env, &Camera::front(160, 120)).unwrap();
//! assert_eq!(frame.dimensions(), (160, 120));
//! ```

use std::path::Path;

use cairn_env::GoalEnv;
use image::RgbImage;

pub use crate::draw::{Camera, colour, render};
use crate::{ManipEnv, ManipError};

/// The desired goal's block positions of `env`, with the physical index of each block (for its colour).
#[must_use]
pub fn goal_blocks(env: &ManipEnv) -> Vec<(usize, [f32; 3])> {
    env.goal_blocks()
}

/// Draws `env`'s scene with its desired goal's markers.
///
/// # Errors
/// [`ManipError::Env`] before the first reset.
pub fn render_env(env: &ManipEnv, camera: &Camera) -> Result<RgbImage, ManipError> {
    env.picture(camera)
}

fn image_error(path: &Path, e: impl std::fmt::Display) -> ManipError {
    ManipError::Image { path: path.display().to_string(), message: e.to_string() }
}

/// Writes a frame as PNG.
///
/// # Errors
/// [`ManipError::Image`] naming the file.
pub fn save_png(frame: &RgbImage, path: impl AsRef<Path>) -> Result<(), ManipError> {
    let path = path.as_ref();
    frame.save_with_format(path, image::ImageFormat::Png).map_err(|e| image_error(path, e))
}

/// Writes frames as an animated GIF, `delay_ms` per frame, looping.
///
/// # Errors
/// [`ManipError::Image`] naming the file.
pub fn save_gif(frames: &[RgbImage], path: impl AsRef<Path>, delay_ms: u32) -> Result<(), ManipError> {
    use image::codecs::gif::{GifEncoder, Repeat};
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|e| image_error(path, e))?;
    let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    encoder.set_repeat(Repeat::Infinite).map_err(|e| image_error(path, e))?;
    for f in frames {
        let rgba = image::DynamicImage::ImageRgb8(f.clone()).into_rgba8();
        let frame = image::Frame::from_parts(rgba, 0, 0, image::Delay::from_numer_denom_ms(delay_ms, 1));
        encoder.encode_frame(frame).map_err(|e| image_error(path, e))?;
    }
    Ok(())
}

/// Runs the scripted solver on `env` from `seed`, drawing every state with each camera: one frame list per camera
/// (51 frames: the reset state and each step's).
///
/// # Errors
/// An env error (a bug).
pub fn record_scripted(env: &mut ManipEnv, seed: u64, cameras: &[Camera]) -> Result<Vec<Vec<RgbImage>>, ManipError> {
    let mut solver = crate::scripted::ScriptedSolver::new(env)?;
    env.reset(seed);
    let mut frames: Vec<Vec<RgbImage>> = vec![Vec::new(); cameras.len()];
    let draw = |env: &ManipEnv, frames: &mut Vec<Vec<RgbImage>>| -> Result<(), ManipError> {
        for (c, camera) in cameras.iter().enumerate() {
            frames[c].push(render_env(env, camera)?);
        }
        Ok(())
    };
    draw(env, &mut frames)?;
    for _ in 0..env.spec().max_episode_steps {
        let action = solver.act(env)?;
        env.step(&action)?;
        draw(env, &mut frames)?;
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    use crate::ManipTask;

    #[test]
    fn a_frame_shows_the_table_blocks_and_markers() {
        let mut env = ManipEnv::new(ManipTask::block_stack(2)).unwrap();
        env.reset(4);
        let img = render_env(&env, &Camera::front(200, 150)).unwrap();
        let sky = Rgb([237u8, 240, 245]);
        let non_sky = img.pixels().filter(|p| **p != sky).count();
        assert!(non_sky > 200 * 150 / 2, "the table fills most of the view: {non_sky}");
        let reddish = img.pixels().filter(|p| p[0] > 150 && p[1] < 90 && p[2] < 90).count();
        assert!(reddish > 10, "block 0 is visible: {reddish}");
        let side = render_env(&env, &Camera::side(200, 150)).unwrap();
        assert_ne!(side, img);
    }
}
