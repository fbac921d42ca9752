//! Runs the scripted solvers: `cargo run -p cairn-manip --release --example solve -- [TASK] [SEEDS] [--trace SEED]`.

use cairn_env::GoalEnv;
use cairn_manip::{ManipEnv, ManipTask, scripted};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let tasks: Vec<ManipTask> = match args.first().map(String::as_str) {
        None | Some("all") => ManipTask::all(),
        Some(name) => vec![ManipTask::from_name(name)?],
    };
    let seeds: u64 = args.get(1).map_or(Ok(500), |s| s.parse())?;
    if let Some(i) = args.iter().position(|a| a == "--trace") {
        let seed: u64 = args.get(i + 1).ok_or("--trace needs a seed")?.parse()?;
        let mut env = ManipEnv::new(tasks[0])?;
        let mut solver = scripted::ScriptedSolver::new(&env)?;
        let first = env.reset(seed);
        println!("desired {:?}", first.desired_goal);
        for t in 0..env.spec().max_episode_steps {
            let action = solver.act(&env)?;
            let step = env.step(&action)?;
            let a: Vec<String> = action.iter().map(|x| format!("{x:.2}")).collect();
            let g: Vec<String> = step.observation.achieved_goal.iter().map(|x| format!("{x:.3}")).collect();
            println!(
                "{t:2} k={} a=[{}] achieved=[{}] ok={}",
                solver.subgoal_index(),
                a.join(","),
                g.join(","),
                step.success
            );
        }
        return Ok(());
    }
    for task in tasks {
        let start = std::time::Instant::now();
        let report = scripted::evaluate(task, 0..seeds)?;
        println!(
            "{:14} solved {:4}/{:4} = {:5.1} %  mean first success at step {:4.1}  ({:.1} s)  failures (seed, subgoal): {:?}",
            report.task,
            report.solved,
            report.episodes,
            100.0 * report.rate(),
            report.mean_steps,
            start.elapsed().as_secs_f64(),
            &report.failures[..report.failures.len().min(12)]
        );
    }
    Ok(())
}
