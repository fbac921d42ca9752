//! Prints the learner benchmark: `cargo run --release -p cairn-agents --example bench_learner [rounds] [updates]`.

fn main() -> Result<(), cairn_agents::AgentError> {
    cairn_agents::single_threaded();
    let mut args = std::env::args().skip(1);
    let rounds = args.next().and_then(|a| a.parse().ok()).unwrap_or(5);
    let updates = args.next().and_then(|a| a.parse().ok()).unwrap_or(100);
    for t in cairn_agents::bench::learner_suite(&burn::tensor::Device::flex(), rounds, updates)? {
        println!("{:<40} min {:>9.1} us   median {:>9.1} us", t.name, t.min_us, t.median_us);
    }
    Ok(())
}
