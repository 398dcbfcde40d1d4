//! Geographic reference of a track: which projected coordinate system its local
//! east/north metres are offset from, and the WGS84 latitude/longitude of every
//! sample. The projections are PROJ definitions evaluated by `proj4rs` (a port of
//! PROJ), never hand-written formulas. The built-in Assen tracks are in RD New
//! (EPSG:28992) with the origin of their source (tracks/source/README.md); an
//! imported GPX track is in a transverse Mercator projection centred on itself.

use proj4rs::proj::Proj;
use proj4rs::transform::transform;
use serde::Serialize;

use super::ModelError;

/// EPSG:28992 (Amersfoort / RD New) as a PROJ string, with the seven-parameter
/// shift to WGS84 that EPSG publishes for it (about 1 m: RDNAPTRANS's grid is
/// not used).
pub const RD_NEW_PROJ: &str = "+proj=sterea +lat_0=52.15616055555555 +lon_0=5.38763888888889 \
     +k=0.9999079 +x_0=155000 +y_0=463000 +ellps=bessel \
     +towgs84=565.417,50.3319,465.552,-0.398957,0.343988,-1.8774,4.0725 +units=m +no_defs";

/// WGS84 latitude/longitude.
const WGS84_PROJ: &str = "+proj=longlat +datum=WGS84 +no_defs";

/// How a track's local frame sits on the Earth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Georef {
    /// A short name of the projected system, e.g. `EPSG:28992`.
    pub crs: String,
    /// Its PROJ definition.
    pub proj: String,
    /// Easting and northing of the local origin (x = 0, y = 0) in that system, m.
    pub origin_east_m: f64,
    pub origin_north_m: f64,
    /// WGS84 latitude and longitude of every sample, deg (one per track point).
    pub lat_lon_deg: Vec<(f64, f64)>,
}

/// A projection between WGS84 and a track's local metres.
#[derive(Clone)]
pub struct Projector {
    projected: Proj,
    wgs84: Proj,
    origin_m: (f64, f64),
}

impl std::fmt::Debug for Projector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Projector")
            .field("origin_m", &self.origin_m)
            .finish_non_exhaustive()
    }
}

impl Projector {
    /// Parses a PROJ definition; `origin_m` is the projected position of the local
    /// frame's origin.
    pub fn new(proj: &str, origin_m: (f64, f64)) -> Result<Self, ModelError> {
        let projected = Proj::from_proj_string(proj)
            .map_err(|e| ModelError::parameter("proj", format!("'{proj}': {e}")))?;
        if projected.is_latlong() {
            return Err(ModelError::parameter(
                "proj",
                format!("'{proj}' is geographic; a track needs a projected system in metres"),
            ));
        }
        let wgs84 = Proj::from_proj_string(WGS84_PROJ)
            .map_err(|e| ModelError::parameter("proj", e.to_string()))?;
        Ok(Self {
            projected,
            wgs84,
            origin_m,
        })
    }

    /// RD New with the given origin.
    pub fn rd_new(origin_m: (f64, f64)) -> Result<Self, ModelError> {
        Self::new(RD_NEW_PROJ, origin_m)
    }

    /// A transverse Mercator projection (scale 1) touching the WGS84 ellipsoid at
    /// `lat0_deg`, `lon0_deg`, whose origin is the local origin: for a track a
    /// few kilometres across its scale error is below 1e-6.
    pub fn local_tmerc(lat0_deg: f64, lon0_deg: f64) -> Result<Self, ModelError> {
        Self::new(&tmerc_proj(lat0_deg, lon0_deg), (0.0, 0.0))
    }

    /// Local east/north metres of a WGS84 position.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), ModelError> {
        if !(lat_deg.abs() <= 90.0 && lon_deg.abs() <= 180.0) {
            return Err(ModelError::parameter(
                "latitude/longitude",
                format!("({lat_deg}, {lon_deg}) is not a position on the Earth"),
            ));
        }
        let mut p = (lon_deg.to_radians(), lat_deg.to_radians(), 0.0);
        transform(&self.wgs84, &self.projected, &mut p).map_err(|e| {
            ModelError::parameter(
                "latitude/longitude",
                format!("cannot project ({lat_deg}, {lon_deg}): {e}"),
            )
        })?;
        Ok((p.0 - self.origin_m.0, p.1 - self.origin_m.1))
    }

    /// WGS84 latitude and longitude, deg, of a local position.
    pub fn to_geographic(&self, x_m: f64, y_m: f64) -> Result<(f64, f64), ModelError> {
        let mut p = (x_m + self.origin_m.0, y_m + self.origin_m.1, 0.0);
        transform(&self.projected, &self.wgs84, &mut p).map_err(|e| {
            ModelError::parameter("position", format!("cannot unproject ({x_m}, {y_m}): {e}"))
        })?;
        Ok((p.1.to_degrees(), p.0.to_degrees()))
    }
}

