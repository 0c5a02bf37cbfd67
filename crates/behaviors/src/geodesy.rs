//! Local grid ↔ lat/lon (MOOSGeodesy's non-UTM local-grid formulas).
//!
//! Approximate by design (sim.md §8): the authors' MOOS build converts through UTM, which
//! differs from this flat local grid by about 1–1.5 m inside the mission field (checked
//! against the alog capture). Use it only to fill LAT/LON fields, never for geometry.

/// A geodesy origin (`LatOrigin`, `LongOrigin`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodesy {
    lat0: f64,
    lon0: f64,
    radius: f64,
}

impl Geodesy {
    /// The alpha_learn origin (42.358436, −71.087448).
    pub const MISSION_ORIGIN: (f64, f64) = (42.358436, -71.087448);

    /// Builds the converter for an origin (degrees).
    pub fn new(lat0: f64, lon0: f64) -> Self {
        let a = 6_378_137.0_f64;
        let b = 6_356_752.0_f64;
        let t2 = lat0.to_radians().tan().powi(2);
        let radius = b * (1.0 + t2).sqrt() / ((b * b) / (a * a) + t2).sqrt();
        Self { lat0, lon0, radius }
    }

    /// The mission origin.
    pub fn mission() -> Self {
        Self::new(Self::MISSION_ORIGIN.0, Self::MISSION_ORIGIN.1)
    }

    /// Origin latitude.
    pub fn lat_origin(&self) -> f64 {
        self.lat0
    }

    /// Origin longitude.
    pub fn lon_origin(&self) -> f64 {
        self.lon0
    }

    /// Local (x east, y north) metres → (lat, lon) degrees.
    pub fn to_latlon(&self, x: f64, y: f64) -> (f64, f64) {
        let lat = (y / self.radius).clamp(-1.0, 1.0).asin().to_degrees() + self.lat0;
        let lon =
            (x / (self.radius * self.lat0.to_radians().cos())).clamp(-1.0, 1.0).asin().to_degrees()
                + self.lon0;
        (lat, lon)
    }

    /// (lat, lon) degrees → local (x, y) metres (inverse of [`Geodesy::to_latlon`]).
    pub fn to_local(&self, lat: f64, lon: f64) -> (f64, f64) {
        let y = (lat - self.lat0).to_radians().sin() * self.radius;
        let x = (lon - self.lon0).to_radians().sin() * self.radius * self.lat0.to_radians().cos();
        (x, y)
    }
}
