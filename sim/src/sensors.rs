//! A vehicle's range sensors as a list of plug-ins behind `[[vehicles.sensors]] kind`
//! (`aviary_interfaces::vehicles::sensors`): the depth camera, the spherical lidar, the
//! planar scanner and abstract sensing. Every sensor is mounted at the body origin
//! (sensor frame = body frame, x forward, y left, z up) and all of a vehicle's sensors
//! are sampled together: their points, in the order of the list, form its one cloud.

use std::sync::Arc;

use aviary_interfaces::math::{Point3, Pose, Vec3};
use aviary_interfaces::vehicles::sensors::{
    AbstractSensorConfig, LidarConfig, PlanarScannerConfig, SensorConfig,
};
use rand_pcg::Pcg64;

use crate::scene::camera_params;
use crate::world::{
    AbstractSensor, AbstractSensorError, AbstractSensorParams, DepthCamera, DepthCameraError,
    Lidar, LidarError, LidarParams, PlanarScanner, PlanarScannerError, PlanarScannerParams, World,
};

/// A sensor could not be built from its (checked) configuration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensorError {
    #[error("depth camera: {0}")]
    Camera(#[from] DepthCameraError),
    #[error("lidar: {0}")]
    Lidar(#[from] LidarError),
    #[error("planar scanner: {0}")]
    PlanarScanner(#[from] PlanarScannerError),
    #[error("abstract sensing: {0}")]
    Abstract(#[from] AbstractSensorError),
}

/// One range sensor.
pub trait Sensor: Send {
    /// Its registry kind.
    fn kind(&self) -> &'static str;
    /// Appends what it senses from `pose` (sensor → world) to `out`, in the sensor
    /// frame [m]; noise from `rng`.
    fn capture(&mut self, world: &World, pose: &Pose, rng: &mut Pcg64, out: &mut Vec<[f32; 3]>);
    /// Most points one capture appends.
    fn max_points(&self) -> usize;
    /// Largest range it reports [m].
    fn range_max(&self) -> f64;
    /// Image size for a camera (the cloud header's width × height).
    fn image_size(&self) -> Option<(u32, u32)> {
        None
    }
}

impl Sensor for DepthCamera {
    fn kind(&self) -> &'static str {
        aviary_interfaces::vehicles::sensors::DEPTH_CAMERA
    }
    fn capture(&mut self, world: &World, pose: &Pose, rng: &mut Pcg64, out: &mut Vec<[f32; 3]>) {
        DepthCamera::capture(self, world, pose, rng, out);
    }
    fn max_points(&self) -> usize {
        self.params().width as usize * self.params().height as usize
    }
    fn range_max(&self) -> f64 {
        self.params().range_max
    }
    fn image_size(&self) -> Option<(u32, u32)> {
        Some((self.params().width, self.params().height))
    }
}

impl Sensor for Lidar {
    fn kind(&self) -> &'static str {
        aviary_interfaces::vehicles::sensors::LIDAR
    }
    fn capture(&mut self, world: &World, pose: &Pose, rng: &mut Pcg64, out: &mut Vec<[f32; 3]>) {
        Lidar::capture(self, world, pose, rng, out);
    }
    fn max_points(&self) -> usize {
        Lidar::max_points(self)
    }
    fn range_max(&self) -> f64 {
        self.params().range_max
    }
}

impl Sensor for PlanarScanner {
    fn kind(&self) -> &'static str {
        aviary_interfaces::vehicles::sensors::PLANAR_SCANNER
    }
    fn capture(&mut self, world: &World, pose: &Pose, rng: &mut Pcg64, out: &mut Vec<[f32; 3]>) {
        PlanarScanner::capture(self, world, pose, rng, out);
    }
    fn max_points(&self) -> usize {
        PlanarScanner::max_points(self)
    }
    fn range_max(&self) -> f64 {
        self.params().range_max
    }
}

/// Abstract sensing (thesis ch3/ch4/ch9): the exact nearest point of every obstacle
/// within `range`, then the surface samples within `range`, occlusion ignored; at
/// most `max_points`, the nearest kept (exact nearest points first). The sample grid
/// is shared by every vehicle with the same range and spacing.
pub struct AbstractSensing {
    query: Arc<AbstractSensor>,
    max_points: usize,
    world_points: Vec<Vec3>,
}

impl Sensor for AbstractSensing {
    fn kind(&self) -> &'static str {
        aviary_interfaces::vehicles::sensors::ABSTRACT
    }
    fn capture(&mut self, _world: &World, pose: &Pose, _rng: &mut Pcg64, out: &mut Vec<[f32; 3]>) {
        let p = pose.translation.vector;
        let exact = self.query.query(p, &mut self.world_points);
        if self.world_points.len() > self.max_points {
            let samples = &mut self.world_points[exact.min(self.max_points)..];
            let keep = self.max_points.saturating_sub(exact);
            if keep > 0 && keep < samples.len() {
                samples.select_nth_unstable_by(keep - 1, |a, b| {
                    (a - p).norm_squared().total_cmp(&(b - p).norm_squared())
                });
            }
            self.world_points.truncate(self.max_points);
        }
        let inv = pose.inverse();
        out.extend(self.world_points.iter().map(|q| {
            let s = inv * Point3::from(*q);
            [s.x as f32, s.y as f32, s.z as f32]
        }));
    }
    fn max_points(&self) -> usize {
        self.max_points
    }
    fn range_max(&self) -> f64 {
        self.query.params().range
    }
}

