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
//! holding the same items; with `columns=`, each row is one run (its `seed` and `variant` columns name it, or a `cell`
//! column such as `ChestPush, DDPG, ad` with a `seed` column or the line's `seed=`) and each column its own items; with
//! `curve=final` (and `seed=`), the columns are epochs and each row a variant's final-goal test at each. The items of a
//! cell are its numbers (and `never`) in order, matched to the kinds joined by `+`: `final` (the last epoch's
//! final-goal test), `last5` (the mean of the last five), `best`, `epochs` (the epochs run), `episodes` (the training
//! episodes by the last epoch), `first>=X` (the first epoch whose test reached X; `never` if none), `first-episodes>=X`
//! (the training episodes then), `first-minutes>=X` (the run's wall clock then, in minutes), `minutes` (the run's wall
//! clock at its end, `summary.json`'s, its final evaluation included), `held>=X` (the epoch by which three tests in a
//! row had reached X), `eval` / `eval-chained` (the final evaluation's direct and chained success), `skip` (a number
//! not checked, such as wall minutes where `first-minutes` is not used). A parenthesis of words (`(about 7 of them
//! paused)`) is commentary and not read. Success values are compared as printed to two decimals.

use std::collections::BTreeMap;
use std::path::Path;

use cairn_run_dir::{Summary, parse_metrics};
use cairn_tests::workspace_root;

/// What one item of a cell is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Seed,
    Variant,
    Cell,
    Epochs,
    Episodes,
    Final,
    Last5,
    Best,
    First(f64),
    FirstEpisodes(f64),
    FirstMinutes(f64),
    Minutes,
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
        "cell" => Kind::Cell,
        "epochs" => Kind::Epochs,
        "episodes" => Kind::Episodes,
        "final" => Kind::Final,
        "last5" => Kind::Last5,
        "best" => Kind::Best,
        "eval" => Kind::Eval,
        "eval-chained" => Kind::EvalChained,
        "skip" => Kind::Skip,
        "minutes" => Kind::Minutes,
        _ if word.starts_with("first>=") => Kind::First(threshold(&word[7..])),
        _ if word.starts_with("first-episodes>=") => Kind::FirstEpisodes(threshold(&word[16..])),
        _ if word.starts_with("first-minutes>=") => Kind::FirstMinutes(threshold(&word[15..])),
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
    /// `seed=`, for a table whose rows name their cell (`ChestPush, DDPG, ad`) and not their seed.
    seed: Option<String>,
    /// `cells=`: every variant cell's items.
    cells: Option<Vec<Kind>>,
    /// `curve=final`: the table's columns are epochs, its rows variants' final-goal tests by epoch.
    curve: bool,
    /// `columns=`: each column's items.
    columns: Option<Vec<Vec<Kind>>>,
    /// `quotes=`: the file under `dir` whose intervals and score lists the table's cells quote.
    quotes: Option<String>,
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
        task: get("task").unwrap_or_default(),
        algo: get("algo").unwrap_or_default(),
        seed: get("seed"),
        cells: fields.get("cells").map(|spec| kinds(spec)),
        columns: fields.get("columns").map(|spec| spec.split(',').map(kinds).collect()),
        curve: fields.get("curve") == Some(&"final"),
        quotes: get("quotes"),
    }
}

/// A number as printed with a decimal point (`0.93`), after the punctuation around it is trimmed.
fn decimal(word: &str) -> Option<&str> {
    let word = word.trim_matches(|c: char| "(),;:.".contains(c));
    (word.contains('.') && word.parse::<f64>().is_ok()).then_some(word)
}

/// A count of episodes as the report prints it (`3,200`, `640`) or an unbounded end (`inf`).
fn episodes(word: &str) -> Option<&str> {
    let digits = word.chars().filter(char::is_ascii_digit).count();
    (word == "inf" || (digits > 0 && word.chars().all(|c| c.is_ascii_digit() || c == ','))).then_some(word)
}

