//! Synthetic depth camera: ray-casts an analytic sphere through an 87° × 58° pinhole grid.

use aviary_interfaces::math::{Point3, Pose, Quat, Vec3};
use aviary_sensing::{perceive, CloudInput, Perception, SensingParams, SensingState};

pub const HFOV_DEG: f64 = 87.0;
pub const VFOV_DEG: f64 = 58.0;

pub struct Sphere {
    pub centre: Vec3,
    pub radius: f64,
}

impl Sphere {
    pub fn distance(&self, p: &Vec3) -> f64 {
        (p - self.centre).norm() - self.radius
    }

    pub fn nearest(&self, p: &Vec3) -> Vec3 {
        self.centre + (p - self.centre).normalize() * self.radius
    }
}

/// Sensor pose at `position` looking along body x with yaw `yaw` and pitch `pitch`
/// (positive nose down, rad).
pub fn pose(position: Vec3, yaw: f64, pitch: f64) -> Pose {
    let q =
        Quat::from_axis_angle(&Vec3::z_axis(), yaw) * Quat::from_axis_angle(&Vec3::y_axis(), pitch);
    Pose::from_parts(position.into(), q)
}

/// Cloud (sensor frame) of the spheres seen from `pose`, `w × h` rays, range 8 m.
pub fn cloud(pose: &Pose, spheres: &[&Sphere], w: usize, h: usize) -> Vec<[f32; 3]> {
    let inv = pose.inverse();
    let (th, tv) = (
        (HFOV_DEG / 2.0).to_radians().tan(),
        (VFOV_DEG / 2.0).to_radians().tan(),
    );
    let mut out = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let u = -th + 2.0 * th * (i as f64 + 0.5) / w as f64;
            let v = -tv + 2.0 * tv * (j as f64 + 0.5) / h as f64;
            let dir = Vec3::new(1.0, u, v).normalize();
            let mut best = f64::INFINITY;
            for s in spheres {
                let c = (inv * Point3::from(s.centre)).coords;
                let b = dir.dot(&c);
                let disc = b * b - (c.norm_squared() - s.radius * s.radius);
                if disc >= 0.0 {
                    let t = b - disc.sqrt();
                    if t > 0.0 && t < best && t <= 8.0 {
                        best = t;
                    }
                }
            }
            if best.is_finite() {
                let p = dir * best;
                out.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
    }
    out
}

/// Perceives the spheres from a vehicle at `position` (sensor at the vehicle, yaw 0).
pub fn look(
    state: &mut SensingState,
    params: &SensingParams,
    spheres: &[&Sphere],
    position: Vec3,
    velocity: Vec3,
    goal: Vec3,
    stamp: f64,
) -> Perception {
    let sensor_pose = pose(position, 0.0, 0.0);
    let points = cloud(&sensor_pose, spheres, 160, 100);
    perceive(
        state,
        params,
        &CloudInput {
            points: &points,
            sensor_pose,
            vehicle_position: position,
            vehicle_velocity: velocity,
            goal,
            stamp,
        },
    )
}
