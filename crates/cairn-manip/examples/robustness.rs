//! Random-action stress run: `cargo run -p cairn-manip --release --example robustness -- [STEPS] [TASK]`.

use cairn_manip::{ManipTask, robustness};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let steps: u64 = args.first().map_or(Ok(1_000_000), |s| s.parse())?;
    let tasks = match args.get(1) {
        Some(name) => vec![ManipTask::from_name(name)?],
        None => ManipTask::all(),
    };
    for task in tasks {
        let start = std::time::Instant::now();
        let report = robustness::random_run(task, steps, 11)?;
        println!("{:14} ok: {report:?} ({:.0} s)", task.name(), start.elapsed().as_secs_f64());
    }
    Ok(())
}
