//! ecolap: energy-efficient driving strategy for the Shell Eco-Marathon.
//!
//! Data flow: a [`model::Scenario`] (vehicle + powertrain + resistance + track +
//! braking-torque function + limits) → [`sim`] (trace + summary) → [`opt`] (calls sim
//! thousands of times, in parallel, seeded) → results (JSON/CSV) → the renderer, the
//! app and headless output.
//!
//! Modules:
//! - [`units`]: the only place km/h, rpm and kWh appear;
//! - [`model`]: vehicle, powertrain maps, resistance, track geometry, limits, race
//!   rules, scenario (no file formats, no GPU/UI);
//! - [`io`]: every file format, the embedded assets and the one atomic write;
//! - [`fit`]: coast-down and loss-map fits;
//! - [`sim`]: the braking and lap integrators, and the one definition of the rules
//!   ([`sim::rules`]) (no GPU/UI);
//! - [`opt`]: the GA engine, the braking and strategy problems, the DP, the solver
//!   seam ([`opt::solver`]) and the shared defaults (no GPU/UI);
//! - [`live`]: race day: following a race from telemetry, re-planning the laps left
//!   (no I/O, no GPU/UI);
//! - [`session`]: the app's state and actions with no UI in it (settings, scenario,
//!   results, the optimiser job on its worker thread), driven by tests directly;
//! - [`palette`]: the drive / coast / brake colours every front end draws with;
//! - `render` (feature `render`): the wgpu 3D view, offscreen and on screen;
//! - `headless` (feature `render`): frames rendered offscreen to PNG;
//! - `app` (feature `gui`): the egui shell over a [`session::Session`], one file
//!   per panel.

#[cfg(feature = "gui")]
pub mod app;
pub mod fit;
#[cfg(feature = "render")]
pub mod headless;
pub mod io;
pub mod live;
pub mod model;
pub mod opt;
pub mod palette;
#[cfg(feature = "render")]
pub mod render;
pub mod session;
pub mod sim;
pub mod units;
