//! A ray-cast depth camera: a pinhole model producing a point cloud in the sensor frame.

use aviary_interfaces::math::{Pose, Vec3};
use rand_distr::StandardNormal;

use super::depth_render::View;
use super::ray::PreparedRay;
use super::world::World;

/// Largest accepted `width` / `height` [px].
pub const MAX_RESOLUTION: u32 = 8192;

/// Depth camera parameters. Sensor frame: x forward (optical axis), y left, z up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthCameraParams {
    /// Image width [px], 1..=8192. Default 160.
    pub width: u32,
    /// Image height [px], 1..=8192. Default 120.
    pub height: u32,
    /// Horizontal field of view [rad], in (0, π). Default 87°.
    pub h_fov: f64,
    /// Vertical field of view [rad], in (0, π). Default 58°.
    pub v_fov: f64,
    /// Largest reported range [m] (distance along the ray), > `range_min`. Default 10.
    pub range_max: f64,
    /// Smallest reported range [m], ≥ 0. Default 0.1.
    pub range_min: f64,
    /// Standard deviation of the Gaussian range noise [m], ≥ 0. Default 0 (exact).
    pub noise_std: f64,
}

impl Default for DepthCameraParams {
    fn default() -> Self {
        Self {
            width: 160,
            height: 120,
            h_fov: 87f64.to_radians(),
            v_fov: 58f64.to_radians(),
            range_max: 10.0,
            range_min: 0.1,
            noise_std: 0.0,
        }
    }
}

/// Why [`DepthCameraParams::validate`] refused the parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DepthCameraError {
    /// `width` or `height` is out of range.
    #[error("{field} = {value} [px] is invalid: expected 1..={max}")]
    Resolution {
        /// `width` or `height`.
        field: &'static str,
        /// The value given.
        value: u32,
        /// [`MAX_RESOLUTION`].
        max: u32,
    },
    /// A real-valued parameter is NaN, infinite or out of range.
    #[error("{field} = {value} is invalid: expected {expected}")]
    Invalid {
        /// The offending field, e.g. `h_fov`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
}

impl DepthCameraParams {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), DepthCameraError> {
        for (field, value) in [("width", self.width), ("height", self.height)] {
            if !(1..=MAX_RESOLUTION).contains(&value) {
                return Err(DepthCameraError::Resolution {
                    field,
                    value,
                    max: MAX_RESOLUTION,
                });
            }
        }
        let invalid = |field, value, expected| DepthCameraError::Invalid {
            field,
            value,
            expected,
        };
        let pi = std::f64::consts::PI;
        for (field, value) in [("h_fov", self.h_fov), ("v_fov", self.v_fov)] {
            if !(value > 0.0 && value < pi) {
                return Err(invalid(field, value, "0 < fov < π [rad]"));
            }
        }
        if !(self.range_min.is_finite() && self.range_min >= 0.0) {
            return Err(invalid("range_min", self.range_min, "finite, ≥ 0 [m]"));
        }
        if !(self.range_max.is_finite() && self.range_max > self.range_min) {
            return Err(invalid(
                "range_max",
                self.range_max,
                "finite, > range_min [m]",
            ));
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err(invalid("noise_std", self.noise_std, "finite, ≥ 0 [m]"));
        }
        Ok(())
    }
}

/// A pinhole depth camera with its ray directions precomputed.
///
/// Rays pass through the centres of a regular pixel grid on the image plane x = 1
/// (not at equal angular steps): pixel (i, j), column i from the left and row j from
/// the top, has direction ∝ (1, −(i + ½ − W/2)/f_x, −(j + ½ − H/2)/f_y) with
/// f_x = (W/2)/tan(h_fov/2), f_y = (H/2)/tan(v_fov/2). The image edges lie on the FOV,
/// so the outermost rays are half a pixel inside it.
#[derive(Clone, Debug)]
pub struct DepthCamera {
    params: DepthCameraParams,
    /// Unit ray directions, sensor frame, row-major (row 0 at the top).
    dirs: Vec<Vec3>,
    /// Focal lengths f_x, f_y [px].
    focal: (f64, f64),
}

