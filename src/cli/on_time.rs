//! `optimize strategy --on-time-probability P`: the smallest time margin whose DP
//! plan, driven as a driver drives it (`ecolap robustness`), finishes on time with
//! probability P; and what that margin costs against the optimum at the limit.
//! The margin is chosen on one seed and reported on another, so the reported
//! probability is not the one the choice was tuned to.

use std::time::Instant;

use serde::Serialize;

use super::args::{OnOff, OptStrategyArgs};
use super::print_json;
use ecolap::io::atomic::write_atomic;
use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::sim::robustness::{Trials, drive_plan};
use ecolap::sim::{Action, BrakeMode};

/// The margins tried first, s; the answer is then refined between the last
/// too-small one and the first that reaches P.
const MARGINS_S: [f64; 14] = [
    0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0,
];
/// The refinement stops at this width, s.
const RESOLUTION_S: f64 = 0.25;
/// Runs of the reporting Monte Carlo.
const REPORT_RUNS: usize = 10_000;

#[derive(Serialize, Clone, Copy)]
struct Tried {
    margin_s: f64,
    energy_j: f64,
    p_on_time: f64,
}

#[derive(Serialize)]
struct Report {
    on_time_probability: f64,
    margin_s: f64,
    energy_j: f64,
    time_s: f64,
    /// The DP optimum with no margin at all, J: what a perfect driver would spend.
    nominal_optimum_j: f64,
    cost_j: f64,
    cost_pct: f64,
    /// P(on time) on the reporting seed (`report_runs` runs) and on the choosing one.
    p_on_time: f64,
    p_on_time_choosing: f64,
    choose_seed: u64,
    report_seed: u64,
    choose_runs: usize,
    report_runs: usize,
    tried: Vec<Tried>,
    z: Vec<i8>,
    elapsed_s: f64,
}

/// The margin search and its report.
pub fn by_risk(args: &OptStrategyArgs, s: &Scenario, p: f64) -> anyhow::Result<()> {
    let t0 = Instant::now();
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        anyhow::bail!("--on-time-probability: expected a probability in (0, 1), found {p}");
    }
    let spreads = args.spreads.spreads();
    spreads.validate()?;
    if args.risk_runs == 0 {
        anyhow::bail!("--risk-runs: expected at least 1 run");
    }
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let mut search = MarginSearch {
        scenario: s,
        brake,
        settings: DpSettings {
            speed_step_mps: args.dp_speed_step_mps,
            ..DpSettings::default()
        },
        trials: Trials::new(s, brake, spreads, args.risk_runs, args.ga.seed)?,
        tried: Vec::new(),
    };
    let (nominal_optimum_j, chosen, z) = search.smallest_margin(p)?;
    let report_seed = args.ga.seed.wrapping_add(1);
    let reported = drive_plan(s, brake, &z, &spreads, REPORT_RUNS, report_seed)?;
    let mut tried = search.tried;
    tried.sort_by(|a, b| a.margin_s.total_cmp(&b.margin_s));
    let report = Report {
        on_time_probability: p,
        margin_s: chosen.margin_s,
        energy_j: chosen.energy_j,
        time_s: reported.nominal_time_s,
        nominal_optimum_j,
        cost_j: chosen.energy_j - nominal_optimum_j,
        cost_pct: 100.0 * (chosen.energy_j - nominal_optimum_j) / nominal_optimum_j,
        p_on_time: reported.p_on_time,
        p_on_time_choosing: chosen.p_on_time,
        choose_seed: args.ga.seed,
        report_seed,
        choose_runs: args.risk_runs,
        report_runs: REPORT_RUNS,
        tried,
        z: z.iter().map(|a| a.z()).collect(),
        elapsed_s: t0.elapsed().as_secs_f64(),
    };
    if let Some(path) = &args.save {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if args.output.json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// The search over margins: each margin's DP plan, driven on the choosing runs.
struct MarginSearch<'a> {
    scenario: &'a Scenario,
    brake: BrakeMode,
    settings: DpSettings,
    trials: Trials<'a>,
    tried: Vec<Tried>,
}

