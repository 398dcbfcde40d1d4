//! ecolap: energy-efficient driving strategy for the Shell Eco-Marathon.
//!
//! Data flow: a [`model::Scenario`] (vehicle + powertrain + resistance + track +
//! braking-torque function + limits) → [`sim`] (trace + summary) → [`opt`] (calls sim
//! thousands of times, in parallel, seeded) → results (JSON/CSV) → the renderer, the
//! app and headless output.
//!
//! Modules:
//! - [`units`]: the only place km/h, rpm and kWh appear;
//! - [`model`]: vehicle, powertrain maps, resistance, tracks, scenario (no GPU/UI);
//! - [`sim`]: the braking and lap integrators (no GPU/UI);
//! - [`opt`]: the GA engine, the braking and strategy problems, exact optima (no GPU/UI);
//! - `render` (feature `render`): the wgpu 3D view, offscreen and on screen;
//! - `headless` (feature `render`): frames rendered offscreen to PNG.

#[cfg(feature = "gui")]
pub mod app;
pub mod fit;
#[cfg(feature = "render")]
pub mod headless;
pub mod io;
pub mod model;
pub mod opt;
pub mod palette;
#[cfg(feature = "render")]
pub mod render;
pub mod sim;
pub mod units;
