//! Benchmark: one 1280×720 frame (render + readback + PNG encode) on whatever
//! adapter wgpu picks (lavapipe on the CI machine). `cargo bench --bench render`.

use criterion::{Criterion, criterion_group, criterion_main};
use ecolap::headless::{FrameSetup, Headless, scene};
use ecolap::model::Scenario;
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::render::{CameraMode, LapColoring};
use ecolap::sim::{BrakeMode, Course};

fn frame(c: &mut Criterion) {
    let s = Scenario::default_embedded();
    let z = best_pulse_and_glide(&s, &Course::new(&s), BrakeMode::Regenerative).into_actions();
    let setup = FrameSetup {
        width: 1280,
        height: 720,
        exaggeration: 20.0,
        coloring: LapColoring::Mode,
        msaa: true,
        lap: 0,
    };
    let mut h = Headless::new(&s, &z, BrakeMode::Regenerative, &setup).expect("graphics adapter");
    eprintln!("adapter: {}", h.gpu.describe());
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    for mode in [CameraMode::Orbit, CameraMode::Top, CameraMode::Chase] {
        let sc = scene(mode, 330.0, 20.0);
        g.bench_function(format!("frame_1280x720_{mode:?}_png"), |b| {
            b.iter(|| {
                let img = h.frame(&sc).expect("frame");
                let mut png = std::io::Cursor::new(Vec::new());
                img.write_to(&mut png, image::ImageFormat::Png)
                    .expect("png");
                png.into_inner().len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
