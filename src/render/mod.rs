//! The 3D view on wgpu alone (no UI toolkit): the Assen elevation map, the GP course
//! and the Eco-Marathon lap as ribbons, the car, three cameras, a legend. One code
//! path for windows, offscreen PNGs and tests: `Renderer::new / resize / render`,
//! only the target differs.

pub mod camera;
pub mod gpu;
pub mod mesh;
pub mod offscreen;
pub mod overlay;
pub mod renderer;
pub mod scene;

pub use camera::{Camera, CameraMode};
pub use gpu::Gpu;
pub use renderer::Renderer;
pub use scene::{LapColoring, Scene, World, WorldInput};

/// Rendering errors.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found ({0}). For software rendering install \
            Mesa's Vulkan driver (Debian/Ubuntu: `apt-get install \
            mesa-vulkan-drivers libvulkan1`); on a real GPU install its Vulkan \
            driver"
    )]
    NoAdapter(String),
    #[error("the graphics device could not be opened: {0}")]
    Device(String),
    #[error("reading the frame back failed: {0}")]
    Readback(String),
    #[error("image size {width}×{height} is outside 16…8192 pixels")]
    Size { width: u32, height: u32 },
}
