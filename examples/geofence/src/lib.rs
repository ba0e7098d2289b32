//! A geofence: an axis-aligned box every vehicle must stay in. Pure logic (no IPC):
//! it turns a stream of positions into leave/re-enter transitions, so a monitor
//! reports each breach once instead of at every state.

/// An axis-aligned box [m], world frame ENU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fence {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// A fence that cannot hold anything.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("geofence axis {axis}: min {min} must be below max {max} (finite values)")]
pub struct FenceError {
    pub axis: usize,
    pub min: f64,
    pub max: f64,
}

impl Fence {
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Result<Self, FenceError> {
        for axis in 0..3 {
            if !(min[axis].is_finite() && max[axis].is_finite() && min[axis] < max[axis]) {
                return Err(FenceError {
                    axis,
                    min: min[axis],
                    max: max[axis],
                });
            }
        }
        Ok(Fence { min, max })
    }

    /// Euclidean distance from `p` to the box (0 inside or on the boundary).
    pub fn distance_outside(&self, p: [f64; 3]) -> f64 {
        (0..3)
            .map(|i| {
                let d = (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }
}

/// A change of a vehicle's inside/outside status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transition {
    /// Left the fence; distance outside at the first state outside [m].
    Left { distance: f64 },
    /// Came back in.
    Reentered,
}

/// Per-vehicle inside/outside status of one fence.
#[derive(Debug, Clone)]
pub struct Monitor {
    pub fence: Fence,
    outside: Vec<bool>,
}

impl Monitor {
    pub fn new(fence: Fence, vehicles: usize) -> Self {
        Monitor {
            fence,
            outside: vec![false; vehicles],
        }
    }

    /// Feeds vehicle `v`'s position; returns the transition it caused, if any.
    /// Unknown vehicles and non-finite positions are ignored (nothing to decide).
    pub fn update(&mut self, v: usize, p: [f64; 3]) -> Option<Transition> {
        if p.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let slot = self.outside.get_mut(v)?;
        let d = self.fence.distance_outside(p);
        match (*slot, d > 0.0) {
            (false, true) => {
                *slot = true;
                Some(Transition::Left { distance: d })
            }
            (true, false) => {
                *slot = false;
                Some(Transition::Reentered)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fence() -> Fence {
        Fence::new([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0]).expect("valid")
    }

    #[test]
    fn distance_is_zero_inside_and_euclidean_outside() {
        let f = fence();
        assert_eq!(f.distance_outside([0.0, 0.0, 1.0]), 0.0);
        assert_eq!(
            f.distance_outside([1.0, 1.0, 2.0]),
            0.0,
            "boundary is inside"
        );
        assert!((f.distance_outside([4.0, 0.0, 1.0]) - 3.0).abs() < 1e-12);
        // Corner region: distance to the corner (1, 1, 2).
        assert!((f.distance_outside([4.0, 5.0, 2.0]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn each_breach_is_reported_once() {
        let mut m = Monitor::new(fence(), 2);
        assert_eq!(m.update(0, [0.0, 0.0, 1.0]), None);
        assert_eq!(
            m.update(0, [1.5, 0.0, 1.0]),
            Some(Transition::Left { distance: 0.5 })
        );
        assert_eq!(m.update(0, [2.0, 0.0, 1.0]), None, "still outside");
        assert_eq!(
            m.update(1, [0.0, 0.0, 1.0]),
            None,
            "vehicles are independent"
        );
        assert_eq!(m.update(0, [0.5, 0.0, 1.0]), Some(Transition::Reentered));
        assert_eq!(m.update(0, [f64::NAN, 0.0, 1.0]), None);
        assert_eq!(m.update(7, [9.0, 9.0, 9.0]), None, "unknown vehicle");
    }

    #[test]
    fn an_empty_fence_is_refused() {
        let e = Fence::new([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]).expect_err("flat");
        assert_eq!(e.axis, 1);
        assert!(Fence::new([0.0; 3], [f64::NAN, 1.0, 1.0]).is_err());
    }
}
