//! The world to draw (built once from the tracks and a lap run) and the per-frame
//! scene (camera, car position, vertical exaggeration).

use crate::palette;
use glam::{Vec2, Vec3};

use super::camera::Camera;
use super::mesh::{
    Frame, GHOST_COLOR, HeightField, Mesh, RoadSample, TerrainGrid, car, car_in, ribbon,
    speed_color, start_line, terrain,
};
use crate::model::{Mode, Track};
use crate::sim::TracePoint;

/// How the Eco-Marathon lap's ribbon is coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LapColoring {
    /// Drive green, coast blue, brake red.
    Mode,
    /// Speed from slow (violet) to 30 km/h (yellow).
    Speed,
}

/// Colours of the strategy modes on the ribbon and in the legend.
pub const DRIVE_COLOR: [f32; 3] = palette::unit_rgb(palette::DRIVE_SRGB);
pub const COAST_COLOR: [f32; 3] = palette::unit_rgb(palette::COAST_SRGB);
pub const BRAKE_COLOR: [f32; 3] = palette::unit_rgb(palette::BRAKE_SRGB);
/// The GP course where the lap does not run.
pub const ASPHALT_COLOR: [f32; 3] = [0.42, 0.42, 0.44];
/// Top of the speed colour scale, km/h.
pub const SPEED_SCALE_KMH: f32 = 30.0;

/// Per-frame choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    /// Where the car is along the lap, m.
    pub car_s_m: f64,
    /// Vertical exaggeration of heights (1 = true scale).
    pub exaggeration: f32,
    /// Car drawn this many times real size (it is 2.6 m long: a dot at map scale).
    pub car_scale: f32,
    /// Draw the elevation and colour legend.
    pub legend: bool,
    /// Where the baseline's ghost car is, m (None: no ghost).
    pub ghost_s_m: Option<f64>,
}

/// Static inputs of the world: the tracks and the lap run to colour by.
pub struct WorldInput<'a> {
    pub course: &'a Track,
    pub lap: &'a Track,
    /// The lap's trace (distance, speed, mode), ascending in distance.
    pub trace: &'a [TracePoint],
    pub coloring: LapColoring,
}

/// Geometry for one exaggeration, plus what the cameras and the legend need.
pub struct World {
    pub frame: Frame,
    pub terrain: Mesh,
    /// GP course ribbon, lap ribbon and start line, in one mesh.
    pub roads: Mesh,
    /// Terrain colour range, m.
    pub elevation_range_m: (f32, f32),
    /// Centre and half size of the lap's bounding box (world metres).
    pub lap_centre: Vec3,
    pub lap_half_extent: (f32, f32),
    pub coloring: LapColoring,
    grid: TerrainGrid,
    lap: Track,
    course: Track,
    colors: Vec<(f64, [f32; 3])>,
}

/// Terrain beyond the GP course's bounding box, m (enough to fill the top view).
const TERRAIN_MARGIN_M: f32 = 1800.0;
/// Terrain grid spacing, m.
const TERRAIN_CELL_M: f32 = 12.0;

fn road_samples(tracks: &[&Track], step_m: f64) -> Vec<RoadSample> {
    let mut out = Vec::new();
    for t in tracks {
        let mut next = 0.0;
        for p in &t.points {
            if p.s_m >= next {
                out.push(RoadSample {
                    at: Vec2::new(p.x_m as f32, p.y_m as f32),
                    elevation_m: p.elevation_m as f32,
                    half_width_m: 0.5 * p.width_m as f32,
                });
                next = p.s_m + step_m;
            }
        }
    }
    out
}

impl World {
    /// Builds the world at an exaggeration.
    pub fn new(input: &WorldInput, exaggeration: f32) -> Self {
        let (lo, hi) = bounds(input.course);
        let margin = Vec2::splat(TERRAIN_MARGIN_M);
        let (min, max) = (lo - margin, hi + margin);
        let centre = 0.5 * (lo + hi);
        let field = HeightField::from_track(input.course, 6.0);
        let grid = TerrainGrid::new(
            &field,
            &road_samples(&[input.course, input.lap], 6.0),
            min,
            max,
            TERRAIN_CELL_M,
        );
        let (e_lo, e_hi) = input.course.elevation_range_m();
        let base = e_lo as f32;
        let frame = Frame {
            origin_m: centre,
            base_elevation_m: base,
            exaggeration,
        };
        let colors = lap_colors(input.trace, input.coloring);
        let mut w = Self {
            frame,
            terrain: Mesh::default(),
            roads: Mesh::default(),
            elevation_range_m: (e_lo as f32 - 0.1, e_hi as f32 + 0.1),
            lap_centre: Vec3::ZERO,
            lap_half_extent: (1.0, 1.0),
            coloring: input.coloring,
            grid,
            lap: input.lap.clone(),
            course: input.course.clone(),
            colors,
        };
        w.rebuild(exaggeration);
        w
    }

    /// Recolours the lap from another run (a new strategy or scenario), taking a new
    /// lap track if it changed, and rebuilds the roads; the terrain stays unless
    /// the new lap lies on other ground ([`course_for`]), when the whole world is
    /// built anew for it. Returns whether the terrain was rebuilt.
    pub fn set_lap_trace(
        &mut self,
        lap: &Track,
        trace: &[TracePoint],
        coloring: LapColoring,
    ) -> bool {
        let new_lap = lap.name != self.lap.name || lap.points != self.lap.points;
        if new_lap {
            let course = course_for(lap);
            if course.name != self.course.name || course.points != self.course.points {
                *self = World::new(
                    &WorldInput {
                        course: &course,
                        lap,
                        trace,
                        coloring,
                    },
                    self.frame.exaggeration,
                );
                return true;
            }
        }
        if new_lap {
            self.lap = lap.clone();
            self.frame_lap();
        }
        self.coloring = coloring;
        self.colors = lap_colors(trace, coloring);
        self.rebuild_roads();
        false
    }

