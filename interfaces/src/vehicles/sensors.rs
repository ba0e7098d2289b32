//! The range sensors a vehicle can carry, as data: `[[vehicles.sensors]]` tables, their
//! defaults, bounds and point budgets. The sim builds the sensors from them; the topic
//! layer sizes the cloud topic from [`SensorConfig::max_points`], so both read the
//! same numbers.
//!
//! Every sensor is mounted at the body origin (sensor frame = body frame: x forward,
//! y left, z up) and all sensors of a vehicle are sampled together at one rate; their
//! points form the vehicle's one cloud on `v<i>/cloud`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::scenario::{
    check_section, CameraConfig, FieldError, Key, KindEntry, KindTable, Scenario, ScenarioError,
};

/// `kind` of the pinhole depth camera.
pub const DEPTH_CAMERA: &str = "depth_camera";
/// `kind` of the spherical multi-beam lidar.
pub const LIDAR: &str = "lidar";
/// `kind` of the planar scanner of thesis ch3.
pub const PLANAR_SCANNER: &str = "planar_scanner";
/// `kind` of analytic "abstract sensing" (points of the obstacles within range).
pub const ABSTRACT: &str = "abstract";

/// Every sensor kind with a one-line summary.
pub const SENSOR_KINDS: &[(&str, &str)] = &[
    (DEPTH_CAMERA, "ray-cast pinhole depth camera along body x (the quadrotor default)"),
    (LIDAR, "spherical multi-beam lidar: channels × azimuth samples over 360°"),
    (
        PLANAR_SCANNER,
        "planar range scanner over [θ − α0, θ + α0] in the body x–y plane (thesis ch3)",
    ),
    (
        ABSTRACT,
        "abstract sensing: obstacle surface points within d_sensing, no rays (thesis ch4, ch8, ch9)",
    ),
];

/// Largest point budget of one sensor (a cloud is one shared-memory slice).
pub const MAX_SENSOR_POINTS: usize = 1 << 20;

/// Spherical multi-beam lidar. Defaults after a 16-channel spinning lidar (Velodyne
/// VLP-16 datasheet: 16 channels over +15°…−15°, 0.1–100 m; range capped at 30 m here,
/// the scale of the thesis scenes), one return per beam and azimuth step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LidarConfig {
    /// Beams in elevation, 1..=128. Default 16.
    pub channels: u32,
    /// Lowest beam elevation [deg], in [−90, 90). Default −15.
    pub elevation_min_deg: f64,
    /// Highest beam elevation [deg], in (elevation_min, 90]. Default 15.
    pub elevation_max_deg: f64,
    /// Azimuth steps over 360°, 1..=8192. Default 360.
    pub horizontal_samples: u32,
    /// Smallest reported range [m], ≥ 0. Default 0.1.
    pub range_min: f64,
    /// Largest reported range [m], in (range_min, 1000]. Default 30.
    pub range_max: f64,
    /// Standard deviation of Gaussian range noise [m], in [0, 1]. Default 0.
    pub noise_std: f64,
    /// Scan rate [Hz]. Default 10.
    pub rate_hz: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            channels: 16,
            elevation_min_deg: -15.0,
            elevation_max_deg: 15.0,
            horizontal_samples: 360,
            range_min: 0.1,
            range_max: 30.0,
            noise_std: 0.0,
            rate_hz: 10.0,
        }
    }
}

/// The planar scanner of thesis ch3: rays in the body x–y plane over `[−α0, α0]`
/// around the heading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarScannerConfig {
    /// `α0` [deg]: half field of view, in (0, 180]. Default 90.
    pub half_fov_deg: f64,
    /// Rays over the field of view, 1..=65536. Default 181.
    pub rays: u32,
    /// Smallest reported range [m], ≥ 0. Default 0.1.
    pub range_min: f64,
    /// Largest reported range [m], in (range_min, 1000]. Default 5.
    pub range_max: f64,
    /// Standard deviation of Gaussian range noise [m], in [0, 1]. Default 0.
    pub noise_std: f64,
    /// Scan rate [Hz]. Default 10.
    pub rate_hz: f64,
}

impl Default for PlanarScannerConfig {
    fn default() -> Self {
        Self {
            half_fov_deg: 90.0,
            rays: 181,
            range_min: 0.1,
            range_max: 5.0,
            noise_std: 0.0,
            rate_hz: 10.0,
        }
    }
}

/// Abstract sensing: the obstacles' surface points (sampled every `spacing`) within
/// `range` of the vehicle, whatever occludes them, nearest first, at most `max_points`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AbstractSensorConfig {
    /// `d_sensing` [m], in (0, 1000]. Default 5.
    pub range: f64,
    /// Surface sample spacing [m], in [0.01, 10]. Default 0.1.
    pub spacing: f64,
    /// Most points per cloud (the nearest are kept), 1..=2^20. Default 20000.
    pub max_points: u32,
    /// Sampling rate [Hz]. Default 10.
    pub rate_hz: f64,
}

