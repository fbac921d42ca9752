//! Timing of updates and acting, for `cairn bench learner` and the criterion bench.
//!
//! The shapes are those of the PyTorch micro-benchmark in `docs/performance.md`: state (observation + goal) 40, action 4, 3 x 256
//! hidden layers, so the two can be compared side by side as a ratio.

use std::time::{Duration, Instant};

use burn::tensor::Device;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::{ActMode, AgentError, AgentShapes, Ddpg, DdpgConfig, Learner, Sac, SacConfig, TransitionBatch};

/// The benchmark's shapes: observation 36 + goal 4 = the peer's 40 inputs, 4 actions.
pub const PEER_SHAPES: AgentShapes = AgentShapes { observation_dim: 36, goal_dim: 4, action_dim: 4 };

/// The paper's ChestPush shapes: observation 44, goal 7, action 3 (with 3 x 256 networks, batch 128, 2 critics).
pub const PAPER_SHAPES: AgentShapes = AgentShapes { observation_dim: 44, goal_dim: 7, action_dim: 3 };

/// Summary of repeated timings, in microseconds per operation.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// What was timed.
    pub name: String,
    /// Fastest round's mean.
    pub min_us: f64,
    /// Median round's mean.
    pub median_us: f64,
    /// Rounds.
    pub rounds: usize,
    /// Operations per round.
    pub per_round: usize,
}

impl Timing {
    fn from_rounds(name: String, mut rounds: Vec<Duration>, per_round: usize) -> Self {
        rounds.sort();
        let us = |d: Duration| d.as_secs_f64() * 1e6 / per_round as f64;
        Self { name, min_us: us(rounds[0]), median_us: us(rounds[rounds.len() / 2]), rounds: rounds.len(), per_round }
    }
}

/// Random transition data of `rows` rows for `shapes`.
struct Data {
    rows: usize,
    values: [Vec<f32>; 6],
    dones: Vec<bool>,
}

impl Data {
    fn new(shapes: AgentShapes, rows: usize, rng: &mut ChaCha8Rng) -> Self {
        let mut v = |n: usize, low: f32, high: f32| (0..n).map(|_| rng.random_range(low..high)).collect::<Vec<f32>>();
        let values = [
            v(rows * shapes.observation_dim, -1.0, 1.0),
            v(rows * shapes.goal_dim, -1.0, 1.0),
            v(rows * shapes.action_dim, -1.0, 1.0),
            (0..rows).map(|i| if i % 2 == 0 { -1.0 } else { 0.0 }).collect(),
            v(rows * shapes.observation_dim, -1.0, 1.0),
            v(rows * shapes.goal_dim, -1.0, 1.0),
        ];
        Self { rows, values, dones: vec![false; rows] }
    }

    fn batch(&self, demonstrations: usize) -> TransitionBatch<'_> {
        TransitionBatch {
            len: self.rows,
            observations: &self.values[0],
            goals: &self.values[1],
            actions: &self.values[2],
            rewards: &self.values[3],
            next_observations: &self.values[4],
            next_goals: &self.values[5],
            dones: &self.dones,
            demonstrations,
            return_steps: &[],
        }
    }
}

/// Times `per_round` updates on one fixed batch of `batch` rows, `rounds` times, after `warmup` updates.
///
/// # Errors
/// An update error.
pub fn time_updates(
    learner: &mut dyn Learner,
    name: &str,
    batch: usize,
    rounds: usize,
    per_round: usize,
) -> Result<Timing, AgentError> {
    time_mixed_updates(learner, name, (batch, 0), rounds, per_round)
}

/// As [`time_updates`], with the batch's last `demonstrations` rows demonstrations (the behaviour-cloning term of
/// motion-level demonstrations, and its Q-filter): `(batch, demonstrations)`.
///
/// # Errors
/// An update error.
pub fn time_mixed_updates(
    learner: &mut dyn Learner,
    name: &str,
    (batch, demonstrations): (usize, usize),
    rounds: usize,
    per_round: usize,
) -> Result<Timing, AgentError> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let data = Data::new(learner.shapes(), batch, &mut rng);
    learner.observe(&data.values[0], &data.values[1])?;
    for _ in 0..per_round.min(50) {
        learner.update(&data.batch(demonstrations))?;
    }
    let mut times = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let start = Instant::now();
        for _ in 0..per_round {
            learner.update(&data.batch(demonstrations))?;
        }
        times.push(start.elapsed());
    }
    let rows = if demonstrations > 0 { format!(", {demonstrations} of them demonstrations") } else { String::new() };
    Ok(Timing::from_rounds(format!("{name} update, batch {batch}{rows}"), times, per_round))
}

/// Times acting on a batch of `rows` rows.
///
/// # Errors
/// An acting error.
pub fn time_act(
    learner: &mut dyn Learner,
    name: &str,
    rows: usize,
    rounds: usize,
    per_round: usize,
) -> Result<Timing, AgentError> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let data = Data::new(learner.shapes(), rows, &mut rng);
    let scale = vec![1.0; rows];
    let mode = ActMode::Behaviour { std_scale: &scale };
    for _ in 0..100 {
        learner.act(&data.values[0], &data.values[1], mode)?;
    }
    let mut times = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let start = Instant::now();
        for _ in 0..per_round {
            learner.act(&data.values[0], &data.values[1], mode)?;
        }
        times.push(start.elapsed());
    }
    Ok(Timing::from_rounds(format!("{name} act, batch {rows}"), times, per_round))
}

