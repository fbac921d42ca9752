//! The command as a user runs it.

use std::process::Command;

fn cairn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cairn")).args(args).output().expect("cairn runs")
}

#[test]
fn tasks_lists_every_task_with_its_sizes() {
    let out = cairn(&["tasks"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["door-key-15", "door-key-25", "door-key-35", "point-reach", "cell: 2", "discrete(3)"] {
        assert!(text.contains(needle), "{needle} missing in\n{text}");
    }
}

#[test]
fn tasks_json_is_machine_readable() {
    let out = cairn(&["tasks", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let door = v.as_array().unwrap().iter().find(|t| t["name"] == "door-key-15").unwrap();
    assert_eq!(door["observation"], 9);
    assert_eq!(door["goal"], 2);
    assert_eq!(door["max_episode_steps"], 40);
}

#[test]
fn unknown_subcommands_fail_with_help() {
    let out = cairn(&["fly"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("Usage"));
}
