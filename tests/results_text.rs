//! The tables of `docs/results.md` that carry a `<!-- check: ... -->` line are recomputed from the committed run
//! directories: a number typed into the text that the files do not say fails here, naming the table, row and cell.
//!
//! The line above a table says where its runs are and what each cell holds:
//!
//! ```text
//! <!-- check: dir=docs/results/fast task=chest-push algo=sac cells=final+first>=0.9 -->
//! <!-- check: dir=docs/results/paper task=door-key-25 algo=dqn columns=seed,variant,epochs,first>=0.5+skip,... -->
//! ```
//!
//! With `cells=`, the table's rows are seeds and its other columns variants (`vanilla`, `ad`, `adae`), every cell
//! holding the same items; with `columns=`, each row is one run (its `seed` and `variant` columns name it) and each
//! column its own items. The items of a cell are its numbers (and `never`) in order, matched to the kinds joined
//! by `+`: `final` (the last epoch's final-goal test), `last5` (the mean of the last five), `best`, `epochs` (the
//! epochs run), `first>=X` (the first epoch whose test reached X; `never` if none), `held>=X` (the epoch by which
//! three tests in a row had reached X), `eval` / `eval-chained` (the final evaluation's direct and chained
//! success), `skip` (a number not checked, such as wall minutes). A parenthesis of words (`(about 7 of them paused)`)
//! is commentary and not read. Success values are compared as printed to two decimals.

use std::collections::BTreeMap;
use std::path::Path;

use cairn_run_dir::{Summary, parse_metrics};
use cairn_tests::workspace_root;

/// What one item of a cell is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Seed,
    Variant,
    Epochs,
    Final,
    Last5,
    Best,
    First(f64),
    Held(f64),
    Eval,
    EvalChained,
    Skip,
}

fn kind(word: &str) -> Kind {
    let threshold = |rest: &str| rest.parse::<f64>().unwrap_or_else(|_| panic!("a threshold in `{word}`"));
    match word {
        "seed" => Kind::Seed,
        "variant" => Kind::Variant,
        "epochs" => Kind::Epochs,
        "final" => Kind::Final,
        "last5" => Kind::Last5,
        "best" => Kind::Best,
        "eval" => Kind::Eval,
        "eval-chained" => Kind::EvalChained,
        "skip" => Kind::Skip,
        _ if word.starts_with("first>=") => Kind::First(threshold(&word[7..])),
        _ if word.starts_with("held>=") => Kind::Held(threshold(&word[6..])),
        _ => panic!("unknown item `{word}` in a check line"),
    }
}

fn kinds(spec: &str) -> Vec<Kind> {
    spec.split('+').map(kind).collect()
}

/// A table's check line.
#[derive(Debug)]
struct Check {
    dir: String,
    task: String,
    algo: String,
    /// `cells=`: every variant cell's items.
    cells: Option<Vec<Kind>>,
    /// `columns=`: each column's items.
    columns: Option<Vec<Vec<Kind>>>,
}

fn parse_check(line: &str) -> Check {
    let body = line.trim().trim_start_matches("<!-- check:").trim_end_matches("-->");
    let fields: BTreeMap<&str, &str> = body
        .split_whitespace()
        .map(|pair| pair.split_once('=').unwrap_or_else(|| panic!("`{pair}` in `{line}` is not key=value")))
        .collect();
    let get = |key: &str| fields.get(key).map(|v| (*v).to_string());
    Check {
        dir: get("dir").expect("dir="),
        task: get("task").expect("task="),
        algo: get("algo").expect("algo="),
        cells: fields.get("cells").map(|spec| kinds(spec)),
        columns: fields.get("columns").map(|spec| spec.split(',').map(kinds).collect()),
    }
}

/// One item read from a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Token {
    Number(f64),
    Never,
}

/// Whether a parenthesis is data (numbers, `epoch`, `never`, units) rather than commentary.
fn is_data(group: &str) -> bool {
    group
        .split(|c: char| c.is_whitespace() || c == ',')
        .all(|word| word.is_empty() || word.parse::<f64>().is_ok() || ["epoch", "never", "min", "s"].contains(&word))
}

