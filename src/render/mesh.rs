//! CPU-side geometry: terrain from the track's elevation samples, the track
//! ribbons, the start line and the car, as vertex-coloured triangle lists.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

use crate::model::Track;

/// A lit, coloured vertex (alpha < 0.5 = unlit).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub color: [f32; 4],
}

/// A triangle list.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl Mesh {
    fn push(&mut self, p: Vec3, n: Vec3, c: [f32; 4]) -> u32 {
        self.vertices.push(Vertex {
            position: p.to_array(),
            normal: n.to_array(),
            color: c,
        });
        (self.vertices.len() - 1) as u32
    }

    fn tri(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// Appends another mesh.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }
}

/// The frame shared by all geometry: world = (east, north, up) in metres, relative
/// to `origin_m`, with heights exaggerated about `base_elevation_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub origin_m: Vec2,
    pub base_elevation_m: f32,
    pub exaggeration: f32,
}

impl Frame {
    /// World position of a map point at an elevation.
    pub fn world(&self, x_m: f64, y_m: f64, elevation_m: f64) -> Vec3 {
        Vec3::new(
            x_m as f32 - self.origin_m.x,
            y_m as f32 - self.origin_m.y,
            (elevation_m as f32 - self.base_elevation_m) * self.exaggeration,
        )
    }
}

/// Elevation samples interpolated over the plane by inverse-distance weighting.
/// There is no survey of the area around the circuit: away from the centreline
/// this is an interpolation of the track's own elevation, not measured terrain.
pub struct HeightField {
    points: Vec<(Vec2, f32)>,
}

impl HeightField {
    /// Samples the centreline every `step_m` metres.
    pub fn from_track(track: &Track, step_m: f64) -> Self {
        let mut points = Vec::new();
        let mut next = 0.0;
        for p in &track.points {
            if p.s_m >= next {
                points.push((Vec2::new(p.x_m as f32, p.y_m as f32), p.elevation_m as f32));
                next = p.s_m + step_m;
            }
        }
        Self { points }
    }

    /// IDW (power 2, 25 m softening) at a map point.
    pub fn elevation_m(&self, at: Vec2) -> f32 {
        let (mut num, mut den) = (0.0f32, 0.0f32);
        for (p, h) in &self.points {
            let w = 1.0 / (p.distance_squared(at) + 625.0);
            num += w * h;
            den += w;
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}

/// Hypsometric colour for a normalised height t ∈ [0, 1].
pub fn height_color(t: f32) -> [f32; 3] {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.10, 0.36, 0.20]),
        (0.3, [0.26, 0.52, 0.20]),
        (0.55, [0.60, 0.66, 0.26]),
        (0.8, [0.74, 0.56, 0.30]),
        (1.0, [0.56, 0.38, 0.24]),
    ];
    ramp(&STOPS, t)
}

/// Speed colour for a normalised speed t ∈ [0, 1] (slow blue → fast yellow).
pub fn speed_color(t: f32) -> [f32; 3] {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.27, 0.0, 0.33]),
        (0.25, [0.23, 0.32, 0.55]),
        (0.5, [0.13, 0.57, 0.55]),
        (0.75, [0.37, 0.79, 0.38]),
        (1.0, [0.99, 0.91, 0.14]),
    ];
    ramp(&STOPS, t)
}

fn ramp(stops: &[(f32, [f32; 3])], t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if t <= b {
            let f = (t - a) / (b - a);
            return std::array::from_fn(|i| ca[i] + (cb[i] - ca[i]) * f);
        }
    }
    stops[stops.len() - 1].1
}

/// Terrain heights on a regular grid, computed once per world (they do not depend
/// on the exaggeration).
pub struct TerrainGrid {
    pub min: Vec2,
    pub cell_m: f32,
    pub nx: usize,
    pub ny: usize,
    pub heights_m: Vec<f32>,
}

/// A road sample the terrain is made to meet: position, elevation, half width.
#[derive(Debug, Clone, Copy)]
pub struct RoadSample {
    pub at: Vec2,
    pub elevation_m: f32,
    pub half_width_m: f32,
}

/// Distance over which the terrain blends from the road's edge into the field, m.
const ROAD_BLEND_M: f32 = 30.0;

