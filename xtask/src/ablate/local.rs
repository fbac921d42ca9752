//! The local runner: a scheduler keeping `--jobs` `cairn train` processes busy, with a progress line per change.
//!
//! Each child runs in the workspace root with `RAYON_NUM_THREADS=1`, its stdout and stderr appended to
//! `RUN_DIR/train.log`, in a process group of its own so a terminal's Ctrl-C reaches only this runner, which forwards
//! one SIGINT to every child (the trainer checkpoints and exits) and waits for them; a second Ctrl-C sends SIGKILL.
//! A failed cell is reported with the tail of its log and does not stop the others.

use std::collections::VecDeque;
use std::fs::OpenOptions;
use std::io::Write;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

use super::rundir::{self, CellState};
use super::{Invocation, Plan};

/// Lines of a failed cell's `train.log` shown.
const LOG_TAIL_LINES: usize = 20;

/// Interrupts (SIGINT, SIGTERM, SIGHUP) received so far.
static INTERRUPTS: AtomicUsize = AtomicUsize::new(0);

struct Running {
    plan: Plan,
    child: Child,
    started: Instant,
}

/// Counts for the progress line.
#[derive(Debug, Default)]
struct Progress {
    total: usize,
    done: usize,
    failed: Vec<String>,
    interrupted: Vec<String>,
    /// Durations of the cells finished by this runner (not the skipped ones).
    durations: Vec<Duration>,
}

impl Progress {
    fn line(&self, running: &[Running], left: usize, jobs: usize, event: &str) -> String {
        let elapsed: Vec<Duration> = running.iter().map(|r| r.started.elapsed()).collect();
        let eta = match estimate_left(&self.durations, &elapsed, left, jobs) {
            Some(d) => format!("~{}", fmt_eta(d)),
            None => "~?".to_owned(),
        };
        let failed = if self.failed.is_empty() { String::new() } else { format!(", {} failed", self.failed.len()) };
        format!(
            "[{}/{} done, {} running, {left} left{failed}, {eta} left] {event}",
            self.done,
            self.total,
            running.len()
        )
    }
}

/// Time left: the mean duration of the finished cells for each cell not started, plus what remains of that mean for
/// each running cell, shared among `jobs` processes (but never less than the longest single remainder). `None`
/// before any cell finished.
#[must_use]
pub fn estimate_left(finished: &[Duration], running: &[Duration], left: usize, jobs: usize) -> Option<Duration> {
    if finished.is_empty() {
        return None;
    }
    let mean = finished.iter().sum::<Duration>() / finished.len() as u32;
    let remainders: Vec<Duration> = running.iter().map(|e| mean.saturating_sub(*e)).collect();
    let work = mean * left as u32 + remainders.iter().sum::<Duration>();
    let longest =
        remainders.iter().max().copied().unwrap_or_default().max(if left > 0 { mean } else { Duration::ZERO });
    Some((work / jobs.max(1) as u32).max(longest))
}

/// A duration as `41s`, `3m05s` or `1h02m`.
#[must_use]
pub fn fmt_elapsed(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}

/// A time-left estimate as `40s`, `12m` or `1h05m`.
#[must_use]
pub fn fmt_eta(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m", (s + 30) / 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}

fn start(plan: &Plan, inv: &Invocation) -> Result<Child> {
    if plan.state == CellState::Fresh {
        rundir::prepare_fresh(&plan.run_dir)
            .with_context(|| format!("could not prepare {}", plan.run_dir.display()))?;
    }
    let log_path = plan.run_dir.join("train.log");
    let mut log = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("could not open {}", log_path.display()))?;
    let args = inv.args(plan);
    writeln!(log, "==> cargo xtask ablate: {} {}", inv.cairn.display(), args.join(" "))?;
    let err = log.try_clone()?;
    Command::new(&inv.cairn)
        .args(&args)
        .current_dir(&inv.workdir)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(err)
        .process_group(0)
        .spawn()
        .with_context(|| format!("could not start {}", inv.cairn.display()))
}

fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => status.to_string(),
    }
}

fn indent(text: &str) -> String {
    text.lines().map(|l| format!("    | {l}")).collect::<Vec<_>>().join("\n")
}

