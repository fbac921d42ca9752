//! The markdown of the evidence across seeds (`report.md`'s "Intervals over seeds" and "The paper's claims").

use std::fmt::Write as _;

use crate::bootstrap::SEED;
use crate::evidence::{
    ALPHA, Estimates, Estimator, LAST_EPOCHS, TARGET, estimate_text, median_text, mixed_commits, p_text,
};
use crate::exact::Time;

fn times_text(times: &[Time]) -> String {
    let each: Vec<String> = times
        .iter()
        .map(|t| {
            let e = crate::table::episodes_text(t.episodes);
            if t.censored { format!(">{e}") } else { e }
        })
        .collect();
    each.join(", ")
}

fn processors_text(processors: &[(String, usize)]) -> String {
    processors.iter().map(|(name, n)| format!("{name} x{n}")).collect::<Vec<_>>().join(", ")
}

/// The finished seeds of one cell (0 where it has none).
fn seed_count(estimates: &Estimates, task: &str, algo: &str, variant: &str) -> usize {
    estimates
        .cells
        .iter()
        .find(|c| c.cell.task == task && c.cell.algo == algo && c.cell.variant == variant)
        .map_or(0, |c| c.cell.runs.len())
}

/// The markdown section of the estimates.
#[must_use]
pub fn render(estimates: &Estimates) -> String {
    let mut s = String::new();
    let window = estimates.window;
    let replicates = estimates.replicates;
    let _ = writeln!(s, "## Intervals over seeds\n");
    let _ = writeln!(
        s,
        "Final score of a run, one estimator per task and algorithm (`source`): every run's final evaluation \
         (`summary.json`, `final_test_episodes` episodes of the last policy; `eval`) where every finished run of \
         every variant there has one, else every run's last {LAST_EPOCHS} epochs' tests pooled (`last5`); the other \
         estimator is in the next table. Successes are counted as integers out of their episodes, so equal shares \
         tie exactly. Mean and IQM over seeds with 95 % stratified-bootstrap percentile intervals ({replicates} \
         replicates, seed {SEED}); with one seed the interval is the point. Episodes to {TARGET}: a run reaches it \
         at the first epoch whose last {window} tests pooled (fewer at the start) hold at least {TARGET} of their \
         episodes, the same rule on every task; a run that never does is censored at its own budget (`>`); the \
         median is the Kaplan-Meier median with its 95 % bootstrap interval (`not reached` where the estimated \
         share below {TARGET} never falls to one half). Only finished runs count; `processors` are those that \
         created the runs (with their kernel path; `unrecorded` before 2026-12-17), `commits` the code.\n"
    );
    let _ = writeln!(
        s,
        "| task | algo | variant | seeds | source | scores | mean [95 % CI] | IQM [95 % CI] | episodes to {TARGET}, median \
         [95 % CI] | each seed | processors | commits |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for e in &estimates.cells {
        let cell = &e.cell;
        let mut commits: Vec<String> =
            cell.runs.iter().map(|r| r.commit.clone().unwrap_or_else(|| "unrecorded".into())).collect();
        commits.dedup();
        let values: Vec<String> = cell.runs.iter().map(|r| format!("{:.2}", r.score)).collect();
        let times: Vec<Time> = cell.runs.iter().map(|r| r.time).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell.task,
            cell.algo,
            cell.variant,
            cell.runs.len(),
            cell.runs.first().map_or("-", |r| r.source.label()),
            values.join(" / "),
            estimate_text(&e.mean),
            estimate_text(&e.iqm),
            e.median_time.as_ref().map_or("-".into(), median_text),
            times_text(&times),
            processors_text(&e.processors),
            commits.join(", "),
        );
    }
    render_other(&mut s, estimates);
    let _ = writeln!(s, "\n### Probability of improvement\n");
    let _ = writeln!(
        s,
        "P(X > Y): the chance that a run of X ends with a higher final score than a run of Y (ties count one half), \
         with its 95 % interval (X's and Y's seeds resampled independently; 0.5 is no difference), and the exact \
         one-sided Mann-Whitney p-value of X above Y (the share of the splits of the pooled runs whose statistic is \
         at least the observed one; with every run of X above every run of Y it is 1/252 on five seeds against \
         five, 1/20 on three against three, where the interval is `1.00 [1.00, 1.00]`). Not corrected for the many \
         comparisons here; the claims table below is.\n"
    );
    let _ = writeln!(s, "| task | algo | comparison | P(X > Y) [95 % CI] | p (exact, one-sided) | seeds (X / Y) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for i in &estimates.improvements {
        let seeds = |v: &str| seed_count(estimates, &i.task, &i.algo, v);
        let _ = writeln!(
            s,
            "| {} | {} | {} > {} | {} | {} | {} / {} |",
            i.task,
            i.algo,
            i.x,
            i.y,
            estimate_text(&i.estimate),
            p_text(&i.p),
            seeds(&i.x),
            seeds(&i.y)
        );
    }
    if !estimates.spreads.is_empty() {
        render_spreads(&mut s, estimates);
    }
    if !estimates.claims.is_empty() {
        render_claims(&mut s, estimates);
    }
    let cells: Vec<_> = estimates.cells.iter().map(|c| c.cell.clone()).collect();
    let mixed = mixed_commits(&cells);
    if !mixed.is_empty() {
        let _ = writeln!(
            s,
            "\n**Mixed code versions**: these cells' runs were created by different commits (or some before \
             provenance was recorded): {}.",
            mixed.join(", ")
        );
    }
    s
}

