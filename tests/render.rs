//! The renderer on the software adapter (Mesa lavapipe in CI): reference images
//! with a tolerance, and checks that do not depend on them.
#![cfg(feature = "render")]

use std::path::PathBuf;
use std::process::Command;

use ecolap::headless::{FrameSetup, Headless, scene};
use ecolap::model::Scenario;
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::render::camera::project;
use ecolap::render::{CameraMode, LapColoring, Scene};
use ecolap::sim::{Action, BrakeMode, Course};
use glam::Vec3;
use image::RgbaImage;

const W: u32 = 480;
const H: u32 = 270;

fn headless(coloring: LapColoring) -> Headless {
    let s = Scenario::default_embedded();
    let z = best_pulse_and_glide(&s, &Course::new(&s), BrakeMode::Regenerative).into_actions();
    let setup = FrameSetup {
        width: W,
        height: H,
        exaggeration: 20.0,
        coloring,
        msaa: false,
        lap: 0,
    };
    Headless::new(&s, &z, BrakeMode::Regenerative, &setup)
        .expect("a graphics adapter (install mesa-vulkan-drivers for the software one)")
}

fn px(img: &RgbaImage, p: (f32, f32)) -> [u8; 4] {
    img.get_pixel(
        (p.0.round() as u32).min(img.width() - 1),
        (p.1.round() as u32).min(img.height() - 1),
    )
    .0
}

/// The car's magenta: strong red and blue, little green (terrain, ribbons and sky
/// all have green well above red/3, or blue far below red).
fn is_car_color(c: [u8; 4]) -> bool {
    let [r, g, b, _] = c.map(i32::from);
    r > 140 && b > 70 && g * 2 < r && b > g + 30
}

/// Whether a car-coloured pixel lies within 3 px of `p` (small frames draw the car
/// a few pixels wide, partly covered by its dark canopy).
fn car_near(img: &RgbaImage, p: (f32, f32)) -> bool {
    (-3..=3).any(|dy| {
        (-3..=3).any(|dx| {
            is_car_color(px(
                img,
                ((p.0 + dx as f32).max(0.0), (p.1 + dy as f32).max(0.0)),
            ))
        })
    })
}

/// A point on the car's upper rear body (the canopy sits over the centre).
fn car_body_px(h: &Headless, sc: &Scene) -> (f32, f32) {
    let (pos, heading) = h.renderer.world.car_pose(sc.car_s_m);
    let fwd = Vec3::new(heading.cos(), heading.sin(), 0.0);
    let p = pos - fwd * (0.45 * sc.car_scale) + Vec3::Z * (0.4 * sc.car_scale);
    project(h.renderer.view_proj(sc).0, p, W, H).expect("car in front of the camera")
}

#[test]
fn the_car_shows_its_colour_where_it_projects_and_moves_with_the_distance() {
    let mut h = headless(LapColoring::Mode);
    for mode in [CameraMode::Orbit, CameraMode::Top, CameraMode::Chase] {
        let a = scene(mode, 150.0, 20.0);
        let img = h.frame(&a).unwrap();
        let at = car_body_px(&h, &a);
        assert!(
            car_near(&img, at),
            "{mode:?}: no car colour near {at:?} (pixel {:?})",
            px(&img, at)
        );
        if mode == CameraMode::Chase {
            continue; // the chase camera moves with the car
        }
        let b = Scene {
            car_s_m: 1200.0,
            ..a
        };
        let img_b = h.frame(&b).unwrap();
        let at_b = car_body_px(&h, &b);
        assert!(
            (at.0 - at_b.0).hypot(at.1 - at_b.1) > 30.0,
            "{mode:?}: the car did not move on screen"
        );
        assert!(
            car_near(&img_b, at_b),
            "{mode:?}: car missing at its new place"
        );
        assert!(
            !car_near(&img_b, at),
            "{mode:?}: car still drawn at its old place"
        );
    }
}

#[test]
fn the_car_keeps_a_marker_of_minimum_size_in_the_map_views() {
    let mut h = headless(LapColoring::Mode);
    for mode in [CameraMode::Orbit, CameraMode::Top] {
        let mut sc = scene(mode, 700.0, 20.0);
        // A car far too small to see: a tenth of a pixel at this zoom.
        sc.car_scale = 1.0;
        sc.camera.distance_m = 4000.0;
        let img = h.frame(&sc).unwrap();
        let (pos, _) = h.renderer.world.car_pose(sc.car_s_m);
        let c =
            project(h.renderer.view_proj(&sc).0, pos + Vec3::Z * 0.35, W, H).expect("car in view");
        // The marker's car-coloured ring, about 6 px out (7 px per 300 px of height).
        let r = 7.0f32.max(7.0 * H as f32 / 300.0) - 0.9;
        let on_ring = (0..24)
            .filter(|i| {
                let a = std::f32::consts::TAU * *i as f32 / 24.0;
                is_car_color(px(&img, (c.0 + r * a.cos(), c.1 + r * a.sin())))
            })
            .count();
        assert!(
            on_ring >= 16,
            "{mode:?}: {on_ring} of 24 ring samples are the car's colour"
        );
    }
    // The chase view shows the car itself, without a ring.
    let sc = scene(CameraMode::Chase, 700.0, 20.0);
    let img = h.frame(&sc).unwrap();
    assert!(car_near(&img, car_body_px(&h, &sc)));
}