impl Default for AbstractSensorConfig {
    fn default() -> Self {
        Self {
            range: 5.0,
            spacing: 0.1,
            max_points: 20_000,
            rate_hz: 10.0,
        }
    }
}

/// One sensor of a vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorConfig {
    DepthCamera(CameraConfig),
    Lidar(LidarConfig),
    PlanarScanner(PlanarScannerConfig),
    Abstract(AbstractSensorConfig),
}

fn finite_in(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("{v} is outside [{lo}, {hi}]"),
        ))
    }
}

fn count_in(field: &str, v: u32, lo: u32, hi: u32) -> Result<(), FieldError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("{v} is outside {lo}..={hi}"),
        ))
    }
}

fn ranges(min: f64, max: f64) -> Result<(), FieldError> {
    finite_in("range_min", min, 0.0, 1000.0)?;
    finite_in("range_max", max, 0.0, 1000.0)?;
    if max <= min {
        return Err(FieldError::new(
            "range_max",
            format!("{max} must be above range_min = {min}"),
        ));
    }
    Ok(())
}

fn rate(rate_hz: f64) -> Result<(), FieldError> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 10_000.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            "rate_hz",
            format!("{rate_hz} must be in (0, 10000]"),
        ))
    }
}

impl LidarConfig {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        count_in("channels", self.channels, 1, 128)?;
        count_in("horizontal_samples", self.horizontal_samples, 1, 8192)?;
        finite_in("elevation_min_deg", self.elevation_min_deg, -90.0, 90.0)?;
        finite_in("elevation_max_deg", self.elevation_max_deg, -90.0, 90.0)?;
        if self.elevation_max_deg < self.elevation_min_deg {
            return Err(FieldError::new(
                "elevation_max_deg",
                "must not be below elevation_min_deg",
            ));
        }
        ranges(self.range_min, self.range_max)?;
        finite_in("noise_std", self.noise_std, 0.0, 1.0)?;
        rate(self.rate_hz)
    }
}

impl PlanarScannerConfig {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        if !(self.half_fov_deg.is_finite() && self.half_fov_deg > 0.0 && self.half_fov_deg <= 180.0)
        {
            return Err(FieldError::new(
                "half_fov_deg",
                format!("{} must be in (0, 180]", self.half_fov_deg),
            ));
        }
        count_in("rays", self.rays, 1, 65_536)?;
        ranges(self.range_min, self.range_max)?;
        finite_in("noise_std", self.noise_std, 0.0, 1.0)?;
        rate(self.rate_hz)
    }
}

impl AbstractSensorConfig {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        if !(self.range.is_finite() && self.range > 0.0 && self.range <= 1000.0) {
            return Err(FieldError::new(
                "range",
                format!("{} must be in (0, 1000]", self.range),
            ));
        }
        finite_in("spacing", self.spacing, 0.01, 10.0)?;
        count_in("max_points", self.max_points, 1, MAX_SENSOR_POINTS as u32)?;
        rate(self.rate_hz)
    }
}

impl SensorConfig {
    /// Most points one capture can produce.
    pub fn max_points(&self) -> usize {
        match self {
            SensorConfig::DepthCamera(c) => c.width as usize * c.height as usize,
            SensorConfig::Lidar(l) => l.channels as usize * l.horizontal_samples as usize,
            SensorConfig::PlanarScanner(p) => p.rays as usize,
            SensorConfig::Abstract(a) => a.max_points as usize,
        }
    }

    /// Sampling rate [Hz].
    pub fn rate_hz(&self) -> f64 {
        match self {
            SensorConfig::DepthCamera(c) => c.rate_hz,
            SensorConfig::Lidar(l) => l.rate_hz,
            SensorConfig::PlanarScanner(p) => p.rate_hz,
            SensorConfig::Abstract(a) => a.rate_hz,
        }
    }

    /// The registry `kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            SensorConfig::DepthCamera(_) => DEPTH_CAMERA,
            SensorConfig::Lidar(_) => LIDAR,
            SensorConfig::PlanarScanner(_) => PLANAR_SCANNER,
            SensorConfig::Abstract(_) => ABSTRACT,
        }
    }
}

/// Path of sensor `j` of vehicle `v`.
fn sensor_path(v: usize, j: usize) -> [Key; 4] {
    [
        Key::Name("vehicles"),
        Key::Index(v),
        Key::Name("sensors"),
        Key::Index(j),
    ]
}

fn checked<T: serde::de::DeserializeOwned>(
    sc: &Scenario,
    path: &[Key],
    check: impl FnOnce(&T) -> Result<(), FieldError>,
) -> Result<T, ScenarioError> {
    crate::scenario::check_section(sc, path, check)
}