impl TerrainGrid {
    /// The field's heights over `[min, max]` at `cell_m`, brought down (or up) to the
    /// road's elevation at the roads and blended back into the field within
    /// 30 m of their edges, so that no hill covers a road.
    pub fn new(
        field: &HeightField,
        roads: &[RoadSample],
        min: Vec2,
        max: Vec2,
        cell_m: f32,
    ) -> Self {
        let nx = ((max.x - min.x) / cell_m).ceil() as usize + 1;
        let ny = ((max.y - min.y) / cell_m).ceil() as usize + 1;
        let heights_m = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let p = min + Vec2::new(i as f32 * cell_m, j as f32 * cell_m);
                let h = field.elevation_m(p);
                // The road whose edge is nearest.
                let nearest = roads
                    .iter()
                    .map(|r| (r.at.distance(p) - r.half_width_m, r.elevation_m))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                match nearest {
                    Some((edge_m, road_m)) if edge_m < ROAD_BLEND_M => {
                        let t = (edge_m / ROAD_BLEND_M).clamp(0.0, 1.0);
                        let t = t * t * (3.0 - 2.0 * t);
                        road_m + (h - road_m) * t
                    }
                    _ => h,
                }
            })
            .collect();
        Self {
            min,
            cell_m,
            nx,
            ny,
            heights_m,
        }
    }

    fn h(&self, i: usize, j: usize) -> f32 {
        self.heights_m[j.min(self.ny - 1) * self.nx + i.min(self.nx - 1)]
    }
}

/// The terrain mesh for a frame, coloured by height between `range_m`.
pub fn terrain(grid: &TerrainGrid, frame: &Frame, range_m: (f32, f32)) -> Mesh {
    let (nx, ny, cell_m) = (grid.nx, grid.ny, grid.cell_m);
    let mut mesh = Mesh::default();
    for j in 0..ny {
        for i in 0..nx {
            let p = grid.min + Vec2::new(i as f32 * cell_m, j as f32 * cell_m);
            let z = grid.h(i, j);
            let world = frame.world(p.x as f64, p.y as f64, z as f64);
            // Normal from the exaggerated central differences.
            let dzdx = (grid.h(i + 1, j) - grid.h(i.saturating_sub(1), j)) * frame.exaggeration
                / (2.0 * cell_m);
            let dzdy = (grid.h(i, j + 1) - grid.h(i, j.saturating_sub(1))) * frame.exaggeration
                / (2.0 * cell_m);
            let n = Vec3::new(-dzdx, -dzdy, 1.0).normalize();
            let t = (z - range_m.0) / (range_m.1 - range_m.0).max(1e-3);
            let c = height_color(t);
            mesh.push(world, n, [c[0], c[1], c[2], 1.0]);
        }
    }
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = (j * nx + i) as u32;
            let b = a + 1;
            let c = a + nx as u32;
            let d = c + 1;
            mesh.tri(a, b, d);
            mesh.tri(a, d, c);
        }
    }
    mesh
}

/// A flat ribbon of the track's real width along its centreline, lifted
/// `lift_m` above the (exaggerated) road, coloured per sample by `color_at`.
pub fn ribbon(
    track: &Track,
    frame: &Frame,
    lift_m: f32,
    width_scale: f32,
    color_at: impl Fn(f64) -> [f32; 3],
) -> Mesh {
    let mut mesh = Mesh::default();
    let up = Vec3::Z;
    for p in &track.points {
        let centre = frame.world(p.x_m, p.y_m, p.elevation_m) + Vec3::new(0.0, 0.0, lift_m);
        let left = Vec3::new(
            -(p.heading_rad.sin() as f32),
            p.heading_rad.cos() as f32,
            0.0,
        );
        let half = 0.5 * p.width_m as f32 * width_scale;
        let c = color_at(p.s_m);
        let col = [c[0], c[1], c[2], 1.0];
        mesh.push(centre + left * half, up, col);
        mesh.push(centre - left * half, up, col);
    }
    let n = track.points.len() as u32;
    for k in 0..n - 1 {
        let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
        mesh.tri(a, b, d);
        mesh.tri(a, d, c);
    }
    mesh
}