#[test]
fn the_top_camera_shows_the_whole_lap() {
    let mut h = headless(LapColoring::Mode);
    let sc = scene(CameraMode::Top, 0.0, 20.0);
    let img = h.frame(&sc).unwrap();
    let vp = h.renderer.view_proj(&sc).0;
    let points = h.renderer.world.lap_points();
    let mut visible = 0;
    for (k, p) in points.iter().enumerate().step_by(25) {
        let q = project(vp, *p, W, H).expect("in front of the top camera");
        assert!(
            q.0 >= 0.0 && q.0 < W as f32 && q.1 >= 0.0 && q.1 < H as f32,
            "lap sample {k} at {q:?} is outside the frame"
        );
        // The ribbon is on top: its pixel is a strategy colour, not terrain.
        let c = px(&img, q);
        let is_mode =
            (c[1] > 150 && c[0] < 120) || (c[2] > 180 && c[0] < 140) || (c[0] > 180 && c[1] < 90);
        visible += is_mode as usize;
    }
    let total = points.len().div_ceil(25);
    assert!(
        visible * 10 >= total * 8,
        "only {visible} of {total} lap samples show the ribbon (covered by terrain?)"
    );
}

#[test]
fn exaggeration_changes_the_terrain() {
    let mut h = headless(LapColoring::Mode);
    let flat = h.frame(&scene(CameraMode::Orbit, 150.0, 1.0)).unwrap();
    let tall = h.frame(&scene(CameraMode::Orbit, 150.0, 40.0)).unwrap();
    let changed = flat
        .pixels()
        .zip(tall.pixels())
        .filter(|(a, b)| (0..3).any(|i| (a.0[i] as i32 - b.0[i] as i32).abs() > 6))
        .count();
    let share = changed as f64 / (W * H) as f64;
    // Assen's relief is gentle: the shading and the lifted roads change a few percent
    // of the frame; the geometry itself scales with the exaggeration.
    assert!(
        share > 0.02,
        "only {:.1} % of pixels changed",
        100.0 * share
    );
    let z_range = |h: &Headless| {
        let zs = h
            .renderer
            .world
            .terrain
            .vertices
            .iter()
            .map(|v| v.position[2]);
        zs.clone().fold(f32::MIN, f32::max) - zs.fold(f32::MAX, f32::min)
    };
    let tall_range = z_range(&h);
    h.frame(&scene(CameraMode::Orbit, 150.0, 1.0)).unwrap();
    let flat_range = z_range(&h);
    assert!(
        (tall_range / flat_range - 40.0).abs() < 0.01,
        "terrain relief {flat_range} m at 1×, {tall_range} m at 40×"
    );
}

fn snapshot_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

