//! Renders a scripted episode of each task headless to PNG frames and a GIF:
//! `cargo run -p cairn-manip --release --example render -- [OUT_DIR] [SEED] [TASK]` (default `target/manip-render`).

use cairn_manip::render::{Camera, record_scripted, save_gif, save_png};
use cairn_manip::{ManipEnv, ManipTask};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = std::path::PathBuf::from(args.first().map_or("target/manip-render", String::as_str));
    let seed: u64 = args.get(1).map_or(Ok(0), |s| s.parse())?;
    let tasks = match args.get(2) {
        Some(name) => vec![ManipTask::from_name(name)?],
        None => ManipTask::all(),
    };
    let cameras = [Camera::front(480, 360), Camera::side(480, 360)];
    for task in tasks {
        let mut env = ManipEnv::new(task)?;
        let views = record_scripted(&mut env, seed, &cameras)?;
        for (view, frames) in ["front", "side"].iter().zip(&views) {
            let dir = out.join(task.name()).join(view);
            std::fs::create_dir_all(&dir)?;
            for (t, f) in frames.iter().enumerate() {
                save_png(f, dir.join(format!("{t:02}.png")))?;
            }
            save_gif(frames, out.join(format!("{}-{view}.gif", task.name())), 100)?;
        }
        println!("{}: {} frames per view in {}", task.name(), views[0].len(), out.join(task.name()).display());
    }
    Ok(())
}
