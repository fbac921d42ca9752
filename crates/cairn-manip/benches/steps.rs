//! Env steps per second per task, random actions, resets included:
//! `cargo bench -p cairn-manip --bench steps -- [STEPS]` (default 20000 per task).
//!
//! A plain timing harness (criterion's statistics add nothing to a rate measured over thousands of steps); the
//! figures go in the crate's README beside the peers' (MuJoCo's FetchPush, measured the way the README says).

fn main() {
    let steps: u64 = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(20_000);
    match cairn_manip::bench::measure_all(steps, 0) {
        Ok(rates) => {
            for r in rates {
                println!(
                    "{:14} {:8.0} env steps/s ({} steps in {:.2} s)",
                    r.task,
                    r.steps_per_second(),
                    r.steps,
                    r.seconds
                );
            }
        }
        Err(e) => eprintln!("{e}"),
    }
}
