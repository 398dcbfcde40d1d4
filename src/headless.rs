//! Headless frames: the default 3D view of a scenario and a strategy, rendered
//! offscreen to images (PNG), for the CLI, CI tests and users' own CI.

use crate::model::{Action, Scenario};
use crate::render::offscreen::{FORMAT, Target};
use crate::render::{
    Camera, CameraMode, Gpu, LapColoring, RenderError, Renderer, Scene, World, WorldInput,
};
use crate::sim::{BrakeMode, Course, TracePoint, lap_trace, simulate_lap};

/// Everything a frame depends on besides the camera.
pub struct FrameSetup {
    pub width: u32,
    pub height: u32,
    pub exaggeration: f32,
    pub coloring: LapColoring,
    /// MSAA where the adapter supports it.
    pub msaa: bool,
    /// Which lap of a race (0-based) colours the ribbon.
    pub lap: usize,
}

/// A headless renderer for one scenario and strategy.
pub struct Headless {
    pub gpu: Gpu,
    pub renderer: Renderer,
    target: Target,
    /// The trace of the whole run (for the car's speed and mode at a distance).
    pub trace: Vec<TracePoint>,
}

impl Headless {
    /// Simulates the strategy and builds the world and the GPU renderer.
    pub fn new(
        scenario: &Scenario,
        z: &[Action],
        brake: BrakeMode,
        setup: &FrameSetup,
    ) -> Result<Self, RenderError> {
        let gpu = Gpu::headless()?;
        let target = Target::new(&gpu.device, (setup.width, setup.height))?;
        let mut trace = Vec::new();
        simulate_lap(scenario, &Course::new(scenario), z, brake, Some(&mut trace));
        let course = crate::render::scene::course_for(&scenario.track);
        let world = World::new(
            &WorldInput {
                course: &course,
                lap: &scenario.track,
                trace: &lap_trace(&trace, setup.lap, scenario.track.length_m()),
                coloring: setup.coloring,
            },
            setup.exaggeration,
        );
        let samples = if setup.msaa {
            gpu.msaa_samples(FORMAT)
        } else {
            1
        };
        let renderer = Renderer::new(
            &gpu.device,
            &gpu.queue,
            FORMAT,
            (setup.width, setup.height),
            samples,
            world,
        );
        Ok(Self {
            gpu,
            renderer,
            target,
            trace,
        })
    }

    /// Renders one frame.
    pub fn frame(&mut self, scene: &Scene) -> Result<image::RgbaImage, RenderError> {
        self.target
            .render(&mut self.renderer, &self.gpu.device, &self.gpu.queue, scene)
    }
}

/// The default scene for a camera at a distance along the lap.
pub fn scene(mode: CameraMode, at_distance_m: f64, exaggeration: f32) -> Scene {
    Scene {
        camera: Camera::new(mode),
        car_s_m: at_distance_m,
        exaggeration,
        legend: true,
        ghost_s_m: None,
        car_scale: match mode {
            CameraMode::Chase => 1.0,
            CameraMode::Orbit => 22.0,
            CameraMode::Top => 18.0,
        },
    }
}