/// A checkered start/finish line across the track at s = 0.
pub fn start_line(track: &Track, frame: &Frame, lift_m: f32, depth_m: f32) -> Mesh {
    let p = track.sample_at(0.0);
    let centre = frame.world(p.x_m, p.y_m, p.elevation_m) + Vec3::new(0.0, 0.0, lift_m);
    let fwd = Vec3::new(p.heading_rad.cos() as f32, p.heading_rad.sin() as f32, 0.0);
    let left = Vec3::new(-fwd.y, fwd.x, 0.0);
    let half_w = 0.5 * p.width_m as f32;
    let squares = 8;
    let mut mesh = Mesh::default();
    for row in 0..2 {
        for k in 0..squares {
            let white = (k + row) % 2 == 0;
            let c = if white {
                [0.97, 0.97, 0.97, 0.0]
            } else {
                [0.05, 0.05, 0.05, 0.0]
            };
            let y0 = -half_w + 2.0 * half_w * k as f32 / squares as f32;
            let y1 = -half_w + 2.0 * half_w * (k + 1) as f32 / squares as f32;
            let x0 = depth_m * (row as f32 - 1.0);
            let x1 = x0 + depth_m;
            let q = [
                centre + fwd * x0 + left * y0,
                centre + fwd * x1 + left * y0,
                centre + fwd * x1 + left * y1,
                centre + fwd * x0 + left * y1,
            ];
            let i: Vec<u32> = q.iter().map(|v| mesh.push(*v, Vec3::Z, c)).collect();
            mesh.tri(i[0], i[1], i[2]);
            mesh.tri(i[0], i[2], i[3]);
        }
    }
    mesh
}

/// The car's body colour: a magenta no other part of the scene uses (the
/// renderer's tests look for it on screen).
pub const CAR_COLOR: [f32; 3] = [0.95, 0.12, 0.62];

/// A low-poly streamlined prototype body (lofted ellipses, blunt nose, long tapered
/// tail, bubble canopy, three wheels), `scale`× real size, at `position` facing
/// `heading_rad`. Real size: 2.6 m long, 0.7 m wide, 0.55 m high.
pub fn car(position: Vec3, heading_rad: f32, scale: f32) -> Mesh {
    car_in(position, heading_rad, scale, CAR_COLOR)
}

/// The baseline's ghost car: pale blue, so it is never taken for the car.
pub const GHOST_COLOR: [f32; 3] = [0.55, 0.78, 1.0];

/// The car body in another colour (the baseline's ghost).
pub fn car_in(position: Vec3, heading_rad: f32, scale: f32, color: [f32; 3]) -> Mesh {
    let fwd = Vec3::new(heading_rad.cos(), heading_rad.sin(), 0.0);
    let frame = CarFrame {
        position,
        fwd,
        left: Vec3::new(-fwd.y, fwd.x, 0.0),
        length: 2.6 * scale,
        width: 0.7 * scale,
        height: 0.55 * scale,
        clearance: 0.08 * scale,
        scale,
    };
    let mut mesh = Mesh::default();
    car_body(&mut mesh, &frame, [color[0], color[1], color[2], 1.0]);
    car_canopy(&mut mesh, &frame);
    car_wheels(&mut mesh, &frame);
    mesh
}

/// Where the car stands and how big it is, for the parts of its mesh.
struct CarFrame {
    position: Vec3,
    fwd: Vec3,
    left: Vec3,
    length: f32,
    width: f32,
    height: f32,
    clearance: f32,
    scale: f32,
}

impl CarFrame {
    /// A point `x` forward, `y` left and `z` up of the car's origin, in the world.
    fn to_world(&self, x: f32, y: f32, z: f32) -> Vec3 {
        self.position + self.fwd * x + self.left * y + Vec3::Z * z
    }
}