/// Builds sensors, sharing abstract-sensing grids between vehicles.
#[derive(Default)]
pub struct SensorFactory {
    grids: Vec<(AbstractSensorParams, Arc<AbstractSensor>)>,
}

impl SensorFactory {
    /// The sensor of `cfg` in `world`.
    pub fn build(
        &mut self,
        world: &World,
        cfg: &SensorConfig,
    ) -> Result<Box<dyn Sensor>, SensorError> {
        Ok(match cfg {
            SensorConfig::DepthCamera(c) => Box::new(DepthCamera::new(camera_params(c))?),
            SensorConfig::Lidar(l) => Box::new(Lidar::new(lidar_params(l))?),
            SensorConfig::PlanarScanner(p) => Box::new(PlanarScanner::new(scanner_params(p))?),
            SensorConfig::Abstract(a) => Box::new(self.abstract_sensing(world, a)?),
        })
    }

    fn abstract_sensing(
        &mut self,
        world: &World,
        a: &AbstractSensorConfig,
    ) -> Result<AbstractSensing, SensorError> {
        let params = AbstractSensorParams {
            range: a.range,
            spacing: a.spacing,
        };
        let query = match self.grids.iter().find(|(p, _)| *p == params) {
            Some((_, q)) => q.clone(),
            None => {
                let q = Arc::new(AbstractSensor::new(world, params)?);
                self.grids.push((params, q.clone()));
                q
            }
        };
        Ok(AbstractSensing {
            query,
            max_points: a.max_points as usize,
            world_points: Vec::new(),
        })
    }
}

fn lidar_params(l: &LidarConfig) -> LidarParams {
    LidarParams {
        channels: l.channels,
        horizontal_samples: l.horizontal_samples,
        v_fov_min_deg: l.elevation_min_deg,
        v_fov_max_deg: l.elevation_max_deg,
        range_min: l.range_min,
        range_max: l.range_max,
        noise_std: l.noise_std,
    }
}

fn scanner_params(p: &PlanarScannerConfig) -> PlanarScannerParams {
    PlanarScannerParams {
        half_fov_deg: p.half_fov_deg,
        rays: p.rays,
        range_min: p.range_min,
        range_max: p.range_max,
        noise_std: p.noise_std,
    }
}

/// The cloud header's `(width, height, range_max)` of a sensor list: a lone camera's
/// image size; otherwise `(max points, 1)`; the largest range.
pub fn cloud_shape(sensors: &[Box<dyn Sensor>]) -> (u32, u32, f64) {
    let range = sensors.iter().map(|s| s.range_max()).fold(0.0, f64::max);
    match sensors {
        [one] if one.image_size().is_some() => {
            let (w, h) = one.image_size().unwrap_or((0, 0));
            (w, h, range)
        }
        _ => {
            let n: usize = sensors.iter().map(|s| s.max_points()).sum();
            (u32::try_from(n).unwrap_or(u32::MAX), 1, range)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::ObstacleShape;
    use aviary_interfaces::math::Quat;
    use rand::SeedableRng;

    #[test]
    fn abstract_sensing_returns_body_frame_points_within_range_nearest_first() {
        let world = World::new(vec![ObstacleShape::Sphere {
            center: Vec3::new(3.0, 0.0, 0.0),
            radius: 1.0,
        }])
        .expect("world");
        let mut f = SensorFactory::default();
        let cfg = AbstractSensorConfig {
            range: 3.0,
            spacing: 0.1,
            max_points: 50,
            rate_hz: 10.0,
        };
        let mut s = f
            .build(&world, &SensorConfig::Abstract(cfg.clone()))
            .expect("sensor");
        // Yawed 90°: world +x is body −y.
        let pose = Pose::from_parts(
            Point3::origin().into(),
            Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let mut out = Vec::new();
        let mut rng = Pcg64::seed_from_u64(1);
        s.capture(&world, &pose, &mut rng, &mut out);
        assert_eq!(out.len(), 50);
        // The exact nearest point (2, 0, 0) world = (0, −2, 0) body comes first.
        let first = Vec3::new(out[0][0].into(), out[0][1].into(), out[0][2].into());
        assert!((first - Vec3::new(0.0, -2.0, 0.0)).norm() < 1e-6, "{first}");
        for p in &out {
            let r = Vec3::new(p[0].into(), p[1].into(), p[2].into()).norm();
            assert!(r <= 3.0 + 1e-5, "{r}");
        }
        // A second vehicle with the same grid shares it.
        let _ = f
            .build(&world, &SensorConfig::Abstract(cfg))
            .expect("sensor");
        assert_eq!(f.grids.len(), 1);
    }
}
