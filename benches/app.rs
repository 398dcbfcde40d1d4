//! Benchmarks of the app: one full re-simulation after an edit (lap + braking), and
//! (the bench also copies the precomputed course, which the app does not), and
//! the live optimum (an edit until its DP optimum is on screen), and
//! one frame of the whole UI at 1600×900 (laid out, tessellated and painted
//! with the 3D view as the window paints it, less the present) on whatever adapter wgpu picks: with the 3D view redrawn, with it
//! unchanged (idle; its layout and its painting apart; and on the strategy tab),
//! and unchanged while a 7-lap race DP runs on the optimiser pool.
//! `cargo bench --bench app`.

use criterion::{Criterion, criterion_group, criterion_main};
use ecolap::app::window_like_harness;
use ecolap::model::Scenario;
use ecolap::session::Session;
use ecolap::session::live::{DEBOUNCE, LiveState};
use ecolap::session::state::{Results, Settings};
use ecolap::session::worker::JobKind;
use ecolap::sim::Course;
use std::time::{Duration, Instant};

/// The binary's allocator ([`mimalloc`]), so the figures are what the app and
/// the command line see.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn app(c: &mut Criterion) {
    let base = Scenario::default_embedded();
    let mut settings = Settings::default();
    let course = Course::new(&base);
    c.bench_function("resimulate_lap_and_braking", |b| {
        b.iter(|| {
            settings.mass_kg += 0.001;
            Results::compute(&settings, &base, Some(course.clone()))
        })
    });
    // An edit of the mass until its optimum (DP, re-simulated) is on screen: the
    // session as the app drives it, without the frames. The edit comes after a
    // pause (the last optimum landed), so it starts at once, with no debounce.
    let mut session = Session::new(Settings::default());
    session.wait_for_optimum(Duration::from_secs(60));
    let mut g = c.benchmark_group("live");
    g.sample_size(20);
    g.bench_function("edit_to_optimum_on_screen", |b| {
        b.iter(|| {
            let m = session.settings.mass_kg;
            session.settings.mass_kg = if m > 165.0 { 164.5 } else { 169.5 };
            session.settings_edited();
            session.tick(Instant::now() + DEBOUNCE);
            assert!(session.wait_for_optimum(Duration::from_secs(60)));
        })
    });
    // The same, until the optimal strategy alone is on screen (its price of
    // drivability and the braking optimum may still be on their way).
    g.bench_function("edit_to_strategy_on_screen", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let m = session.settings.mass_kg;
                session.settings.mass_kg = if m > 165.0 { 164.5 } else { 169.5 };
                session.settings_edited();
                let t0 = Instant::now();
                session.tick(t0 + DEBOUNCE);
                while !matches!(session.live_state(), LiveState::Optimal { .. }) {
                    assert!(t0.elapsed() < Duration::from_secs(60));
                    std::thread::sleep(Duration::from_millis(1));
                    session.tick(Instant::now() + DEBOUNCE);
                }
                total += t0.elapsed();
                // Let the rest land before the next edit (not timed).
                assert!(session.wait_for_optimum(Duration::from_secs(60)));
            }
            total
        })
    });
    g.finish();
    // egui's renderer as the desktop window sets it (not the snapshots' options).
    let (mut h, painter) = window_like_harness(1600, 900, Settings::default());
    let frame = |h: &mut egui_kittest::Harness<'static, ecolap::app::EcolapApp>| {
        h.step();
        painter.paint(&h.ctx, h.output()).expect("paint")
    };
    h.run_steps(3);
    let mut g = c.benchmark_group("ui");
    g.sample_size(10);
    g.bench_function("frame_1600x900", |b| {
        b.iter(|| {
            h.state_mut().session.settings.yaw_deg += 1.0; // a change, so the frame is really redrawn
            frame(&mut h)
        })
    });
    // A frame with nothing in the 3D view changed: the last texture is drawn.
    h.run_steps(2);
    g.bench_function("frame_idle", |b| b.iter(|| frame(&mut h)));
    // The idle frame's two halves: the layout alone (the app's code, egui's
    // layout and tessellation-free output), and painting its output again.
    g.bench_function("layout_idle", |b| b.iter(|| h.step()));
    g.bench_function("paint_idle", |b| {
        b.iter(|| painter.paint(&h.ctx, h.output()).expect("paint"))
    });
    // The idle frame on the strategy tab (three plots and the ledger's bars).
    h.state_mut().session.settings.tab = ecolap::session::state::Tab::Strategy;
    h.run_steps(3);
    g.bench_function("frame_idle_strategy", |b| b.iter(|| frame(&mut h)));
    h.state_mut().session.settings.tab = ecolap::session::state::Tab::Braking;
    h.run_steps(3);
    // The same frame while the optimiser solves a 7-lap race with a stop a lap
    // (restarted whenever it ends), on the optimisers' pool (below the UI's priority).
    {
        let session = &mut h.state_mut().session;
        session.settings.laps = 7;
        session.settings.stops_text = "1200".into();
        session.settings_edited();
        session.set_follow(false);
    }
    h.run_steps(2);
    g.bench_function("frame_while_optimising", |b| {
        b.iter(|| {
            let session = &mut h.state_mut().session;
            if session.job.as_ref().is_none_or(|j| j.finished) {
                session.start_job(JobKind::StrategyDp);
            }
            frame(&mut h)
        })
    });
    g.finish();
}

criterion_group!(benches, app);
criterion_main!(benches);
