//! Physics step sweep: solver success and speed per (dt, steps per action, solver iterations):
//! `cargo run -p cairn-manip --release --example sweep -- [SEEDS]`.

use cairn_manip::{ManipConfig, ManipEnv, ManipTask, PhysicsConfig, bench, scripted};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seeds: u64 = std::env::args().nth(1).map_or(Ok(100), |s| s.parse())?;
    for (dt, steps, iterations, prediction) in [
        (0.01, 10, 4, 0.006),
        (0.01, 10, 2, 0.006),
        (0.01, 10, 1, 0.006),
        (0.02, 5, 4, 0.006),
        (0.02, 5, 4, 0.012),
        (0.02, 5, 4, 0.002),
        (0.005, 20, 2, 0.003),
    ] {
        let physics = PhysicsConfig {
            dt,
            steps_per_action: steps,
            solver_iterations: iterations,
            prediction_distance: prediction,
            ..PhysicsConfig::default()
        };
        let mut line = format!("dt {dt:.3} x {steps:2}, {iterations} iterations, prediction {prediction}:");
        for task in [ManipTask::CHEST_PUSH, ManipTask::CHEST_PICK, ManipTask::block_stack(2)] {
            let config = ManipConfig { physics, ..ManipConfig::new(task) };
            let mut env = ManipEnv::with_config(config)?;
            let report = scripted::evaluate_env(&mut env, 0..seeds)?;
            let rate = bench::measure(config, 5000, 0)?;
            line += &format!("  {} {:5.1} % {:6.0}/s", task.name(), 100.0 * report.rate(), rate.steps_per_second());
        }
        let robust = cairn_manip::robustness::random_run_with(physics, ManipTask::CHEST_PUSH, 20_000, 3)
            .map_or_else(|e| e.split(':').next().unwrap_or("").to_string(), |_| "ok".into());
        println!("{line}  robustness (chest-push, 20k random steps): {robust}");
    }
    Ok(())
}
