//! Abstract demonstrations make DQN learn DoorKey-15 where vanilla DQN does not, in the same budget.
//!
//! Budget: 3 epochs of the paper's schedule (2,400 episodes, 96,000 updates), one seed. What is compared is the
//! success of the whole task with its subgoals handed over in order (the chained test of the final goal): after 3
//! epochs AD reaches 0.87 and vanilla 0.00 (seed 11, `docs/results/door-key-15-early/`). The final goal given
//! directly from the reset state needs more epochs than CI allows (0.10 against 0.03 after 4 epochs; the full
//! runs and their commands are in `docs/results.md`).

use std::sync::atomic::AtomicBool;

use cairn_train::{Algo, Profile, Quiet, RunConfig, Trainer, Variant, resolve};

fn chained_final_success(variant: Variant) -> (f32, Vec<f32>) {
    cairn_agents::single_threaded();
    let run = RunConfig::new("door-key-15", Algo::DQN, variant, 11, "");
    let config = resolve(run, &Profile::builtin("paper").unwrap(), None, &[], Some(3)).unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(cairn_tasks::find("door-key-15").unwrap(), config, out.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(trainer.dir().join(cairn_run_dir::METRICS)).unwrap();
    let (metrics, _) = cairn_run_dir::parse_metrics(&text).unwrap();
    let chained: Vec<f32> = metrics.rows.last().unwrap().chained.iter().map(|c| c.unwrap() as f32).collect();
    (chained[2], chained)
}

#[test]
fn abstract_demonstrations_beat_vanilla_on_door_key_15() {
    let ad = std::thread::spawn(|| chained_final_success(Variant::Ad));
    let (vanilla, vanilla_all) = chained_final_success(Variant::Vanilla);
    let (ad, ad_all) = ad.join().unwrap();
    println!("chained success after 3 epochs: ad {ad_all:?}, vanilla {vanilla_all:?}");
    assert!(ad >= 0.5, "AD reached only {ad} on the whole chained task");
    assert!(vanilla + 0.3 <= ad, "vanilla ({vanilla}) is not clearly below AD ({ad})");
}
