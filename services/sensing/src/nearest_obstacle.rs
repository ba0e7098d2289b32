//! Nearest obstacle point and distance `d` (world frame).

use aviary_interfaces::math::Vec3;

/// The obstacle point nearest to `position` [m] and its distance `d` [m], over `points`
/// (world frame [m]); `None` for no points. Ties keep the first point (deterministic).
pub fn nearest_point<'a>(
    points: impl IntoIterator<Item = &'a Vec3>,
    position: &Vec3,
) -> Option<(Vec3, f64)> {
    let mut best: Option<(Vec3, f64)> = None;
    for p in points {
        let d2 = (p - position).norm_squared();
        if best.is_none_or(|(_, b)| d2 < b) {
            best = Some((*p, d2));
        }
    }
    best.map(|(p, d2)| (p, d2.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_closest() {
        let pts = [
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(0.0, -1.5, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
        ];
        let (p, d) = nearest_point(&pts, &Vec3::zeros()).expect("points");
        assert_eq!(p, pts[1]);
        assert!((d - 1.5).abs() < 1e-15);
        assert!(nearest_point(&[], &Vec3::zeros()).is_none());
    }
}