/// What a cell quotes: its intervals of decimals (`0.93 [0.92, 0.93]`) and of episodes (`3,200 [2,560, 3,840]`,
/// `not reached (> 6,400) [5,440, inf]`), and its lists of two or more decimals joined by ` / `
/// (`0.00 / 0.00 / 0.95`), each as the report would print it.
fn quotes(cell: &str) -> Vec<String> {
    let text = cell.replace("**", "");
    let mut found = Vec::new();
    let mut rest = text.as_str();
    while let Some(open) = rest.find('[') {
        let Some(close) = rest[open..].find(']').map(|i| open + i) else { break };
        let before = &rest[..open];
        let point = before.split_whitespace().last().and_then(decimal);
        let bounds: Vec<&str> = rest[open + 1..close].split(',').map(str::trim).collect();
        let counts: Vec<&str> = rest[open + 1..close].split(", ").map(str::trim).collect();
        if let (Some(point), [low, high]) = (point, &bounds[..])
            && decimal(low).is_some()
            && decimal(high).is_some()
        {
            found.push(format!("{point} [{low}, {high}]"));
        } else if let [low, high] = &counts[..]
            && episodes(low).is_some()
            && episodes(high).is_some()
        {
            let point = before.trim_end();
            if let Some(start) = point.rfind("not reached (> ")
                && point.ends_with(')')
            {
                found.push(format!("{} [{low}, {high}]", &point[start..]));
            } else if let Some(point) = point.split_whitespace().last().and_then(episodes)
                && point != "inf"
            {
                found.push(format!("{point} [{low}, {high}]"));
            }
        }
        rest = &rest[close + 1..];
    }
    // Exact p-values as split counts (`p = 1/252`, the report's `(1/252)`).
    for (at, _) in text.match_indices("p = ") {
        let fraction: String = text[at + 4..].chars().take_while(|c| c.is_ascii_digit() || *c == '/').collect();
        if let Some((k, n)) = fraction.split_once('/')
            && !k.is_empty()
            && !n.is_empty()
        {
            found.push(format!("({fraction})"));
        }
    }
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut i = 0;
    while i < words.len() {
        let mut list = Vec::new();
        if let Some(first) = decimal(words[i]) {
            list.push(first);
            let mut j = i + 1;
            while j + 1 < words.len() && words[j] == "/" && !words[j - 1].ends_with([')', ',', ';']) {
                let Some(next) = decimal(words[j + 1]) else { break };
                list.push(next);
                j += 2;
            }
            if list.len() >= 2 {
                found.push(list.join(" / "));
                i = j;
                continue;
            }
        }
        i += 1;
    }
    found
}

/// The quotes of a `quotes=` table that its report does not print.
fn check_quotes(table: &[&str], report: &str) -> Vec<String> {
    let mut wrong = Vec::new();
    for line in &table[2..] {
        let row = cells(line);
        for quote in row.iter().flat_map(|cell| quotes(cell)) {
            if !report.contains(&quote) {
                wrong.push(format!("row `{}`: `{quote}` is not in the report", row[0]));
            }
        }
    }
    wrong
}

/// One item read from a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Token {
    Number(f64),
    Never,
}

/// Whether a parenthesis is data (numbers, `epoch`, `episodes`, `never`, units) rather than commentary.
fn is_data(group: &str) -> bool {
    group.split(|c: char| c.is_whitespace() || c == ',').all(|word| {
        word.is_empty() || word.parse::<f64>().is_ok() || ["epoch", "episodes", "never", "min", "s"].contains(&word)
    })
}

