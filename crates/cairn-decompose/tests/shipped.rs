//! Inference on every shipped task with a scripted solver: the inferred file parses, binds against the task's env
//! and ends in the final task, from clean and from noisy episodes.

use cairn_decompose::{RecordOptions, decompose, record};

fn tasks() -> Vec<cairn_demo::Task> {
    cairn_tasks::catalogue().into_iter().filter(cairn_demo::Task::has_scripted).collect()
}

#[test]
fn every_shipped_task_gets_a_decomposition_that_binds() {
    for task in tasks() {
        for k in [1, 3] {
            let episodes = record(&task, &RecordOptions { episodes: k, ..RecordOptions::default() })
                .unwrap_or_else(|e| panic!("{}: {e}", task.name()));
            let (inferred, text) = decompose(&episodes).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
            println!("=== {} (k = {k})\n{text}", task.name());
            let spec = task.spec();
            let parsed = cairn_demo::Decomposition::from_toml_str(&text).unwrap();
            parsed.bind(&spec.goal_layout, &spec.observation_layout).unwrap();
            let last = inferred.decomposition.subgoals.last().unwrap();
            assert!(
                last.goal.iter().all(|(c, s)| s.is_final_of_itself(c)),
                "{}: the last subgoal is the final task",
                task.name()
            );
            // Deterministic: the same episodes, the same file.
            assert_eq!(decompose(&episodes).unwrap().1, text);
        }
    }
}

/// ChestPick from three noisy episodes (noise 0.1): the hand-written four stages (open the lid, grasp, carry over
/// the chest, release as the final task) are all there and no more, the carry within the success threshold of the hand-written point, though
/// the noisy carries pass over the chest 4 cm apart in height and one sets the block down 2 cm off the centre.
#[test]
fn noisy_chest_pick_episodes_keep_the_carry_over_the_chest() {
    let task = cairn_tasks::find("chest-pick").unwrap();
    let episodes = record(&task, &RecordOptions { episodes: 3, noise: 0.1, ..RecordOptions::default() }).unwrap();
    let (inferred, text) = decompose(&episodes).unwrap();
    let subgoals = &inferred.decomposition.subgoals;
    let carry: Vec<&Vec<f32>> = subgoals
        .iter()
        .filter_map(|s| match &s.goal["block"].origin {
            cairn_demo::Origin::Constant(point) => Some(point),
            _ => None,
        })
        .collect();
    assert_eq!(carry.len(), 1, "one carry point:\n{text}");
    let hand_written = [-0.65, 0.0, 0.30];
    let off = carry[0].iter().zip(hand_written).map(|(a, b)| (a - b).powi(2)).sum::<f32>().sqrt();
    assert!(off <= episodes.success_threshold, "carry at {:?}:\n{text}", carry[0]);
    // The carry holds the grasp, as the hand-written one does: the finger closed on the block (held up to the
    // via-point in 2 of the 3 noisy episodes; the third lets go a step before its nearest point) and the gripper
    // at the block.
    let carrying = subgoals.iter().find(|s| matches!(s.goal["block"].origin, cairn_demo::Origin::Constant(_))).unwrap();
    assert_eq!(carrying.goal["finger"], cairn_demo::Source::constant(vec![0.03]), "{text}");
    assert!(matches!(&carrying.goal["gripper"].origin, cairn_demo::Origin::Now(Some(of)) if of == "block"), "{text}");
    assert!(text.contains("gripper at block as it moves: in 3 of 3"), "the grasp in every episode:\n{text}");
    // The release is the final task, as in the hand-written file: the block and the finger settle with the
    // gripper already within the threshold of its final place, so no subgoal stands between the carry and it.
    assert_eq!(subgoals.len(), 4, "open the lid, grasp, carry, the final task:\n{text}");
    let last = inferred.evidence.last().unwrap();
    assert!(last.what.contains("met already as") && last.what.contains("block settle"), "{text}");
}

/// ChestPush from three episodes with noise 0.3 on every action, recorded in closed loop (the solver decides each
/// action from the state it is in, as a teleoperator corrects): the replayed plan never succeeds at that noise,
/// the closed loop does, and the hand-written stages are there: the gripper at the door's keypoint as the door
/// opens, the gripper at the block as it moves, the final task; the clean episodes replay the plan exactly.
#[test]
fn closed_loop_episodes_at_noise_0_3_keep_chest_push_s_stages() {
    let task = cairn_tasks::find("chest-push").unwrap();
    let noisy = RecordOptions { episodes: 3, noise: 0.3, attempts_per_episode: 10, ..RecordOptions::default() };
    assert!(record(&task, &noisy).is_err(), "the plan replayed with noise 0.3 fails");
    let closed = RecordOptions { closed_loop: true, ..noisy };
    let episodes = record(&task, &closed).unwrap();
    let (inferred, text) = decompose(&episodes).unwrap();
    let seen = |what: &str| inferred.evidence.iter().any(|e| e.what.contains(what) && e.episodes == 3);
    assert!(seen("gripper at the observation's door_keypoint_0"), "{text}");
    assert!(seen("gripper at block as it moves"), "{text}");
    assert!(seen("door settle"), "{text}");
    let clean = |closed_loop| record(&task, &RecordOptions { closed_loop, ..RecordOptions::default() }).unwrap();
    assert_eq!(clean(true), clean(false), "without noise, the closed loop is the plan");
    let no_expert = cairn_tasks::find("door-key-15").unwrap();
    let refused = record(&no_expert, &RecordOptions { closed_loop: true, ..RecordOptions::default() }).unwrap_err();
    assert!(refused.to_string().contains("no closed-loop expert"), "{refused}");
}