fn tokens(cell: &str) -> Vec<Token> {
    let mut text = cell.replace("**", "");
    // Commentary in parentheses is dropped; data in parentheses is read like the rest.
    while let Some(open) = text.find('(') {
        let close = text[open..].find(')').map_or(text.len(), |i| open + i);
        let inner = text[open + 1..close].to_string();
        let keep = if is_data(&inner) { format!(" {inner} ") } else { " ".to_string() };
        text.replace_range(open..(close + 1).min(text.len()), &keep);
    }
    let text = text.replace("not reached", "never");
    text.split(|c: char| c.is_whitespace() || c == ',' || c == ';' || c == '/')
        .filter_map(
            |word| {
                if word == "never" { Some(Token::Never) } else { word.parse::<f64>().ok().map(Token::Number) }
            },
        )
        .collect()
}

/// The numbers of one committed run.
struct Run {
    tests: Vec<(u32, f64)>,
    summary: Summary,
}

impl Run {
    fn read(dir: &Path) -> Self {
        let text =
            std::fs::read_to_string(dir.join("metrics.csv")).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let (metrics, _) = parse_metrics(&text).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let tests = metrics.rows.iter().map(|row| (row.epoch, row.final_success)).collect();
        Self { tests, summary: Summary::read(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) }
    }

    fn first(&self, threshold: f64) -> Option<u32> {
        self.tests.iter().find(|(_, s)| *s >= threshold - 1e-6).map(|(epoch, _)| *epoch)
    }

    fn held(&self, threshold: f64) -> Option<u32> {
        self.tests.windows(3).find(|w| w.iter().all(|(_, s)| *s >= threshold - 1e-6)).map(|w| w[2].0)
    }

    fn last5(&self) -> f64 {
        let tail = &self.tests[self.tests.len().saturating_sub(5)..];
        tail.iter().map(|(_, s)| s).sum::<f64>() / tail.len() as f64
    }

    /// What an item of kind `kind` should read, `None` for `never`.
    fn expected(&self, kind: Kind) -> Option<f64> {
        let eval = || self.summary.final_evaluation.as_ref().expect("the run has a final evaluation");
        match kind {
            Kind::Epochs => Some(self.tests.len() as f64),
            Kind::Final => self.tests.last().map(|(_, s)| *s),
            Kind::Last5 => Some(self.last5()),
            Kind::Best => self.tests.iter().map(|(_, s)| *s).reduce(f64::max),
            Kind::First(t) => self.first(t).map(f64::from),
            Kind::Held(t) => self.held(t).map(f64::from),
            Kind::Eval => Some(f64::from(eval().final_success)),
            Kind::EvalChained => Some(f64::from(eval().chained_success)),
            Kind::Seed | Kind::Variant | Kind::Skip => None,
        }
    }
}

/// Compares a cell's items with the run's; the items after a `never` may be absent (no wall time, no hold).
fn check_cell(kinds: &[Kind], cell: &str, run: &Run) -> Result<(), String> {
    let read = tokens(cell);
    let mut read = read.iter();
    let mut saw_never = false;
    for &kind in kinds {
        let Some(&token) = read.next() else {
            return if saw_never { Ok(()) } else { Err(format!("`{cell}` has no item for {kind:?}")) };
        };
        if kind == Kind::Skip {
            continue;
        }
        let expected = run.expected(kind);
        let agrees = match (token, expected) {
            (Token::Never, None) => true,
            (Token::Number(printed), Some(value)) => match kind {
                Kind::Epochs | Kind::First(_) | Kind::Held(_) => (printed - value).abs() < 1e-9,
                _ => (printed - value).abs() <= 0.005 + 1e-6,
            },
            _ => false,
        };
        saw_never |= token == Token::Never;
        if !agrees {
            return Err(format!("`{cell}`: {kind:?} reads {token:?}, the files say {expected:?}"));
        }
    }
    Ok(())
}

fn variant(name: &str) -> &'static str {
    match name.trim().trim_matches('*') {
        "vanilla" => "vanilla",
        "ad" | "AD" => "ad",
        "adae" | "AD+AE" => "adae",
        other => panic!("`{other}` is not a variant"),
    }
}

fn cells(line: &str) -> Vec<String> {
    let line = line.trim().trim_start_matches('|').trim_end_matches('|');
    line.split('|').map(|c| c.trim().to_string()).collect()
}

