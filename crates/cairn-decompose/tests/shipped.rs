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