/// Compares with tests/snapshots/NAME.png: at most 1 % of pixels may differ by more
/// than 24 levels in a channel. `UPDATE_SNAPSHOTS=1` writes the reference; on a
/// mismatch NAME.new.png and NAME.diff.png are written beside it (git ignores them).
fn check_snapshot(name: &str, img: &RgbaImage) {
    let path = snapshot_dir().join(format!("{name}.png"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() || !path.exists() {
        if std::env::var_os("UPDATE_SNAPSHOTS").is_none() {
            panic!(
                "missing reference {}: run with UPDATE_SNAPSHOTS=1 to create it",
                path.display()
            );
        }
        img.save(&path).unwrap();
        return;
    }
    let reference = image::open(&path).unwrap().to_rgba8();
    assert_eq!(
        reference.dimensions(),
        img.dimensions(),
        "{name}: size changed"
    );
    let mut diff = RgbaImage::new(img.width(), img.height());
    let mut bad = 0usize;
    for (x, y, p) in img.enumerate_pixels() {
        let r = reference.get_pixel(x, y);
        let d = (0..3)
            .map(|i| (p.0[i] as i32 - r.0[i] as i32).abs())
            .max()
            .unwrap_or(0);
        if d > 24 {
            bad += 1;
        }
        let v = (d * 4).min(255) as u8;
        diff.put_pixel(x, y, image::Rgba([v, v, v, 255]));
    }
    let share = bad as f64 / (img.width() * img.height()) as f64;
    if share > 0.01 {
        img.save(snapshot_dir().join(format!("{name}.new.png")))
            .unwrap();
        diff.save(snapshot_dir().join(format!("{name}.diff.png")))
            .unwrap();
        panic!(
            "{name}: {:.2} % of pixels differ from the reference (limit 1 %); see {name}.new.png and {name}.diff.png",
            100.0 * share
        );
    }
}

#[test]
fn frames_match_the_reference_images() {
    let mut h = headless(LapColoring::Mode);
    check_snapshot(
        "orbit",
        &h.frame(&scene(CameraMode::Orbit, 150.0, 20.0)).unwrap(),
    );
    check_snapshot(
        "top",
        &h.frame(&scene(CameraMode::Top, 600.0, 20.0)).unwrap(),
    );
    check_snapshot(
        "chase",
        &h.frame(&scene(CameraMode::Chase, 2280.0, 20.0)).unwrap(),
    );
    let mut hs = headless(LapColoring::Speed);
    check_snapshot(
        "top_speed",
        &hs.frame(&scene(CameraMode::Top, 600.0, 20.0)).unwrap(),
    );
}

#[test]
fn render_cli_writes_pngs_and_sequences() {
    let dir = std::env::temp_dir().join(format!("ecolap-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("one.png");
    let st = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "render",
            "--out",
            out.to_str().unwrap(),
            "--width",
            "320",
            "--height",
            "200",
            "--camera",
            "top",
            "--no-msaa",
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(
        image::open(&out).unwrap().to_rgba8().dimensions(),
        (320, 200)
    );
    let seq = dir.join("seq");
    let st = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "render",
            "--out-dir",
            seq.to_str().unwrap(),
            "--frames",
            "3",
            "--width",
            "160",
            "--height",
            "90",
            "--camera",
            "chase",
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for k in 0..3 {
        assert!(seq.join(format!("frame_{k:04}.png")).exists());
    }
    let a = image::open(seq.join("frame_0000.png")).unwrap().to_rgba8();
    let b = image::open(seq.join("frame_0001.png")).unwrap().to_rgba8();
    assert_ne!(a.as_raw(), b.as_raw(), "frames along the lap differ");
}

#[test]
fn no_adapter_gives_a_clear_message() {
    // A backend this platform does not have: no adapter at all.
    let st = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .env("WGPU_BACKEND", "dx12")
        .args(["render", "--out", "/nonexistent-dir/never.png"])
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("no graphics adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_render_arguments_are_refused() {
    let st = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args(["render", "--out", "/tmp/x.png", "--width", "4"])
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("16…8192"));
}

#[test]
fn a_race_frame_shows_the_lap_it_is_asked_for() {
    let mut s = Scenario::default_embedded();
    s.race.laps = 2;
    let z = best_pulse_and_glide(&s, &Course::new(&s), BrakeMode::Regenerative).into_actions();
    let lap = |k: usize| {
        let setup = FrameSetup {
            width: W,
            height: H,
            exaggeration: 20.0,
            coloring: LapColoring::Mode,
            msaa: false,
            lap: k,
        };
        Headless::new(&s, &z, BrakeMode::Regenerative, &setup).expect("a graphics adapter")
    };
    let (mut first, mut last) = (lap(0), lap(1));
    // The car at a race distance in the second lap stands where that lap distance is.
    let (p, _) = first.renderer.world.car_pose(150.0);
    let (q, _) = first.renderer.world.car_pose(2312.0 + 150.0);
    assert!((p - q).length() < 1e-3, "{p} vs {q}");
    // The first lap crosses its line flying and never brakes; the last one brakes
    // for the finish: red ribbon only in the last lap's frame.
    let mut sc = scene(CameraMode::Top, 0.0, 20.0);
    sc.car_scale = 0.0;
    sc.legend = false;
    let red = |img: &RgbaImage| {
        img.pixels()
            .filter(|p| p.0[0] > 170 && p.0[1] < 70 && p.0[2] < 70)
            .count()
    };
    let (a, b) = (first.frame(&sc).unwrap(), last.frame(&sc).unwrap());
    assert!(
        z[..232].iter().all(|&v| v != Action::Brake) && z[232..].contains(&Action::Brake),
        "the strategy brakes only in the last lap"
    );
    assert_eq!(red(&a), 0, "no braking shown in lap 1");
    assert!(red(&b) > 5, "braking shown in lap 2: {}", red(&b));
}