/// The body: lofted ellipses with a flattened underside, blunt nose, tapered tail.
fn car_body(mesh: &mut Mesh, f: &CarFrame, body: [f32; 4]) {
    let sections = 18;
    let around = 14;
    // Profile: radius along the body, t = 0 at the nose, 1 at the tail.
    let profile = |t: f32| {
        let nose = (t / 0.18).min(1.0).sqrt();
        let tail = ((1.0 - t) / 0.82).clamp(0.0, 1.0).powf(0.7);
        (nose * tail).max(0.04)
    };
    let mut rings = Vec::new();
    for s in 0..=sections {
        let t = s as f32 / sections as f32;
        let r = profile(t);
        let x = f.length * (0.45 - t);
        let mut ring = Vec::new();
        for a in 0..around {
            let ang = std::f32::consts::TAU * a as f32 / around as f32;
            let (sy, sz) = (ang.cos(), ang.sin());
            // Flattened underside.
            let zf = if sz < 0.0 { sz * 0.45 } else { sz };
            let y = 0.5 * f.width * r * sy;
            let z = f.clearance + 0.5 * f.height + 0.5 * f.height * r * zf;
            let n = (f.fwd * 0.0 + f.left * sy + Vec3::Z * sz).normalize();
            ring.push(mesh.push(f.to_world(x, y, z), n, body));
        }
        rings.push(ring);
    }
    for s in 0..sections {
        for a in 0..around {
            let b = (a + 1) % around;
            let (p, q, r, u) = (rings[s][a], rings[s][b], rings[s + 1][a], rings[s + 1][b]);
            mesh.tri(p, r, q);
            mesh.tri(q, r, u);
        }
    }
    // Nose and tail caps.
    let nose_tip = mesh.push(
        f.to_world(f.length * 0.47, 0.0, f.clearance + 0.5 * f.height),
        f.fwd,
        body,
    );
    let tail_tip = mesh.push(
        f.to_world(-f.length * 0.57, 0.0, f.clearance + 0.55 * f.height),
        -f.fwd,
        body,
    );
    for a in 0..around {
        let b = (a + 1) % around;
        mesh.tri(nose_tip, rings[0][a], rings[0][b]);
        mesh.tri(tail_tip, rings[sections][b], rings[sections][a]);
    }
}

/// The canopy: a dark half-ellipsoid over the front third.
fn car_canopy(mesh: &mut Mesh, f: &CarFrame) {
    let glass = [0.08, 0.12, 0.18, 1.0];
    let (cx, cz) = (f.length * 0.12, f.clearance + 0.95 * f.height);
    let (rx, ry, rz) = (0.42 * f.length * 0.5, 0.3 * f.width, 0.35 * f.height);
    let (lat, lon) = (5, 12);
    let mut grid = Vec::new();
    for i in 0..=lat {
        let phi = std::f32::consts::FRAC_PI_2 * i as f32 / lat as f32;
        let mut row = Vec::new();
        for j in 0..=lon {
            let th = std::f32::consts::TAU * j as f32 / lon as f32;
            let d = Vec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin());
            let pos = f.to_world(cx + rx * d.x, ry * d.y, cz - 0.15 * f.height + rz * d.z);
            let n = (f.fwd * d.x + f.left * d.y + Vec3::Z * d.z).normalize();
            row.push(mesh.push(pos, n, glass));
        }
        grid.push(row);
    }
    for i in 0..lat {
        for j in 0..lon {
            let (p, q, r, u) = (
                grid[i][j],
                grid[i][j + 1],
                grid[i + 1][j],
                grid[i + 1][j + 1],
            );
            mesh.tri(p, q, r);
            mesh.tri(q, u, r);
        }
    }
}

/// The wheels: two at the front, one at the rear, as dark discs of ten sides.
fn car_wheels(mesh: &mut Mesh, f: &CarFrame) {
    let tyre = [0.06, 0.06, 0.06, 1.0];
    let wheel_r = 0.24 * f.scale;
    for (wx, wy) in [
        (f.length * 0.28, 0.5 * f.width * 0.95),
        (f.length * 0.28, -0.5 * f.width * 0.95),
        (-f.length * 0.38, 0.0),
    ] {
        let sides = 10;
        for side in [-1.0f32, 1.0] {
            let cy = wy + side * 0.04 * f.scale;
            let n = f.left * side;
            let centre = mesh.push(f.to_world(wx, cy, wheel_r), n, tyre);
            let rim: Vec<u32> = (0..sides)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as f32 / sides as f32;
                    mesh.push(
                        f.to_world(wx + wheel_r * a.cos(), cy, wheel_r + wheel_r * a.sin()),
                        n,
                        tyre,
                    )
                })
                .collect();
            for k in 0..sides {
                mesh.tri(centre, rim[k], rim[(k + 1) % sides]);
            }
        }
    }
}