/// The cells scored by the other estimator.
fn render_other(s: &mut String, estimates: &Estimates) {
    let _ = writeln!(s, "\n### The other estimator\n");
    let _ = writeln!(
        s,
        "Each cell scored by the estimator its comparisons do not use: the last {LAST_EPOCHS} epochs where they use \
         the final evaluation, the final evaluation where they use the last epochs (`-` for a seed without one; no \
         mean then).\n"
    );
    let _ = writeln!(s, "| task | algo | variant | source | scores | mean [95 % CI] |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for o in &estimates.other {
        let scores: Vec<String> = o.scores.iter().map(|(_, v)| v.map_or("-".into(), |v| format!("{v:.2}"))).collect();
        let missing: Vec<String> =
            o.scores.iter().filter(|(_, v)| v.is_none()).map(|(seed, _)| seed.to_string()).collect();
        let mean = match &o.mean {
            Some(mean) => estimate_text(mean),
            None if o.source == Estimator::FinalEvaluation => {
                format!("none: seeds {} have no final evaluation", missing.join(", "))
            }
            None => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            o.task,
            o.algo,
            o.variant,
            o.source.label(),
            scores.join(" / "),
            mean
        );
    }
}

/// The subsection of the spread ratios.
fn render_spreads(s: &mut String, estimates: &Estimates) {
    let _ = writeln!(s, "\n### Spread across seeds: AD+AE against AD\n");
    let _ = writeln!(
        s,
        "The paper's claim that adaptive exploration lowers the variance, read across seeds: the sample standard \
         deviation (n − 1) of AD+AE's final scores over its seeds divided by AD's, with its 95 % interval (each \
         variant's seeds resampled independently; a replicate in which AD's seeds are one seed drawn every time has \
         no spread, so its ratio is infinite, and the interval's high end is `inf` when more than 2.5 % of them do: \
         with three seeds 1 in 9). Below 1 is a narrower spread with AD+AE; an interval holding 1 is no evidence \
         either way.\n"
    );
    let _ = writeln!(s, "| task | algo | std AD+AE | std AD | std ratio AD+AE / AD [95 % CI] | seeds (AD+AE / AD) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for spread in &estimates.spreads {
        let seeds = |v: &str| seed_count(estimates, &spread.task, &spread.algo, v);
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {:.3} | {} | {} / {} |",
            spread.task,
            spread.algo,
            spread.std_adae,
            spread.std_ad,
            estimate_text(&spread.ratio),
            seeds("adae"),
            seeds("ad")
        );
    }
}

/// The claims table: every claim on every task and algorithm, with Holm's correction over all its rows.
fn render_claims(s: &mut String, estimates: &Estimates) {
    let family = estimates.claims.len();
    let _ = writeln!(s, "\n### The paper's claims, a row per task and algorithm\n");
    let _ = writeln!(
        s,
        "Every claim on every task and algorithm that has both cells, whatever it shows. p: one-sided and exact \
         over the splits of the pooled runs (Mann-Whitney on the final scores for claim 1; Gehan's test on the \
         censored episodes to {TARGET} for claims 2 and 3b; for claim 3 the same test on each run's absolute \
         deviation from its cell's mean score, exact over the splits, approximate as a test of spread). Holm: the \
         p-value after Holm's correction over the rows of the same claim (its family: the claim on every task and \
         algorithm); the claim holds on a row where it is below {ALPHA}. Holm (all): the correction over all \
         {family} rows, the stricter reading. With three seeds a cell no p-value is below 1/20, and with five none \
         below 1/252, so a three-seed row never survives a correction over two or more rows.\n"
    );
    let _ = writeln!(
        s,
        "| claim | task | algo | seeds (X / Y) | source | measured | p | Holm | verdict | Holm (all) | processors |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &estimates.claims {
        let verdict = if row.holds { "**holds**" } else { "not shown" };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} | {} | {} | {} | {:.3} | {verdict} | {:.3} | {} |",
            row.claim.text(),
            row.task,
            row.algo,
            row.seeds.0,
            row.seeds.1,
            row.source.label(),
            row.measured,
            p_text(&row.p),
            row.holm,
            row.holm_all,
            processors_text(&row.processors),
        );
    }
}
