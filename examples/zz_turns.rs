use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::sim::{BrakeMode, Course, lap_trace, simulate_lap};
fn main() {
    let laps: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(1);
    let mut s = Scenario::default_embedded();
    if laps > 1 {
        s.race.laps = laps;
        s.race.stops_m = vec![1200.0];
    }
    let o = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    let mut tr = Vec::new();
    simulate_lap(
        &s,
        &Course::new(&s),
        &o.z,
        BrakeMode::Regenerative,
        Some(&mut tr),
    );
    let n = s.segments_per_lap();
    let rules = s.segment_rules();
    let turns = ecolap::model::landmarks::turns(&s.track);
    for lap in 0..laps.min(2) {
        let t = lap_trace(&tr, lap, s.track.length_m());
        let ins = ecolap::sim::instructions::instructions(
            &o.z[lap * n..(lap + 1) * n],
            &rules[lap * n..(lap + 1) * n],
            &t,
            10.0,
            &s.race.stops_m,
        );
        println!("lap {} : {} instructions", lap + 1, ins.len());
        for i in ins {
            println!(
                "  {:<50} {}",
                i.text(),
                ecolap::model::landmarks::place(&turns, i.from_m)
            );
        }
    }
}
