//! The five-ellipsoid world of the abstract-sensing and range-sensor benchmarks.

use aviary_interfaces::math::{Rot3, Vec3};
use aviary_sim::world::{ObstacleShape, World};

/// Five ellipsoids in the spirit of the thesis's ch4 multi-obstacle scene (start
/// [15, 5, 7], goal [−10, 35, 14]; the thesis does not list the obstacles).
pub fn world() -> World {
    let e = |c: [f64; 3], s: [f64; 3], rpy: [f64; 3]| ObstacleShape::Ellipsoid {
        center: Vec3::from(c),
        semi_axes: Vec3::from(s),
        rotation: Rot3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    };
    World::new(vec![
        e([10.0, 10.0, 8.0], [5.0, 7.0, 2.0], [0.0, 0.0, 0.3]),
        e([0.0, 18.0, 10.0], [3.0, 2.0, 6.0], [0.3, 0.2, 0.1]),
        e([-6.0, 28.0, 12.0], [6.0, 4.0, 3.0], [0.0, 0.9, 0.4]),
        e([8.0, 26.0, 4.0], [2.0, 2.5, 2.0], [0.0, 0.0, 0.0]),
        e([16.0, 20.0, 14.0], [7.0, 3.5, 2.5], [1.0, -0.4, 2.0]),
    ])
    .expect("valid world")
}