impl DepthCamera {
    /// Validates `params` and precomputes the ray directions.
    pub fn new(params: DepthCameraParams) -> Result<DepthCamera, DepthCameraError> {
        params.validate()?;
        let (w, h) = (params.width as f64, params.height as f64);
        let fx = 0.5 * w / (0.5 * params.h_fov).tan();
        let fy = 0.5 * h / (0.5 * params.v_fov).tan();
        let mut dirs = Vec::with_capacity(params.width as usize * params.height as usize);
        for j in 0..params.height {
            let z = -(j as f64 + 0.5 - 0.5 * h) / fy;
            for i in 0..params.width {
                let y = -(i as f64 + 0.5 - 0.5 * w) / fx;
                dirs.push(Vec3::new(1.0, y, z).normalize());
            }
        }
        Ok(DepthCamera {
            params,
            dirs,
            focal: (fx, fy),
        })
    }

    /// The parameters the camera was built with.
    pub fn params(&self) -> &DepthCameraParams {
        &self.params
    }

    /// Unit ray directions, sensor frame, row-major (`width × height`, row 0 at the top).
    pub fn ray_dirs(&self) -> &[Vec3] {
        &self.dirs
    }

    /// Casts every ray from `sensor_pose` (sensor → world) and appends the hit points,
    /// in the SENSOR frame [m], to `out`, in row-major pixel order.
    ///
    /// The range (distance along the ray) gets N(0, noise_std²) noise, drawn from `rng`
    /// once per hit in pixel order, so a seeded `rng` makes the frame reproducible.
    /// A point is kept when its noisy range lies in [range_min, range_max]; misses and
    /// rays starting inside a solid (range 0) produce no point.
    ///
    /// The hits are found object-order (each obstacle and mesh triangle is tested only
    /// on the pixels it can cover), with the same exact tests as [`World::cast_ray`]:
    /// the cloud is bit for bit that of [`DepthCamera::capture_rays`].
    pub fn capture(
        &self,
        world: &World,
        sensor_pose: &Pose,
        rng: &mut impl rand::Rng,
        out: &mut Vec<[f32; 3]>,
    ) {
        let p = &self.params;
        let rot = sensor_pose.rotation.to_rotation_matrix();
        let origin = sensor_pose.translation.vector;
        let world_dirs: Vec<Vec3> = self.dirs.iter().map(|d| rot * d).collect();
        let view = View::new(
            origin,
            rot.matrix(),
            (p.width as usize, p.height as usize),
            self.focal,
            (p.h_fov, p.v_fov),
            &world_dirs,
            p.range_max,
        );
        let mut ranges = vec![p.range_max; self.dirs.len()];
        world.render_depth(&view, &mut ranges);
        out.reserve(self.dirs.len());
        for (d, &t) in self.dirs.iter().zip(&ranges) {
            // A hit is strictly nearer than `range_max`.
            if t < p.range_max {
                self.push_point(d, t, rng, out);
            }
        }
    }

    /// [`DepthCamera::capture`] by casting each pixel's ray on its own through the
    /// world's BVH ([`World::cast_ray`]): the reference the object-order capture is
    /// tested and benchmarked against.
    pub fn capture_rays(
        &self,
        world: &World,
        sensor_pose: &Pose,
        rng: &mut impl rand::Rng,
        out: &mut Vec<[f32; 3]>,
    ) {
        let p = &self.params;
        let rot = sensor_pose.rotation.to_rotation_matrix();
        let origin = sensor_pose.translation.vector;
        out.reserve(self.dirs.len());
        // Neighbouring pixels mostly see the same obstacle: test it first.
        let mut hint = None;
        for d in &self.dirs {
            let ray = PreparedRay::new(origin, rot * d);
            let Some((obstacle, t)) = world.cast_prepared(&ray, p.range_max, hint) else {
                continue;
            };
            hint = Some(obstacle);
            self.push_point(d, t, rng, out);
        }
    }

    /// Appends the point of a hit at range `t` [m] along sensor direction `d`, with
    /// its noise, if the noisy range is within limits.
    #[inline]
    fn push_point(&self, d: &Vec3, t: f64, rng: &mut impl rand::Rng, out: &mut Vec<[f32; 3]>) {
        let p = &self.params;
        let range = if p.noise_std > 0.0 {
            t + p.noise_std * rng.sample::<f64, _>(StandardNormal)
        } else {
            t
        };
        if range >= p.range_min && range <= p.range_max {
            let q = d * range;
            out.push([q.x as f32, q.y as f32, q.z as f32]);
        }
    }
}