fn tokens(cell: &str) -> Vec<Token> {
    let mut text = without_thousands_commas(&cell.replace("**", ""));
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

/// `14,720` as `14720`: a comma between a digit and exactly three digits.
fn without_thousands_commas(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let digit = |i: usize| chars.get(i).is_some_and(char::is_ascii_digit);
    (0..chars.len())
        .filter(|&i| !(chars[i] == ',' && i > 0 && digit(i - 1) && (1..=3).all(|k| digit(i + k)) && !digit(i + 4)))
        .map(|i| chars[i])
        .collect()
}

/// The numbers of one committed run.
struct Run {
    /// (epoch, episodes, final-goal success) of every test.
    tests: Vec<(u32, f64, f64)>,
    /// The wall clock at every test, in seconds.
    wall: Vec<f64>,
    summary: Summary,
}

impl Run {
    fn read(dir: &Path) -> Self {
        let text =
            std::fs::read_to_string(dir.join("metrics.csv")).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let (metrics, _) = parse_metrics(&text).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let tests = metrics.rows.iter().map(|row| (row.epoch, row.episodes, row.final_success)).collect();
        let wall = metrics.rows.iter().map(|row| row.wall_seconds).collect();
        Self { tests, wall, summary: Summary::read(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) }
    }

    /// The index of the first test that reached `threshold`.
    fn first_index(&self, threshold: f64) -> Option<usize> {
        self.tests.iter().position(|(_, _, s)| *s >= threshold - 1e-6)
    }

    fn first(&self, threshold: f64) -> Option<&(u32, f64, f64)> {
        self.first_index(threshold).map(|i| &self.tests[i])
    }

    fn held(&self, threshold: f64) -> Option<u32> {
        self.tests.windows(3).find(|w| w.iter().all(|(_, _, s)| *s >= threshold - 1e-6)).map(|w| w[2].0)
    }

    fn last5(&self) -> f64 {
        let tail = &self.tests[self.tests.len().saturating_sub(5)..];
        tail.iter().map(|(_, _, s)| s).sum::<f64>() / tail.len() as f64
    }

    /// What an item of kind `kind` should read, `None` for `never`.
    fn expected(&self, kind: Kind) -> Option<f64> {
        let eval = || self.summary.final_evaluation.as_ref().expect("the run has a final evaluation");
        match kind {
            Kind::Epochs => Some(self.tests.len() as f64),
            Kind::Episodes => self.tests.last().map(|(_, episodes, _)| *episodes),
            Kind::Final => self.tests.last().map(|(_, _, s)| *s),
            Kind::Last5 => Some(self.last5()),
            Kind::Best => self.tests.iter().map(|(_, _, s)| *s).reduce(f64::max),
            Kind::First(t) => self.first(t).map(|(epoch, _, _)| f64::from(*epoch)),
            Kind::FirstEpisodes(t) => self.first(t).map(|(_, episodes, _)| *episodes),
            Kind::FirstMinutes(t) => self.first_index(t).map(|i| self.wall[i] / 60.0),
            Kind::Minutes => Some(self.summary.wall_seconds / 60.0),
            Kind::Held(t) => self.held(t).map(f64::from),
            Kind::Eval => Some(f64::from(eval().final_success)),
            Kind::EvalChained => Some(f64::from(eval().chained_success)),
            Kind::Seed | Kind::Variant | Kind::Cell | Kind::Skip => None,
        }
    }
}

/// Compares a cell's items with the run's; the items after a `never` may be absent (no wall time, no hold), and a
/// `never` where a skipped number would be (`never` for "wall, episodes") answers the next item.
fn check_cell(kinds: &[Kind], cell: &str, run: &Run) -> Result<(), String> {
    let read = tokens(cell);
    let mut read = read.iter().peekable();
    let mut saw_never = false;
    for &kind in kinds {
        if kind == Kind::Skip {
            if let Some(Token::Number(_)) = read.peek() {
                read.next();
            }
            continue;
        }
        let Some(&token) = read.next() else {
            return if saw_never { Ok(()) } else { Err(format!("`{cell}` has no item for {kind:?}")) };
        };
        let expected = run.expected(kind);
        let agrees = match (token, expected) {
            (Token::Never, None) => true,
            (Token::Number(printed), Some(value)) => match kind {
                Kind::Epochs | Kind::Episodes | Kind::First(_) | Kind::FirstEpisodes(_) | Kind::Held(_) => {
                    (printed - value).abs() < 1e-9
                }
                Kind::FirstMinutes(_) | Kind::Minutes => (printed - value).abs() <= 0.05 + 1e-6,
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

/// A row of a curve table: its label names a variant (`AD`, `AD: final-goal success (direct)`; other rows, such as
/// chained tests, are not read), each column headed by an epoch its test then.
fn check_curve_row(header: &[String], row: &[String], run: &dyn Fn(&str) -> Run) -> Vec<String> {
    let label = row[0].replace("**", "");
    let (name, rest) = label.split_once(':').unwrap_or((label.as_str(), ""));
    if !(rest.is_empty() || rest.contains("final-goal success")) {
        return Vec::new();
    }
    let this = run(variant(name));
    let mut wrong = Vec::new();
    for (epoch, cell) in header.iter().zip(row).skip(1) {
        let Ok(epoch) = epoch.parse::<u32>() else { continue };
        let test = this.tests.iter().find(|(e, _, _)| *e == epoch).map(|(_, _, s)| *s);
        let printed = tokens(cell).first().copied();
        let agrees = matches!((printed, test), (Some(Token::Number(p)), Some(s)) if (p - s).abs() <= 0.005 + 1e-6);
        if !agrees {
            wrong.push(format!("{name}, epoch {epoch}: `{cell}`, the files say {test:?}"));
        }
    }
    wrong
}

fn variant(name: &str) -> &'static str {
    match name.trim().trim_matches('*') {
        "vanilla" => "vanilla",
        "ad" | "AD" => "ad",
        "adae" | "AD+AE" => "adae",
        "ae" | "AE" => "ae",
        "mo" | "MO" => "mo",
        "admo" | "AD+MO" => "admo",
        other => panic!("`{other}` is not a variant"),
    }
}

/// `ChestPush, DDPG, ad` as (`chest-push`, `ddpg`, `ad`).
fn cell_name(cell: &str) -> (String, String, &'static str) {
    let parts: Vec<&str> = cell.split(',').map(str::trim).collect();
    let [task, algo, name] = parts[..] else { panic!("`{cell}` is not `Task, ALGO, variant`") };
    let mut kebab = String::new();
    for (i, c) in task.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            kebab.push('-');
        }
        kebab.push(c.to_ascii_lowercase());
    }
    (kebab, algo.to_ascii_lowercase(), variant(name))
}

fn cells(line: &str) -> Vec<String> {
    let line = line.trim().trim_start_matches('|').trim_end_matches('|');
    line.split('|').map(|c| c.trim().to_string()).collect()
}

/// Checks one table (its lines after the check line); returns what disagrees.
fn check_table(check: &Check, table: &[&str], root: &Path) -> Vec<String> {
    let read = |task: &str, algo: &str, seed: &str, variant: &str| {
        Run::read(&root.join(&check.dir).join(format!("{task}__{algo}__{variant}__{}", seed.trim())))
    };
    let run = |seed: &str, variant: &str| read(&check.task, &check.algo, seed, variant);
    let header = cells(table[0]);
    let mut wrong = Vec::new();
    for line in &table[2..] {
        let row = cells(line);
        if check.curve {
            wrong.extend(check_curve_row(&header, &row, &|name| run(check.seed.as_deref().expect("seed="), name)));
        } else if let Some(items) = &check.cells {
            for (column, cell) in header.iter().zip(&row).skip(1) {
                if let Err(e) = check_cell(items, cell, &run(&row[0], variant(column))) {
                    wrong.push(format!("seed {}, {column}: {e}", row[0]));
                }
            }
        } else if let Some(columns) = &check.columns {
            assert_eq!(columns.len(), row.len(), "the check line names every column of `{line}`");
            let at = |wanted: Kind| columns.iter().position(|c| c == &[wanted]).map(|i| row[i].clone());
            let (this, label) = match (at(Kind::Cell), check.seed.clone().or_else(|| at(Kind::Seed))) {
                (Some(cell), Some(seed)) => {
                    let (task, algo, name) = cell_name(&cell);
                    (read(&task, &algo, &seed, name), format!("{cell}, seed {seed}"))
                }
                _ => {
                    let (seed, name) = (at(Kind::Seed).expect("a seed column"), at(Kind::Variant).expect("a variant"));
                    (run(&seed, variant(&name)), format!("seed {seed}, {name}"))
                }
            };
            for (items, cell) in columns.iter().zip(&row) {
                if matches!(items[..], [Kind::Seed] | [Kind::Variant] | [Kind::Cell]) {
                    continue;
                }
                if let Err(e) = check_cell(items, cell, &this) {
                    wrong.push(format!("{label}: {e}"));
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
        let problems = match &check.quotes {
            Some(file) => {
                let path = root.join(&check.dir).join(file);
                let report = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                check_quotes(&lines[start..end], &report)
            }
            None => check_table(&check, &lines[start..end], &root),
        };
        for problem in problems {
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
    assert_eq!(tokens("6.1 min, 3,520"), [Number(6.1), Number(3520.0)]);
    assert_eq!(tokens("7, 9, 8"), [Number(7.0), Number(9.0), Number(8.0)]);
    assert_eq!(cell_name("BlockStack, SAC, AD+AE"), ("block-stack".into(), "sac".into(), "adae"));
}

#[test]
fn intervals_and_score_lists_are_read_as_quotes() {
    assert_eq!(
        quotes("ChestPick: P = 1.00 [1.00, 1.00] with DDPG; mean AD **0.93 [0.92, 0.93]** (DDPG)"),
        ["1.00 [1.00, 1.00]", "0.93 [0.92, 0.93]"]
    );
    assert_eq!(
        quotes("vanilla is 0.32 [0.00, 0.95] (0.00 / 0.00 / 0.95)."),
        ["0.32 [0.00, 0.95]", "0.00 / 0.00 / 0.95"]
    );
    assert_eq!(quotes("AD+AE 0.90 / 0.84 against AD 0.92 / 0.89 / 0.89"), ["0.90 / 0.84", "0.92 / 0.89 / 0.89"]);
    assert!(
        quotes("AD 2,880 (median of 2,560 / 3,200 / 2,880) [a note]").is_empty(),
        "integers and words are not quotes"
    );
    assert_eq!(quotes("0.93 (DDPG), 0.94 / 0.95"), ["0.94 / 0.95"], "a list does not run across a comma");
    assert_eq!(
        quotes("AD 3,200 [2,560, 3,840] against not reached (> 6,400) [5,440, inf]; 640 [320, 960]"),
        ["3,200 [2,560, 3,840]", "not reached (> 6,400) [5,440, inf]", "640 [320, 960]"]
    );
    assert_eq!(quotes("p = 1/252 each; p = 0.05 is no fraction"), ["(1/252)"]);
    let table = ["| claim | measured |", "|---|---|", "| 1 | AD 0.93 [0.92, 0.93], seeds 0.93 / 0.92 |"];
    assert!(check_quotes(&table, "0.93 [0.92, 0.93] ... 0.93 / 0.93 / 0.92").is_empty());
    let wrong = check_quotes(&table, "0.93 [0.92, 0.94] ... 0.93 / 0.92");
    assert_eq!(wrong, ["row `1`: `0.93 [0.92, 0.93]` is not in the report"]);
}

#[test]
fn a_cell_that_disagrees_is_named() {
    let run = Run {
        tests: vec![(1, 10.0, 0.2), (2, 20.0, 0.9333), (3, 30.0, 0.9), (4, 40.0, 0.9667), (5, 50.0, 0.8)],
        wall: vec![60.0, 120.0, 180.0, 240.0, 300.0],
        summary: serde_json::from_value(serde_json::json!({
            "name": "t__a__ad__1", "task": "t", "algo": "a", "variant": "ad", "seed": 1, "profile": "p",
            "epochs_planned": 5, "epochs_done": 5, "finished": true, "final_success": 0.8, "best_success": 0.9667,
            "episodes": 5, "env_steps": 5, "updates": 5, "wall_seconds": 300.0, "subgoals": ["goal"]
        }))
        .unwrap(),
    };
    check_cell(&kinds("final+first>=0.9+held>=0.9"), "0.80 (epoch 2), held by 4", &run).unwrap();
    check_cell(&kinds("last5+best"), "0.76 0.97", &run).unwrap();
    check_cell(&kinds("skip+first-episodes>=0.9"), "6.1 min, 20", &run).unwrap();
    check_cell(&kinds("skip+first-episodes>=0.99"), "never", &run).unwrap();
    check_cell(&kinds("first-minutes>=0.9+first-episodes>=0.9"), "2.0 min, 20", &run).unwrap();
    check_cell(&kinds("minutes"), "5.0 min (2 of them paused)", &run).unwrap();
    check_cell(&kinds("epochs+episodes"), "5 (50 episodes)", &run).unwrap();
    assert!(check_cell(&kinds("epochs+episodes"), "5 (40 episodes)", &run).is_err());
    assert!(check_cell(&kinds("minutes"), "5.1 min", &run).is_err());
    assert!(check_cell(&kinds("first>=0.9+first-minutes>=0.9"), "epoch 2 (3.0 min)", &run).is_err());
    assert!(check_cell(&kinds("skip+first-episodes>=0.9"), "never", &run).is_err());
    let err = check_cell(&kinds("final+first>=0.9"), "0.80 (epoch 3)", &run).unwrap_err();
    assert!(err.contains("First(0.9) reads Number(3.0), the files say Some(2.0)"), "{err}");
    assert!(check_cell(&kinds("first>=0.99+skip"), "never", &run).is_ok(), "nothing follows a never");
    assert!(check_cell(&kinds("final"), "0.80", &run).is_ok());
    assert!(check_cell(&kinds("final"), "0.81", &run).is_err());
    assert!(check_cell(&kinds("best"), "0.96", &run).is_err(), "0.9667 truncated, not rounded");
}