fn parse_sensor(
    sc: &Scenario,
    v: usize,
    j: usize,
    t: &KindTable,
) -> Result<SensorConfig, ScenarioError> {
    let path = sensor_path(v, j);
    Ok(match t.kind.as_str() {
        DEPTH_CAMERA => SensorConfig::DepthCamera(checked(sc, &path, |_: &CameraConfig| Ok(()))?),
        LIDAR => SensorConfig::Lidar(checked(sc, &path, LidarConfig::check)?),
        PLANAR_SCANNER => {
            SensorConfig::PlanarScanner(checked(sc, &path, PlanarScannerConfig::check)?)
        }
        ABSTRACT => SensorConfig::Abstract(checked(sc, &path, AbstractSensorConfig::check)?),
        other => {
            let known: Vec<&str> = SENSOR_KINDS.iter().map(|(k, _)| *k).collect();
            return Err(sc.section_error(
                &path,
                FieldError::new(
                    "kind",
                    format!("unknown sensor `{other}`; known: {}", known.join(", ")),
                ),
            ));
        }
    })
}

impl Scenario {
    /// The sensors of vehicle `v`, parsed and checked (the depth camera `camera` when
    /// `sensors` is absent); every sensor of a vehicle must share one `rate_hz`.
    /// Errors name the field and its line.
    pub fn sensors(&self, v: usize) -> Result<Vec<SensorConfig>, ScenarioError> {
        let Some(cfg) = self.vehicles.get(v) else {
            return Ok(Vec::new());
        };
        if self.is_swarm() {
            // A swarm agent senses through its proximity sensor (`swarm/state`).
            return Ok(Vec::new());
        }
        if cfg.sensors.is_empty() {
            return Ok(vec![SensorConfig::DepthCamera(cfg.camera.clone())]);
        }
        let mut out = Vec::with_capacity(cfg.sensors.len());
        for (j, t) in cfg.sensors.iter().enumerate() {
            let s = parse_sensor(self, v, j, t)?;
            if let Some(first) = out.first().map(SensorConfig::rate_hz) {
                if s.rate_hz() != first {
                    return Err(self.section_error(
                        &sensor_path(v, j),
                        FieldError::new(
                            "rate_hz",
                            format!(
                                "{} Hz differs from the first sensor's {first} Hz: a vehicle's \
                                 sensors are sampled together into one cloud",
                                s.rate_hz()
                            ),
                        ),
                    ));
                }
            }
            out.push(s);
        }
        let total: usize = out.iter().map(SensorConfig::max_points).sum();
        if total > MAX_SENSOR_POINTS {
            return Err(self.section_error(
                &[Key::Name("vehicles"), Key::Index(v), Key::Name("sensors")],
                FieldError::new(
                    "",
                    format!("{total} points per cloud exceed the budget of {MAX_SENSOR_POINTS}"),
                ),
            ));
        }
        Ok(out)
    }

    /// Cloud rate of vehicle `v` [Hz] (its sensors' common rate; the camera's when the
    /// sensors do not parse, which `aviary check` refuses before anything runs).
    pub fn cloud_rate_hz(&self, v: usize) -> f64 {
        if self.is_swarm() {
            // No cloud: its schedule is the state's, so it adds no clock frames.
            return self.rates.state_hz;
        }
        match self.sensors(v) {
            Ok(s) if !s.is_empty() => s[0].rate_hz(),
            _ => self.vehicles.get(v).map_or(30.0, |c| c.camera.rate_hz),
        }
    }

    /// Most points of one cloud of vehicle `v` (the sum over its sensors).
    pub fn cloud_points(&self, v: usize) -> usize {
        match self.sensors(v) {
            Ok(s) => s.iter().map(SensorConfig::max_points).sum::<usize>().max(1),
            Err(_) => self
                .vehicles
                .get(v)
                .map_or(1, |c| c.camera.width as usize * c.camera.height as usize),
        }
    }
}

fn no_check(_: &CameraConfig) -> Result<(), FieldError> {
    Ok(())
}

/// The sensor registry as `kind` entries (their checks and table schemas), for
/// `aviary check --list` and the published scenario schema; [`Scenario::sensors`]
/// parses with the same configs.
pub const SENSORS: &[KindEntry] = &[
    KindEntry {
        kind: DEPTH_CAMERA,
        summary: SENSOR_KINDS[0].1,
        check: |s, p| check_section::<CameraConfig>(s, p, no_check).map(|_| ()),
        schema: Scenario::section_schema::<CameraConfig>,
    },
    KindEntry {
        kind: LIDAR,
        summary: SENSOR_KINDS[1].1,
        check: |s, p| check_section::<LidarConfig>(s, p, LidarConfig::check).map(|_| ()),
        schema: Scenario::section_schema::<LidarConfig>,
    },
    KindEntry {
        kind: PLANAR_SCANNER,
        summary: SENSOR_KINDS[2].1,
        check: |s, p| {
            check_section::<PlanarScannerConfig>(s, p, PlanarScannerConfig::check).map(|_| ())
        },
        schema: Scenario::section_schema::<PlanarScannerConfig>,
    },
    KindEntry {
        kind: ABSTRACT,
        summary: SENSOR_KINDS[3].1,
        check: |s, p| {
            check_section::<AbstractSensorConfig>(s, p, AbstractSensorConfig::check).map(|_| ())
        },
        schema: Scenario::section_schema::<AbstractSensorConfig>,
    },
];
