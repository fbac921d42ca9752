//! Every way a decomposition can fail to fit an env's layouts is an error naming the subgoal and the component.

use cairn_demo::{Decomposition, DemoError};
use cairn_env::Layout;

fn goal() -> Layout {
    Layout::new([("door", 1), ("block", 3), ("gripper", 3)]).unwrap()
}

fn observation() -> Layout {
    Layout::new([("key", 2), ("flag", 1)]).unwrap()
}

/// Binds a file whose first subgoal (named `probe`) has the given `goal` table; the second is the final task.
fn bind_first(goal_table: &str) -> Result<(), DemoError> {
    let text = format!(
        "[[subgoal]]\nname = \"probe\"\ngoal = {goal_table}\n\n[[subgoal]]\ngoal = {{ door = \"final\", block = \"final\", gripper = \"final\" }}\n"
    );
    Decomposition::from_toml_str(&text)?.bind(&goal(), &observation()).map(|_| ())
}

fn message(goal_table: &str) -> String {
    bind_first(goal_table).unwrap_err().to_string()
}

#[test]
fn a_well_formed_file_binds() {
    bind_first(r#"{ door = "final", block = "now", gripper = { now = "block", offset = [0.03, 0, 0] } }"#).unwrap();
}

#[test]
fn an_unknown_component_is_named() {
    let e = bind_first(r#"{ door = "final", block = "now", gripper = "now", lid = "now" }"#).unwrap_err();
    assert_eq!(
        e,
        DemoError::UnknownComponent {
            subgoal: "subgoal 0 (`probe`)".into(),
            component: "lid".into(),
            known: "door, block, gripper".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "subgoal 0 (`probe`): the goal layout has no component `lid` (it has: door, block, gripper)"
    );
}

#[test]
fn a_missing_component_is_named() {
    let e = message(r#"{ door = "final", block = "now" }"#);
    assert!(e.starts_with("subgoal 0 (`probe`)") && e.contains("`gripper` has no source"), "{e}");
}

#[test]
fn a_missing_component_in_an_unnamed_subgoal_gives_its_index() {
    let text = r#"
        [[subgoal]]
        goal = { door = "final", block = "now", gripper = "now" }
        [[subgoal]]
        goal = { door = "final", block = "final" }
    "#;
    let e = Decomposition::from_toml_str(text).unwrap().bind(&goal(), &observation()).unwrap_err();
    assert_eq!(e, DemoError::MissingComponent { subgoal: "subgoal 1".into(), component: "gripper".into() });
}

#[test]
fn an_offset_of_the_wrong_width_is_named() {
    let e = bind_first(r#"{ door = "final", block = "now", gripper = { now = "block", offset = [0.03, 0] } }"#)
        .unwrap_err();
    assert_eq!(
        e,
        DemoError::WidthMismatch {
            subgoal: "subgoal 0 (`probe`)".into(),
            component: "gripper".into(),
            what: "`offset`".into(),
            got: 2,
            expected: 3
        }
    );
    assert_eq!(
        e.to_string(),
        "subgoal 0 (`probe`), component `gripper`: `offset` has width 2, but `gripper` has width 3"
    );
}

#[test]
fn a_constant_of_the_wrong_width_is_named() {
    let e = message(r#"{ door = { constant = [0.1, 0.2] }, block = "now", gripper = "now" }"#);
    assert!(e.contains("subgoal 0 (`probe`)") && e.contains("`door`") && e.contains("`constant` has width 2"), "{e}");
}

#[test]
fn a_reference_to_a_component_of_another_width_is_named() {
    let e = message(r#"{ door = "final", block = "now", gripper = { now = "door" } }"#);
    assert!(e.contains("component `gripper`") && e.contains("goal component `door` (from `now`) has width 1"), "{e}");
    let e = message(r#"{ door = { final = "block" }, block = "now", gripper = "now" }"#);
    assert!(e.contains("component `door`") && e.contains("goal component `block` (from `final`) has width 3"), "{e}");
    let e = message(r#"{ door = "final", block = { observation = "key" }, gripper = "now" }"#);
    assert!(e.contains("component `block`") && e.contains("observation component `key`"), "{e}");
}

#[test]
fn a_reference_to_an_unknown_component_is_named() {
    let e = bind_first(r#"{ door = "final", block = "now", gripper = { now = "blok" } }"#).unwrap_err();
    assert_eq!(
        e,
        DemoError::UnknownSource {
            subgoal: "subgoal 0 (`probe`)".into(),
            component: "gripper".into(),
            layout: "goal",
            name: "blok".into(),
            known: "door, block, gripper".into()
        }
    );
    let e = message(r#"{ door = { observation = "door" }, block = "now", gripper = "now" }"#);
    assert!(e.contains("observation component `door`") && e.contains("(it has: key, flag)"), "{e}");
}

#[test]
fn the_last_subgoal_must_be_the_final_task() {
    let text = r#"
        [[subgoal]]
        name = "end"
        goal = { door = "final", block = "final", gripper = { final = "block", offset = [0.03, 0, 0] } }
    "#;
    let e = Decomposition::from_toml_str(text).unwrap().bind(&goal(), &observation()).unwrap_err().to_string();
    assert!(e.contains("subgoal 0 (`end`)") && e.contains("component `gripper`") && e.contains("offset"), "{e}");
    let ok = r#"
        [[subgoal]]
        goal = { door = "final", block = { final = "block" }, gripper = { final = "gripper", offset = [0, 0, 0] } }
    "#;
    Decomposition::from_toml_str(ok).unwrap().bind(&goal(), &observation()).unwrap();
}

#[test]
fn non_finite_numbers_are_named() {
    let e = message(r#"{ door = { constant = [nan] }, block = "now", gripper = "now" }"#);
    assert!(e.contains("subgoal 0 (`probe`)") && e.contains("`door`") && e.contains("NaN"), "{e}");
}

#[test]
fn a_decomposition_built_in_code_is_validated_at_bind() {
    let d = Decomposition::default();
    assert_eq!(d.bind(&goal(), &observation()).unwrap_err(), DemoError::NoSubgoals);
}

#[test]
fn unreadable_files_name_the_path() {
    let e = Decomposition::from_file("/nonexistent/decomposition.toml").unwrap_err().to_string();
    assert!(e.starts_with("cannot read `/nonexistent/decomposition.toml`"), "{e}");
}

#[test]
fn no_error_message_ends_with_a_period() {
    let cases = [
        r#"{ door = "final", block = "now", gripper = "now", lid = "now" }"#,
        r#"{ door = "final", block = "now" }"#,
        r#"{ door = "final", block = "now", gripper = { now = "blok" } }"#,
        r#"{ door = "final", block = "now", gripper = { now = "door" } }"#,
        r#"{ door = "final", block = "now", gripper = { nw = "door" } }"#,
        r#"{ door = { constant = [inf] }, block = "now", gripper = "now" }"#,
    ];
    for case in cases {
        let e = message(case);
        assert!(!e.ends_with('.') && !e.ends_with('\n'), "{e:?}");
    }
}