impl MarginSearch<'_> {
    /// The DP plan at `margin_s` and how often it is on time (None: no plan meets
    /// the rules with that margin).
    fn judge(&mut self, margin_s: f64) -> anyhow::Result<Option<(Tried, Vec<Action>)>> {
        let mut sc = self.scenario.clone();
        sc.drivability.time_margin_s = margin_s;
        let o = optimize_strategy_dp(&sc, self.brake, &self.settings);
        if !o.feasible {
            return Ok(None);
        }
        let r = self.trials.drive(&o.z)?;
        let t = Tried {
            margin_s,
            energy_j: o.summary.energy_j,
            p_on_time: r.p_on_time,
        };
        self.tried.push(t);
        Ok(Some((t, o.z)))
    }

    /// The smallest margin found that reaches `p`: the optimum's energy with no
    /// margin, and the chosen margin with its plan.
    fn smallest_margin(&mut self, p: f64) -> anyhow::Result<(f64, Tried, Vec<Action>)> {
        let nominal = self
            .judge(0.0)?
            .ok_or_else(|| anyhow::anyhow!("no plan meets the rules here even without a margin"))?;
        let nominal_optimum_j = nominal.0.energy_j;
        if nominal.0.p_on_time >= p {
            return Ok((nominal_optimum_j, nominal.0, nominal.1));
        }
        let (mut lo, mut found) = (0.0, None);
        for &m in &MARGINS_S[1..] {
            match self.judge(m)? {
                Some(x) if x.0.p_on_time >= p => {
                    found = Some(x);
                    break;
                }
                Some(_) => lo = m,
                None => break,
            }
        }
        let Some(mut best) = found else {
            let top = self
                .tried
                .iter()
                .max_by(|a, b| a.p_on_time.total_cmp(&b.p_on_time));
            anyhow::bail!(
                "--on-time-probability {p}: no margin up to {} s reaches it under these spreads \
                 (the best: {:.1} % at {} s); loosen the spreads or the race-time limit",
                MARGINS_S[MARGINS_S.len() - 1],
                100.0 * top.map_or(0.0, |t| t.p_on_time),
                top.map_or(0.0, |t| t.margin_s)
            );
        };
        // Refine between the last margin that fell short and the first that reached P.
        while best.0.margin_s - lo > RESOLUTION_S {
            let mid = 0.5 * (lo + best.0.margin_s);
            match self.judge(mid)? {
                Some(x) if x.0.p_on_time >= p => best = x,
                _ => lo = mid,
            }
        }
        Ok((nominal_optimum_j, best.0, best.1))
    }
}

fn print_report(report: &Report) {
    println!(
        "the smallest time margin whose DP plan finishes on time in {:.0} % of runs as driven:",
        100.0 * report.on_time_probability
    );
    println!(
        "  margin {:.2} s: {:.1} J in {:.1} s as planned, on time in {:.1} % ({} runs, seed {}; {:.1} % on the choosing seed {})",
        report.margin_s,
        report.energy_j,
        report.time_s,
        100.0 * report.p_on_time,
        report.report_runs,
        report.report_seed,
        100.0 * report.p_on_time_choosing,
        report.choose_seed
    );
    if report.cost_j.abs() < 0.05 {
        println!("  robustness costs nothing here: the optimum at the limit already reaches it");
    } else {
        println!(
            "  costs {:+.1} J ({:+.2} %) against the optimum at the limit ({:.1} J)",
            report.cost_j, report.cost_pct, report.nominal_optimum_j
        );
    }
    println!("  margins tried (s: J, on time):");
    for t in &report.tried {
        println!(
            "    {:>6.2}: {:.1} J, {:.1} %",
            t.margin_s,
            t.energy_j,
            100.0 * t.p_on_time
        );
    }
    println!("  in {:.2} s", report.elapsed_s);
}