    /// The lap's bounding box in world space (for the cameras).
    fn frame_lap(&mut self) {
        let f = self.frame;
        let (lo, hi) = bounds(&self.lap);
        let c = 0.5 * (lo + hi);
        let mid_z = 0.5 * (self.elevation_range_m.0 + self.elevation_range_m.1);
        self.lap_centre = f.world(c.x as f64, c.y as f64, mid_z as f64);
        self.lap_half_extent = (0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y));
    }

    fn rebuild_roads(&mut self) {
        let f = self.frame;
        let lift = 0.35 + 0.03 * f.exaggeration;
        let mut roads = ribbon(&self.course, &f, lift, 1.0, |_| ASPHALT_COLOR);
        let colors = &self.colors;
        roads.append(&ribbon(&self.lap, &f, lift + 0.1, 0.8, |s| {
            color_at(colors, s)
        }));
        roads.append(&start_line(&self.lap, &f, lift + 0.2, 3.0));
        self.roads = roads;
    }

    /// Rebuilds the geometry for another exaggeration.
    pub fn rebuild(&mut self, exaggeration: f32) {
        self.frame.exaggeration = exaggeration.max(0.0);
        let f = self.frame;
        self.terrain = terrain(&self.grid, &f, self.elevation_range_m);
        self.rebuild_roads();
        let (lo, hi) = bounds(&self.lap);
        let c = 0.5 * (lo + hi);
        let mid_z = 0.5 * (self.elevation_range_m.0 + self.elevation_range_m.1);
        self.lap_centre = f.world(c.x as f64, c.y as f64, mid_z as f64);
        self.lap_half_extent = (0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y));
    }

    /// The car's world position (on the road) and heading at distance `s_m`; on a
    /// closed lap, a race distance past the line wraps into the lap.
    pub fn car_pose(&self, s_m: f64) -> (Vec3, f32) {
        let length = self.lap.length_m();
        let s_m = if self.lap.closed && length > 0.0 && s_m > length {
            s_m.rem_euclid(length)
        } else {
            s_m
        };
        let p = self.lap.sample_at(s_m);
        let lift = 0.35 + 0.03 * self.frame.exaggeration + 0.1;
        (
            self.frame.world(p.x_m, p.y_m, p.elevation_m) + Vec3::Z * lift,
            p.heading_rad as f32,
        )
    }

    /// The car mesh for a scene, with the baseline's ghost car if there is one.
    pub fn car_mesh(&self, scene: &Scene) -> Mesh {
        let (pos, heading) = self.car_pose(scene.car_s_m);
        let mut mesh = car(pos, heading, scene.car_scale);
        if let Some(s_m) = scene.ghost_s_m {
            let (pos, heading) = self.car_pose(s_m);
            mesh.append(&car_in(pos, heading, scene.car_scale, GHOST_COLOR));
        }
        mesh
    }

    /// The lap's centreline points in world space (for framing checks).
    pub fn lap_points(&self) -> Vec<Vec3> {
        self.lap
            .points
            .iter()
            .map(|p| self.frame.world(p.x_m, p.y_m, p.elevation_m))
            .collect()
    }
}

/// The roads drawn around a lap: the Assen GP circuit for a lap in its map frame
/// and inside its grounds (the built-in tracks share that frame), else the lap
/// itself, so a team's own circuit gets terrain from its own elevation.
pub fn course_for(lap: &Track) -> Track {
    if let Some(Ok(gp)) = Track::builtin("assen_gp") {
        let same_frame = match (&lap.geo, &gp.geo) {
            (Some(a), Some(b)) => {
                a.crs == b.crs
                    && a.origin_east_m == b.origin_east_m
                    && a.origin_north_m == b.origin_north_m
            }
            _ => false,
        };
        let (lo, hi) = bounds(&gp);
        let (a, b) = bounds(lap);
        let margin = Vec2::splat(200.0);
        if same_frame && a.cmpge(lo - margin).all() && b.cmple(hi + margin).all() {
            return gp;
        }
    }
    lap.clone()
}

fn bounds(track: &Track) -> (Vec2, Vec2) {
    track.points.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| {
            let v = Vec2::new(p.x_m as f32, p.y_m as f32);
            (lo.min(v), hi.max(v))
        },
    )
}

fn lap_colors(trace: &[TracePoint], coloring: LapColoring) -> Vec<(f64, [f32; 3])> {
    trace
        .iter()
        .map(|p| {
            let c = match coloring {
                LapColoring::Mode => match p.mode {
                    Mode::Motor => DRIVE_COLOR,
                    Mode::Coast => COAST_COLOR,
                    Mode::Generator => BRAKE_COLOR,
                },
                LapColoring::Speed => speed_color(p.speed_mps as f32 * 3.6 / SPEED_SCALE_KMH),
            };
            (p.s_m, c)
        })
        .collect()
}

/// The colour of the step that covers distance s (the trace point at its end).
fn color_at(colors: &[(f64, [f32; 3])], s_m: f64) -> [f32; 3] {
    if colors.is_empty() {
        return COAST_COLOR;
    }
    let i = colors
        .partition_point(|(s, _)| *s < s_m)
        .min(colors.len() - 1);
    colors[i].1
}
