//! Sampling a batch from a full 1e6-row buffer of ChestPush-shaped episodes (observation 44, goal 7, action 3,
//! 50 steps an episode), relabelling with `future`, k = 4, rewards recomputed by the sparse reward; then one timed
//! save and load of that buffer (printed, not a criterion measurement: each writes 268 MB).
//!
//! `cargo bench -p cairn-her -- --warm-up-time 1 --measurement-time 3`

// `criterion_group!` defines an undocumented public function.
#![allow(missing_docs)]

use std::time::Instant;

use criterion::{BenchmarkId, Criterion, criterion_group};

use cairn_her::ReplayBuffer;
use cairn_her::bench::{BenchOptions, CHEST_PUSH, SamplingBench};

fn full_buffer() -> SamplingBench {
    match SamplingBench::new(&BenchOptions::default()) {
        Ok(bench) => bench,
        Err(error) => panic!("cannot build the benchmark buffer: {error}"),
    }
}

fn sample_full_buffer(c: &mut Criterion) {
    let mut bench = full_buffer();
    let mut group = c.benchmark_group("her_sample_chest_push_1e6");
    for batch_size in [128, 256] {
        group.bench_with_input(BenchmarkId::from_parameter(batch_size), &batch_size, |b, &size| {
            b.iter(|| bench.sample(size));
        });
    }
    group.finish();
}

/// One save and one load of the full buffer, timed and printed.
fn save_and_load_full_buffer() {
    let bench = full_buffer();
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("replay.bin");
    let start = Instant::now();
    bench.buffer.save(&path).expect("save");
    let save = start.elapsed();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let start = Instant::now();
    let loaded = ReplayBuffer::load(&path, CHEST_PUSH).expect("load");
    let load = start.elapsed();
    assert!(loaded == bench.buffer, "the loaded buffer differs");
    println!(
        "her_save_load_chest_push_1e6: {} transitions, file {:.1} MB, save {:.2} s, load {:.2} s",
        bench.buffer.len(),
        bytes as f64 / 1e6,
        save.as_secs_f64(),
        load.as_secs_f64()
    );
}

criterion_group!(benches, sample_full_buffer);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // Skipped when cargo runs benches as tests (`cargo test --benches` passes no `--bench`).
    if std::env::args().any(|a| a == "--bench") {
        save_and_load_full_buffer();
    }
}