/// Runs the plans' cells, `jobs` at a time, skipping the finished ones.
///
/// # Errors
///
/// When a cell failed (after all others ran) or the run was interrupted.
pub fn run(plans: Vec<Plan>, inv: &Invocation, jobs: usize) -> Result<()> {
    // Installing the handler twice (only in tests that call `run` twice in one process) is harmless to skip.
    let _ = ctrlc::set_handler(|| {
        INTERRUPTS.fetch_add(1, Ordering::SeqCst);
    });
    let mut progress = Progress { total: plans.len(), ..Progress::default() };
    let mut queue = VecDeque::new();
    for plan in plans {
        match plan.state {
            CellState::Finished(_) => {
                progress.done += 1;
                println!("{} skipped (finished)", plan.cell.name());
            }
            _ => queue.push_back(plan),
        }
    }
    let to_resume = queue.iter().filter(|p| p.state == CellState::Resume).count();
    println!(
        "ablate: {} cells ({} finished, {to_resume} to resume, {} to start), profile {}, {jobs} at a time, runs in {}",
        progress.total,
        progress.done,
        queue.len() - to_resume,
        inv.profile,
        inv.out.display()
    );

    let mut running: Vec<Running> = Vec::new();
    let mut signalled = 0;
    loop {
        let interrupts = INTERRUPTS.load(Ordering::SeqCst);
        if interrupts > signalled {
            let signal = if interrupts == 1 { Signal::SIGINT } else { Signal::SIGKILL };
            println!(
                "interrupted: sending {signal} to {} running cell(s){}",
                running.len(),
                if interrupts == 1 { " and waiting for their checkpoints (Ctrl-C again to kill)" } else { "" }
            );
            for r in &running {
                let _ = kill(Pid::from_raw(r.child.id() as i32), signal);
            }
            signalled = interrupts;
        }
        while interrupts == 0 && running.len() < jobs {
            let Some(plan) = queue.pop_front() else { break };
            match start(&plan, inv) {
                Ok(child) => {
                    let how = if plan.state == CellState::Resume { "resumed" } else { "started" };
                    let event = format!("{} {how}", plan.cell.name());
                    running.push(Running { plan, child, started: Instant::now() });
                    println!("{}", progress.line(&running, queue.len(), jobs, &event));
                }
                Err(e) => {
                    progress.failed.push(plan.cell.name());
                    let event = format!("{} FAILED to start: {e:#}", plan.cell.name());
                    println!("{}", progress.line(&running, queue.len(), jobs, &event));
                }
            }
        }
        let mut i = 0;
        while i < running.len() {
            let Some(status) = running[i].child.try_wait()? else {
                i += 1;
                continue;
            };
            let r = running.swap_remove(i);
            let took = r.started.elapsed();
            let name = r.plan.cell.name();
            let event = match rundir::state(&r.plan.run_dir, inv.epochs) {
                Ok(CellState::Finished(success)) if status.success() => {
                    progress.done += 1;
                    progress.durations.push(took);
                    let success = success.map_or_else(String::new, |s| format!(" (final success {s:.2})"));
                    format!("{name} finished in {}{success}", fmt_elapsed(took))
                }
                _ if signalled > 0 => {
                    progress.interrupted.push(name.clone());
                    format!("{name} interrupted after {} ({}), will resume", fmt_elapsed(took), describe(status))
                }
                _ => {
                    progress.failed.push(name.clone());
                    let why = if status.success() {
                        "exited 0 but summary.json does not say finished".to_owned()
                    } else {
                        describe(status)
                    };
                    let log = r.plan.run_dir.join("train.log");
                    format!(
                        "{name} FAILED after {} ({why}); last lines of {}:\n{}",
                        fmt_elapsed(took),
                        log.display(),
                        indent(&rundir::tail(&log, LOG_TAIL_LINES))
                    )
                }
            };
            println!("{}", progress.line(&running, queue.len(), jobs, &event));
        }
        if running.is_empty() && (queue.is_empty() || interrupts > 0) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }

    let not_started = queue.len();
    println!(
        "ablate: {} of {} cells finished, {} failed, {} interrupted, {not_started} not started; runs in {}",
        progress.done,
        progress.total,
        progress.failed.len(),
        progress.interrupted.len(),
        inv.out.display()
    );
    println!("next: cargo xtask report --runs {}", inv.out.display());
    if !progress.failed.is_empty() {
        bail!(
            "{} cell(s) failed: {} (their logs: RUN_DIR/train.log; run the same command again to retry them)",
            progress.failed.len(),
            progress.failed.join(", ")
        );
    }
    if signalled > 0 {
        bail!("interrupted: run the same command again to resume");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_durations() {
        assert_eq!(fmt_elapsed(Duration::from_secs(41)), "41s");
        assert_eq!(fmt_elapsed(Duration::from_secs(185)), "3m05s");
        assert_eq!(fmt_elapsed(Duration::from_secs(3720)), "1h02m");
        assert_eq!(fmt_eta(Duration::from_secs(40)), "40s");
        assert_eq!(fmt_eta(Duration::from_secs(719)), "12m");
        assert_eq!(fmt_eta(Duration::from_secs(3900)), "1h05m");
    }

    #[test]
    fn estimates_time_left() {
        let s = Duration::from_secs;
        assert_eq!(estimate_left(&[], &[s(5)], 3, 2), None);
        // Mean 60 s; 4 left and two running 30 s and 50 s in: (240 + 30 + 10) / 2 = 140 s.
        assert_eq!(estimate_left(&[s(40), s(80)], &[s(30), s(50)], 4, 2), Some(s(140)));
        // Nothing left but one cell 10 s in: 50 s, not 50 / 2.
        assert_eq!(estimate_left(&[s(60)], &[s(10)], 0, 2), Some(s(50)));
        // Overran the mean: no negative time.
        assert_eq!(estimate_left(&[s(60)], &[s(90)], 0, 2), Some(s(0)));
    }

    #[test]
    fn progress_line_reads_like_the_spec() {
        let p = Progress {
            total: 9,
            done: 3,
            durations: vec![Duration::from_secs(41); 3],
            failed: vec!["x".into()],
            ..Progress::default()
        };
        let line = p.line(&[], 4, 2, "door-key-15__dqn__ad__11 finished in 41s (final success 0.93)");
        assert!(line.starts_with("[3/9 done, 0 running, 4 left, 1 failed, ~"), "{line}");
        assert!(line.ends_with("left] door-key-15__dqn__ad__11 finished in 41s (final success 0.93)"), "{line}");
    }
}