/// The PROJ definition of [`Projector::local_tmerc`].
pub fn tmerc_proj(lat0_deg: f64, lon0_deg: f64) -> String {
    format!(
        "+proj=tmerc +lat_0={lat0_deg:.9} +lon_0={lon0_deg:.9} +k=1 +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs"
    )
}

impl Georef {
    /// The reference of the local positions `xy_m` in the system `crs`/`proj`.
    pub fn new(
        crs: &str,
        proj: &str,
        origin_m: (f64, f64),
        xy_m: impl IntoIterator<Item = (f64, f64)>,
    ) -> Result<Self, ModelError> {
        let p = Projector::new(proj, origin_m)?;
        let lat_lon_deg = xy_m
            .into_iter()
            .map(|(x, y)| p.to_geographic(x, y))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            crs: crs.to_string(),
            proj: proj.to_string(),
            origin_east_m: origin_m.0,
            origin_north_m: origin_m.1,
            lat_lon_deg,
        })
    }

    /// Its projection.
    pub fn projector(&self) -> Result<Projector, ModelError> {
        Projector::new(&self.proj, (self.origin_east_m, self.origin_north_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The source gives its start line as lon/lat 6.5241084, 52.9623164, and its
    /// first sample at (−0.4331, −0.2321) m from RD 231390/553413. RD New's
    /// seven-parameter shift is good to about a metre.
    #[test]
    fn rd_new_puts_the_assen_start_line_where_the_source_says() {
        let p = Projector::rd_new((231_390.0, 553_413.0)).unwrap();
        let (lat, lon) = p.to_geographic(-0.4331, -0.2321).unwrap();
        let m_per_deg_lat = 111_250.0;
        let m_per_deg_lon = m_per_deg_lat * lat.to_radians().cos();
        let off_m =
            ((lat - 52.962_316_4) * m_per_deg_lat).hypot((lon - 6.524_108_4) * m_per_deg_lon);
        assert!(off_m < 1.0, "{lat} {lon}: {off_m:.2} m off");
        // And back to the same local metres (PROJ 4's datum shift and its
        // inverse agree to about a millimetre).
        let (x, y) = p.to_local(lat, lon).unwrap();
        assert!(
            (x + 0.4331).abs() < 2e-3 && (y + 0.2321).abs() < 2e-3,
            "{x} {y}"
        );
    }

    /// A transverse Mercator centred on a point is conformal with scale 1 there:
    /// 1000 m east and north of the centre are 1000 m of geodesic away, and the
    /// degrees match the WGS84 radii of curvature.
    #[test]
    fn local_tmerc_keeps_metres() {
        let p = Projector::local_tmerc(52.96, 6.52).unwrap();
        assert_eq!(p.to_local(52.96, 6.52).unwrap(), (0.0, 0.0));
        let (lat, _) = p.to_geographic(0.0, 1000.0).unwrap();
        // WGS84 meridian radius of curvature at 52.96°.
        let (a, e2) = (6_378_137.0f64, 6.694_379_990_14e-3f64);
        let phi = 52.96f64.to_radians();
        let m = a * (1.0 - e2) / (1.0 - e2 * phi.sin().powi(2)).powf(1.5);
        let expected = 1000.0 / m;
        assert!(((lat - 52.96).to_radians() - expected).abs() < 1e-9);
        let (x, y) = p.to_local(lat, 6.52).unwrap();
        assert!(x.abs() < 1e-6 && (y - 1000.0).abs() < 1e-6, "{x} {y}");
    }

    /// Its debug form names the origin (the projections themselves print nothing
    /// useful).
    #[test]
    fn debug_shows_the_origin() {
        let p = Projector::rd_new((231_390.0, 553_413.0)).unwrap();
        let text = format!("{p:?}");
        assert!(
            text.starts_with("Projector") && text.contains("231390.0"),
            "{text}"
        );
    }

    #[test]
    fn bad_definitions_and_positions_are_refused() {
        assert!(Projector::new("+proj=nonsense", (0.0, 0.0)).is_err());
        assert!(Projector::new(WGS84_PROJ, (0.0, 0.0)).is_err());
        let p = Projector::local_tmerc(52.96, 6.52).unwrap();
        assert!(p.to_local(f64::NAN, 6.0).is_err());
        assert!(p.to_local(95.0, 6.0).is_err());
    }
}
