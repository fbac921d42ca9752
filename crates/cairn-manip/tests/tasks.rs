//! Every task keeps the env contract, is solved by its scripted solver, and survives random actions.
//!
//! The long runs (500 seeds per task, 1e6 random steps per task) are `#[ignore]`d: run them with
//! `cargo test -p cairn-manip --release -- --ignored`; their figures are in the README.

use cairn_env::GoalEnv;
use cairn_manip::{ManipConfig, ManipEnv, ManipTask, PhysicsConfig, robustness, scripted};

const PAPER_TASKS: [ManipTask; 3] = [ManipTask::CHEST_PUSH, ManipTask::CHEST_PICK, ManipTask::block_stack(2)];

#[test]
fn every_task_keeps_the_contract() {
    for task in ManipTask::all() {
        robustness::conformance(task, 0..3).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
    }
}

#[test]
fn the_paper_layouts() {
    for (task, obs, goal, actions, threshold) in [
        (ManipTask::CHEST_PUSH, 44, "door: 1, block: 3, gripper: 3", 3, 0.05),
        (ManipTask::CHEST_PICK, 44, "door: 1, block: 3, gripper: 3, finger: 1", 4, 0.03),
        (ManipTask::block_stack(2), 40, "first_block: 3, second_block: 3, gripper: 3, finger: 1", 4, 0.03),
    ] {
        let env = ManipEnv::new(task).unwrap();
        let spec = env.spec();
        assert_eq!(spec.observation_dim(), obs);
        assert_eq!(spec.goal_layout.to_string(), goal);
        assert_eq!(spec.action_dim(), actions);
        assert_eq!(spec.reward.threshold, threshold);
        assert_eq!(spec.max_episode_steps, 50);
        assert!(!spec.terminates_on_success);
    }
}

#[test]
fn resets_are_deterministic_and_seeds_differ() {
    for task in ManipTask::all() {
        let mut a = ManipEnv::new(task).unwrap();
        let mut b = ManipEnv::new(task).unwrap();
        assert_eq!(a.reset(5), b.reset(5));
        assert_ne!(a.reset(5), a.reset(6), "{}", task.name());
    }
}

#[test]
fn bad_actions_are_errors_and_change_nothing() {
    let mut env = ManipEnv::new(ManipTask::CHEST_PICK).unwrap();
    assert!(env.step(&[0.0; 4]).is_err(), "before reset");
    env.reset(1);
    let before = env.observe().unwrap();
    for bad in [vec![0.0; 3], vec![0.0; 5], vec![f32::NAN, 0.0, 0.0, 0.0], vec![0.0, f32::NEG_INFINITY, 0.0, 0.0]] {
        assert!(env.step(&bad).is_err());
    }
    assert_eq!(env.observe().unwrap(), before);
    assert_eq!(env.steps(), 0);
}

#[test]
fn bad_configs_name_the_key() {
    let mut config = ManipConfig::new(ManipTask::block_stack(7));
    assert!(ManipEnv::with_config(config).unwrap_err().to_string().contains("blocks"));
    config.task = ManipTask::REACH;
    config.physics = PhysicsConfig { palm_max_speed: 0.0, ..PhysicsConfig::default() };
    assert!(ManipEnv::with_config(config).unwrap_err().to_string().contains("palm_max_speed"));
}

/// 20 seeds per task; the 500-seed figures (>= 95 %) are in the README and the ignored test below.
#[test]
fn scripted_solvers_solve_the_tasks() {
    for task in ManipTask::all() {
        let report = scripted::evaluate(task, 1000..1020).unwrap();
        println!("{}: {}/{} failures {:?}", report.task, report.solved, report.episodes, report.failures);
        assert!(report.solved >= 18, "{}: {}/20, failures {:?}", report.task, report.solved, report.failures);
    }
}

#[test]
fn random_actions_break_nothing() {
    for task in ManipTask::all() {
        let report = robustness::random_run(task, 20_000, 3).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
        assert_eq!(report.steps, 20_000);
    }
}

#[test]
#[ignore = "500 seeds per task, about 15 s in release"]
fn scripted_solvers_on_500_seeds() {
    for task in ManipTask::all() {
        let report = scripted::evaluate(task, 0..500).unwrap();
        println!("{}: {:.1} % failures {:?}", report.task, 100.0 * report.rate(), report.failures);
        if PAPER_TASKS.contains(&task) {
            assert!(report.rate() >= 0.95, "{}: {:.3}", report.task, report.rate());
        }
    }
}

#[test]
#[ignore = "1e6 random steps per task, a few minutes in release"]
fn a_million_random_steps_per_task() {
    for task in ManipTask::all() {
        let report = robustness::random_run(task, 1_000_000, 11).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
        println!("{}: {report:?}", task.name());
    }
}

#[test]
fn the_door_latches_exactly_at_its_open_limit() {
    for (task, open) in [(ManipTask::CHEST_PUSH, 0.12), (ManipTask::CHEST_PICK, 0.10)] {
        let mut env = ManipEnv::new(task).unwrap();
        let mut solver = scripted::ScriptedSolver::new(&env).unwrap();
        env.reset(2);
        let mut latched_at = None;
        for t in 0..50 {
            let action = solver.act(&env).unwrap();
            let step = env.step(&action).unwrap();
            let door = step.observation.achieved_goal[0];
            if let Some(t0) = latched_at {
                assert_eq!(door, open, "{}: the door moved after latching at step {t0}", task.name());
            } else if env.scene().unwrap().door_latched() {
                assert_eq!(door, open);
                latched_at = Some(t);
            } else {
                assert!((0.0..open).contains(&door));
            }
        }
        assert!(latched_at.is_some_and(|t| t < 15), "{}: opened at {latched_at:?}", task.name());
    }
}

#[test]
fn episodes_render_to_png_and_gif() {
    use cairn_manip::render::{Camera, record_scripted, save_gif, save_png};
    let dir = std::env::temp_dir().join(format!("cairn-manip-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut short = ManipConfig::new(ManipTask::CHEST_PUSH);
    short.max_steps = 4;
    let mut env_short = ManipEnv::with_config(short).unwrap();
    let views = record_scripted(&mut env_short, 0, &[Camera::front(96, 72), Camera::side(96, 72)]).unwrap();
    assert_eq!((views.len(), views[0].len()), (2, 5));
    save_png(&views[0][0], dir.join("first.png")).unwrap();
    save_gif(&views[1], dir.join("episode.gif"), 100).unwrap();
    assert!(std::fs::metadata(dir.join("first.png")).unwrap().len() > 100);
    assert!(std::fs::metadata(dir.join("episode.gif")).unwrap().len() > 100);
    assert!(save_png(&views[0][0], dir.join("missing-dir").join("x.png")).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