/// Checks one table (its lines after the check line); returns what disagrees.
fn check_table(check: &Check, table: &[&str], root: &Path) -> Vec<String> {
    let run = |seed: &str, variant: &str| {
        let name = format!("{}__{}__{}__{}", check.task, check.algo, variant, seed.trim());
        Run::read(&root.join(&check.dir).join(name))
    };
    let header = cells(table[0]);
    let mut wrong = Vec::new();
    for line in &table[2..] {
        let row = cells(line);
        if let Some(items) = &check.cells {
            for (column, cell) in header.iter().zip(&row).skip(1) {
                if let Err(e) = check_cell(items, cell, &run(&row[0], variant(column))) {
                    wrong.push(format!("seed {}, {column}: {e}", row[0]));
                }
            }
        } else if let Some(columns) = &check.columns {
            assert_eq!(columns.len(), row.len(), "the check line names every column of `{line}`");
            let at =
                |wanted: Kind| row[columns.iter().position(|c| c == &[wanted]).expect("a seed and a variant")].clone();
            let this = run(&at(Kind::Seed), variant(&at(Kind::Variant)));
            for (items, cell) in columns.iter().zip(&row) {
                if matches!(items[..], [Kind::Seed] | [Kind::Variant]) {
                    continue;
                }
                if let Err(e) = check_cell(items, cell, &this) {
                    wrong.push(format!("seed {}, {}: {e}", at(Kind::Seed), at(Kind::Variant)));
                }
            }
        }
    }
    wrong
}

#[test]
fn the_checked_tables_of_results_md_say_what_the_committed_runs_say() {
    let root = workspace_root();
    let text = std::fs::read_to_string(root.join("docs/results.md")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut checked = 0;
    let mut wrong = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if !line.trim_start().starts_with("<!-- check:") {
            continue;
        }
        let check = parse_check(line);
        let start = (i + 1..lines.len()).find(|&j| lines[j].starts_with('|')).expect("a table after the check line");
        let end = (start..lines.len()).find(|&j| !lines[j].starts_with('|')).unwrap_or(lines.len());
        for problem in check_table(&check, &lines[start..end], &root) {
            wrong.push(format!("docs/results.md, the table at line {}: {problem}", start + 1));
        }
        checked += end - start - 2;
    }
    assert!(checked >= 30, "only {checked} rows are checked");
    assert!(wrong.is_empty(), "{} cells disagree with the files:\n{}", wrong.len(), wrong.join("\n"));
}

#[test]
fn cells_are_read_as_their_items_and_commentary_is_not() {
    use Token::{Never, Number};
    assert_eq!(tokens("**0.93** (epoch 14)"), [Number(0.93), Number(14.0)]);
    assert_eq!(tokens("0.00 (never)"), [Number(0.0), Never]);
    assert_eq!(tokens("epoch 10, 1.00"), [Number(10.0), Number(1.0)]);
    assert_eq!(
        tokens("1.00 (0.92), epoch 37, 23.7 min (about 7 of them paused for measurements); held by 41"),
        [Number(1.0), Number(0.92), Number(37.0), Number(23.7), Number(41.0)]
    );
    assert_eq!(tokens("never (best test 0.00)"), [Never]);
    assert_eq!(tokens("0.89 / 0.96"), [Number(0.89), Number(0.96)]);
    assert_eq!(tokens("not reached"), [Never]);
}

#[test]
fn a_cell_that_disagrees_is_named() {
    let run = Run {
        tests: vec![(1, 0.2), (2, 0.9333), (3, 0.9), (4, 0.9667), (5, 0.8)],
        summary: serde_json::from_value(serde_json::json!({
            "name": "t__a__ad__1", "task": "t", "algo": "a", "variant": "ad", "seed": 1, "profile": "p",
            "epochs_planned": 5, "epochs_done": 5, "finished": true, "final_success": 0.8, "best_success": 0.9667,
            "episodes": 5, "env_steps": 5, "updates": 5, "wall_seconds": 1.0, "subgoals": ["goal"]
        }))
        .unwrap(),
    };
    check_cell(&kinds("final+first>=0.9+held>=0.9"), "0.80 (epoch 2), held by 4", &run).unwrap();
    check_cell(&kinds("last5+best"), "0.76 0.97", &run).unwrap();
    let err = check_cell(&kinds("final+first>=0.9"), "0.80 (epoch 3)", &run).unwrap_err();
    assert!(err.contains("First(0.9) reads Number(3.0), the files say Some(2.0)"), "{err}");
    assert!(check_cell(&kinds("first>=0.99+skip"), "never", &run).is_ok(), "nothing follows a never");
    assert!(check_cell(&kinds("final"), "0.80", &run).is_ok());
    assert!(check_cell(&kinds("final"), "0.81", &run).is_err());
    assert!(check_cell(&kinds("best"), "0.96", &run).is_err(), "0.9667 truncated, not rounded");
}
