//! The README's GA figures: the strategy GA's energy against the DP's global
//! optimum, for both genomes (`--ga bands` and `--ga plain`), with the paper's
//! budget (population 580, 100 generations), over seeds 1 to 5, on the default
//! lap and on the 7-lap race with a stop at 1200 m in every lap; and the GAs'
//! local search started from the DP's plan.
//!
//! Run: `cargo run --release --example ga_vs_dp [lap|race]`
//! (both when no argument; the race takes about 4 minutes on 2 cores).

use std::time::Instant;

use ecolap::model::Scenario;
use ecolap::opt::defaults;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::polish::ActionSearch;
use ecolap::opt::strategy::GaGenome;
use ecolap::sim::rules::Shortfalls;
use ecolap::sim::{BrakeMode, Course, simulate_lap};

fn main() {
    let which = std::env::args().nth(1);
    let lap = Scenario::default_embedded();
    let mut race = lap.clone();
    race.race.laps = 7;
    race.race.stops_m = vec![1200.0];
    for (key, name, s) in [("lap", "lap", &lap), ("race", "7-lap race", &race)] {
        if which.as_deref().is_some_and(|w| w != key) {
            continue;
        }
        let brake = BrakeMode::Regenerative;
        let dp = optimize_strategy_dp(s, brake, &DpSettings::default());
        println!("{name}: DP {:.1} J", dp.summary.energy_j);
        // The GAs' memetic local search started from the DP's plan: how far the
        // DP is from a local optimum in the exact simulator.
        let course = Course::new(s);
        let t = Instant::now();
        let (z, _, evaluations) =
            ActionSearch::new(s, &course, brake).polish(dp.z.clone(), 12_000, None);
        let polished = simulate_lap(s, &course, &z, brake, None);
        println!(
            "  local search from the DP's plan: {:.1} J  {:+.3} %  {evaluations} evaluations  {:.1} s{}",
            polished.energy_j,
            100.0 * (polished.energy_j / dp.summary.energy_j - 1.0),
            t.elapsed().as_secs_f64(),
            if Shortfalls::of(&s.planning(), &polished).is_legal() {
                ""
            } else {
                "  NOT LEGAL"
            }
        );
        for genome in [GaGenome::Bands, GaGenome::Plain] {
            let mut above = Vec::new();
            for seed in 1..=5 {
                let settings = genome.settings(
                    s,
                    defaults::STRATEGY_POPULATION,
                    defaults::STRATEGY_GENERATIONS,
                    seed,
                );
                let t = Instant::now();
                let o = genome.optimize(s, brake, &settings, None, |_| {});
                let pct = 100.0 * (o.summary.energy_j / dp.summary.energy_j - 1.0);
                println!(
                    "  {:<5} seed {seed}: {:>10.1} J  {pct:+.2} %  {} evaluations  {:.1} s{}",
                    genome.name(),
                    o.summary.energy_j,
                    o.evaluations,
                    t.elapsed().as_secs_f64(),
                    if o.feasible { "" } else { "  NOT LEGAL" }
                );
                above.push(pct);
            }
            let worst = above.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mean = above.iter().sum::<f64>() / above.len() as f64;
            println!(
                "  {:<5} mean {mean:+.2} %, worst {worst:+.2} %",
                genome.name()
            );
        }
    }
}