/// The learner benchmark of `cairn bench learner`: DDPG (1 critic, the peer's math; and 2, the reference's) and SAC
/// updates at batch 128 and 256, and acting at batch 1 and 16, with the peer's shapes; then the paper's DDPG and SAC
/// updates with ChestPush's shapes ([`PAPER_SHAPES`]), as the reference makes them, with issue 42's cheaper actor
/// updates each alone, with the updates off the autodiff graph (`ddpg.fused`, `sac.fused`) beside the graph's, at the `faster`
/// profile's width (3 x 128), and with 16 demonstration rows. `cairn bench training` times the update inside a real run.
///
/// # Errors
/// A learner error.
pub fn learner_suite(device: &Device, rounds: usize, updates_per_round: usize) -> Result<Vec<Timing>, AgentError> {
    let mut out = Vec::new();
    for critics in [1, 2] {
        let config = DdpgConfig { critics, ..DdpgConfig::default() };
        let mut ddpg = Ddpg::new(PEER_SHAPES, config.clone(), 0, device)?;
        let name = format!("DDPG ({critics} critic{})", if critics > 1 { "s" } else { "" });
        for batch in [128, 256] {
            out.push(time_updates(&mut ddpg, &name, batch, rounds, updates_per_round)?);
        }
        if critics == 2 {
            for rows in [1, 16] {
                out.push(time_act(&mut ddpg, "DDPG", rows, rounds, 2000)?);
            }
        }
        // The same update off the autodiff graph (`ddpg.fused`).
        let mut fused = Ddpg::new(PEER_SHAPES, DdpgConfig { fused: true, ..config }, 0, device)?;
        for batch in [128, 256] {
            out.push(time_updates(&mut fused, &format!("{name}, fused"), batch, rounds, updates_per_round)?);
        }
    }
    let mut sac = Sac::new(PEER_SHAPES, SacConfig::default(), 0, device)?;
    for batch in [128, 256] {
        out.push(time_updates(&mut sac, "SAC (2 critics)", batch, rounds, updates_per_round)?);
    }
    for rows in [1, 16] {
        out.push(time_act(&mut sac, "SAC", rows, rounds, 2000)?);
    }
    let mut sac = Sac::new(PEER_SHAPES, SacConfig { fused: true, ..SacConfig::default() }, 0, device)?;
    for batch in [128, 256] {
        out.push(time_updates(&mut sac, "SAC (2 critics), fused", batch, rounds, updates_per_round)?);
    }
    // The paper's own update, on ChestPush's shapes.
    let mut ddpg = Ddpg::new(PAPER_SHAPES, DdpgConfig::default(), 0, device)?;
    out.push(time_updates(&mut ddpg, "ChestPush DDPG (2 critics, paper)", 128, rounds, updates_per_round)?);
    let fused = DdpgConfig { fused: true, ..DdpgConfig::default() };
    let mut ddpg = Ddpg::new(PAPER_SHAPES, fused.clone(), 0, device)?;
    out.push(time_updates(&mut ddpg, "ChestPush DDPG (2 critics, paper, fused)", 128, rounds, updates_per_round)?);
    // The `faster` profile's 128-wide networks, with the graph's update and the fused one.
    for (config, name) in [(DdpgConfig::default(), "graph"), (fused, "fused")] {
        let mut narrow = config;
        narrow.learner.hidden = vec![128, 128, 128];
        let mut ddpg = Ddpg::new(PAPER_SHAPES, narrow, 0, device)?;
        let name = format!("ChestPush DDPG (2 critics, 3 x 128, {name})");
        out.push(time_updates(&mut ddpg, &name, 128, rounds, updates_per_round)?);
    }
    let mut sac = Sac::new(PAPER_SHAPES, SacConfig::default(), 0, device)?;
    out.push(time_updates(&mut sac, "ChestPush SAC (2 critics, paper)", 128, rounds, updates_per_round)?);
    let mut sac = Sac::new(PAPER_SHAPES, SacConfig { fused: true, ..SacConfig::default() }, 0, device)?;
    out.push(time_updates(&mut sac, "ChestPush SAC (2 critics, paper, fused)", 128, rounds, updates_per_round)?);
    // Issue 42's cheaper updates, each alone: the actor every second update (TD3's delay), the actor through the
    // first critic only (TD3's Q1).
    let delayed = DdpgConfig { actor_interval: 2, ..DdpgConfig::default() };
    let mut ddpg = Ddpg::new(PAPER_SHAPES, delayed, 0, device)?;
    out.push(time_updates(&mut ddpg, "ChestPush DDPG (paper, actor every 2nd)", 128, rounds, updates_per_round)?);
    let first = DdpgConfig { actor_value: crate::ActorValue::First, ..DdpgConfig::default() };
    let mut ddpg = Ddpg::new(PAPER_SHAPES, first, 0, device)?;
    out.push(time_updates(&mut ddpg, "ChestPush DDPG (paper, actor on Q1)", 128, rounds, updates_per_round)?);
    let first = SacConfig { actor_value: crate::ActorValue::First, ..SacConfig::default() };
    let mut sac = Sac::new(PAPER_SHAPES, first, 0, device)?;
    out.push(time_updates(&mut sac, "ChestPush SAC (paper, actor on Q1)", 128, rounds, updates_per_round)?);
    // With motion-level demonstrations: 16 of the 128 rows (the default share, 0.125) cloned through the Q-filter.
    let mut ddpg = Ddpg::new(PAPER_SHAPES, DdpgConfig::default(), 0, device)?;
    out.push(time_mixed_updates(&mut ddpg, "ChestPush DDPG (2 critics, paper)", (128, 16), rounds, updates_per_round)?);
    let mut sac = Sac::new(PAPER_SHAPES, SacConfig::default(), 0, device)?;
    out.push(time_mixed_updates(&mut sac, "ChestPush SAC (2 critics, paper)", (128, 16), rounds, updates_per_round)?);
    Ok(out)
}
