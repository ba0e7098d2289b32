//! A reference path kept bounded: decimated by distance, with a hard cap on points.

use foxglove::messages::Point3;

/// A new reference position is kept once it is this far from the last kept one [m].
pub const PATH_MIN_SPACING_M: f64 = 0.1;
/// Most points kept; when full, every other point is dropped and the spacing doubles,
/// so the whole path stays visible at a coarser resolution.
pub const PATH_MAX_POINTS: usize = 2048;

/// The decimated line strip of a vehicle's reference positions.
#[derive(Debug, Clone)]
pub struct PathDecimator {
    points: Vec<Point3>,
    spacing: f64,
}

impl Default for PathDecimator {
    fn default() -> Self {
        Self {
            points: Vec::new(),
            spacing: PATH_MIN_SPACING_M,
        }
    }
}

impl PathDecimator {
    /// Offers a reference position; true when it was kept. A non-finite position is
    /// kept as it is (it shows where the reference went bad).
    pub fn push(&mut self, p: [f64; 3]) -> bool {
        if let Some(last) = self.points.last() {
            let d2 = (p[0] - last.x).powi(2) + (p[1] - last.y).powi(2) + (p[2] - last.z).powi(2);
            // NaN compares false: a non-finite position is kept, not swallowed.
            if d2 < self.spacing * self.spacing {
                return false;
            }
        }
        self.points.push(Point3 {
            x: p[0],
            y: p[1],
            z: p[2],
        });
        if self.points.len() > PATH_MAX_POINTS {
            let last = self.points.len() - 1;
            let mut i = 0;
            self.points.retain(|_| {
                let keep = i % 2 == 0 || i == last;
                i += 1;
                keep
            });
            self.spacing *= 2.0;
        }
        true
    }

    pub fn points(&self) -> &[Point3] {
        &self.points
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Current minimum spacing [m].
    pub fn spacing(&self) -> f64 {
        self.spacing
    }
}
