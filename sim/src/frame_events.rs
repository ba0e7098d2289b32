//! The vehicle events a frame produces, as pure bookkeeping over all vehicles: the start
//! of a contact with an obstacle (clearance ≤ radius), vehicle–vehicle contacts (centre
//! distance ≤ sum of radii), and the first time a vehicle is within the goal tolerance.
//! The process publishes each event on its vehicle's event topic, in the order given.

use aviary_interfaces::msgs::{event_kind, Event, Header};

use crate::contact_pairs::ContactPairs;
use crate::vehicle::SimVehicle;
use crate::world::World;

/// Source of the events the sim raises itself.
pub const SIM_SOURCE: &str = "sim";

/// An event of the sim: `vehicle` (or `RUN_LEVEL`), lockstep `frame`, sim time
/// `stamp_ns` [ns], `kind` (`event_kind::*`), kind-specific `value`, the `source` it is
/// about and a human-readable `text`.
pub fn sim_event(
    vehicle: u32,
    frame: u64,
    stamp_ns: u64,
    kind: u32,
    value: f64,
    source: &str,
    text: &str,
) -> Event {
    Event::new(
        Header::new(vehicle, frame, stamp_ns, 0),
        kind,
        0,
        value,
        source,
        text,
    )
}

/// An event to publish on the event topic of vehicle `vehicle` (its index).
#[derive(Debug, Clone, Copy)]
pub struct VehicleEvent {
    pub vehicle: usize,
    pub event: Event,
}

/// A vehicle's state stopped being finite: the run cannot go on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("vehicle {vehicle} state became non-finite at frame {frame}")]
pub struct NonFiniteState {
    pub vehicle: u32,
    pub frame: u64,
}

/// What the integration k → k+1 produced at frame k+1.
#[derive(Debug, Clone)]
pub struct FrameEvents {
    /// In publication order: per vehicle i, its obstacle contact, its contacts with
    /// vehicles j > i, its goal.
    pub events: Vec<VehicleEvent>,
    /// Some vehicle reached its goal at this frame.
    pub goal_reached: bool,
    /// The first vehicle (in index order) whose state is no longer finite; the
    /// vehicles after it were not checked (the run aborts after publishing `events`).
    pub non_finite: Option<NonFiniteState>,
}

/// Updates every vehicle's clearance at its start pose; a vehicle starting in contact
/// gets a collision event at frame 0 (the frame-0 states report the clearance).
pub fn start_contacts(vehicles: &mut [SimVehicle], world: &World) -> Vec<VehicleEvent> {
    let mut events = Vec::new();
    for (i, v) in vehicles.iter_mut().enumerate() {
        if v.update_contact(world) {
            let text = format!(
                "{} starts in contact (clearance {:.3} m)",
                v.name, v.clearance
            );
            let e = sim_event(
                v.index,
                0,
                0,
                event_kind::COLLISION,
                v.clearance,
                SIM_SOURCE,
                &text,
            );
            events.push(VehicleEvent {
                vehicle: i,
                event: e,
            });
        }
    }
    events
}

/// Contacts and goals after the vehicles were integrated to `frame` (sim time
/// `stamp_ns` [ns]); a vehicle within `goal_tolerance` [m] of its goal for the first
/// time gets `goal_reached_at = frame`.
pub fn after_step(
    vehicles: &mut [SimVehicle],
    world: &World,
    pairs: &mut ContactPairs,
    frame: u64,
    stamp_ns: u64,
    goal_tolerance: &dyn Fn(usize) -> f64,
) -> FrameEvents {
    let mut out = FrameEvents {
        events: Vec::new(),
        goal_reached: false,
        non_finite: None,
    };
    pairs.update(vehicles);
    for i in 0..vehicles.len() {
        if vehicles[i].update_contact(world) {
            let v = &vehicles[i];
            let text = format!(
                "{} collided (clearance {:.3} m ≤ radius {:.3} m)",
                v.name,
                v.clearance,
                v.model.radius()
            );
            let e = sim_event(
                v.index,
                frame,
                stamp_ns,
                event_kind::COLLISION,
                v.clearance,
                SIM_SOURCE,
                &text,
            );
            out.push(i, e);
        }
        for j in pairs.partners(i) {
            let (a, b) = (&vehicles[i], &vehicles[j]);
            let d = (a.position() - b.position()).norm();
            if d <= a.model.radius() + b.model.radius() {
                let text = format!("{} and {} collided (distance {d:.3} m)", a.name, b.name);
                let e = sim_event(
                    i as u32,
                    frame,
                    stamp_ns,
                    event_kind::COLLISION,
                    d,
                    SIM_SOURCE,
                    &text,
                );
                out.push(i, e);
            }
        }
        let v = &mut vehicles[i];
        if v.goal_reached_at.is_none() && (v.position() - v.goal).norm() <= goal_tolerance(i) {
            v.goal_reached_at = Some(frame);
            out.goal_reached = true;
            let secs = stamp_ns as f64 * 1e-9;
            let text = format!("{} reached its goal at t = {secs:.2} s", v.name);
            let e = sim_event(
                v.index,
                frame,
                stamp_ns,
                event_kind::GOAL_REACHED,
                secs,
                SIM_SOURCE,
                &text,
            );
            out.push(i, e);
        }
        let v = &vehicles[i];
        if !v.is_finite() {
            out.non_finite = Some(NonFiniteState {
                vehicle: v.index,
                frame,
            });
            break;
        }
    }
    out
}

impl FrameEvents {
    /// Appends `event`, to go out on the event topic of vehicle `i`.
    fn push(&mut self, i: usize, event: Event) {
        self.events.push(VehicleEvent { vehicle: i, event });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::Vec3;
    use aviary_interfaces::scenario::{CameraConfig, KindTable, Preset, VehicleConfig};

    use crate::models::QuadrotorModel;
    use crate::world::ObstacleShape;

    fn vehicle(index: u32, start: [f64; 3], goal: [f64; 3]) -> SimVehicle {
        let cfg = VehicleConfig {
            name: format!("uav{index}"),
            model: KindTable::of("quadrotor"),
            sensors: vec![],
            preset: Preset::Research1kg,
            start,
            start_yaw_deg: 0.0,
            goal,
            i_t: None,
            camera: CameraConfig::default(),
        };
        let model = Box::new(QuadrotorModel::new(&cfg));
        SimVehicle::from_parts(index, &cfg.name, model, vec![], Vec3::from(goal), 7)
    }

    fn quad(v: &mut SimVehicle) -> &mut QuadrotorModel {
        v.model
            .as_any_mut()
            .downcast_mut::<QuadrotorModel>()
            .expect("a quadrotor")
    }

    #[test]
    fn a_swarm_finds_its_touching_pairs_with_the_tree_as_with_every_pair() {
        // 60 vehicles on a 3 m grid (far apart), two of them moved into contact,
        // and the same 20 vehicles (every pair tested): both report exactly the
        // touching pair.
        for n in [60usize, 20] {
            let mut vs: Vec<SimVehicle> = (0..n)
                .map(|i| {
                    let p = [3.0 * (i % 8) as f64, 3.0 * (i / 8) as f64, 50.0];
                    vehicle(i as u32, p, [500.0, 0.0, 50.0])
                })
                .collect();
            let p12 = vs[12].position();
            quad(&mut vs[13]).state.position = p12 + Vec3::new(0.1, 0.0, 0.0);
            let w = world();
            let mut pairs = ContactPairs::new();
            let e = after_step(&mut vs, &w, &mut pairs, 1, 1_000_000, &|_| 0.2);
            let found: Vec<String> = e
                .events
                .iter()
                .filter(|e| e.event.kind == event_kind::COLLISION)
                .map(|e| e.event.text_str())
                .collect();
            assert_eq!(
                found,
                vec!["uav12 and uav13 collided (distance 0.100 m)"],
                "n = {n}"
            );
        }
    }

    #[test]
    fn the_neighbour_list_reports_every_contact_every_pair_testing_finds() {
        // 80 vehicles random-walking in a 12 m cube (radius ≈ 0.25 m, steps up to
        // 0.2 m): at every step the contacts reported through the kept list are
        // exactly the pairs within the sum of radii, and the list is rebuilt far
        // less often than every step.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let n = 80;
        let mut vs: Vec<SimVehicle> = (0..n)
            .map(|i| {
                let p = [
                    rng.random_range(0.0..12.0),
                    rng.random_range(0.0..12.0),
                    50.0,
                ];
                vehicle(i as u32, p, [500.0, 0.0, 50.0])
            })
            .collect();
        let w = World::new(vec![]).expect("empty world");
        let mut pairs = ContactPairs::new();
        let (steps, mut touching_seen) = (300u64, 0);
        for frame in 1..=steps {
            for v in vs.iter_mut() {
                let d = Vec3::new(
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                );
                let q = quad(v);
                q.state.position = (q.state.position + d).map(|x| x.clamp(0.0, 12.0));
            }
            let e = after_step(&mut vs, &w, &mut pairs, frame, frame * 1_000_000, &|_| 0.0);
            let reported: Vec<(usize, String)> = e
                .events
                .iter()
                .filter(|e| e.event.kind == event_kind::COLLISION)
                .map(|e| (e.vehicle, e.event.text_str()))
                .collect();
            let mut expected = Vec::new();
            for i in 0..n {
                for j in (i + 1)..n {
                    let (a, b) = (&vs[i], &vs[j]);
                    let d = (a.position() - b.position()).norm();
                    if d <= a.model.radius() + b.model.radius() {
                        let text =
                            format!("{} and {} collided (distance {d:.3} m)", a.name, b.name);
                        expected.push((i, text));
                    }
                }
            }
            touching_seen += expected.len();
            assert_eq!(reported, expected, "frame {frame}");
        }
        assert!(
            touching_seen > 10,
            "the walk must produce contacts ({touching_seen})"
        );
        assert!(
            pairs.rebuilds() < steps / 2,
            "{} rebuilds in {steps} steps",
            pairs.rebuilds()
        );
    }

    /// A ball of radius 1 m at (5, 0, 2).
    fn world() -> World {
        World::new(vec![ObstacleShape::Sphere {
            center: Vec3::new(5.0, 0.0, 2.0),
            radius: 1.0,
        }])
        .expect("world")
    }

    fn kinds(e: &FrameEvents) -> Vec<(usize, u32)> {
        e.events.iter().map(|e| (e.vehicle, e.event.kind)).collect()
    }

    #[test]
    fn a_vehicle_starting_inside_an_obstacle_is_reported_at_frame_0() {
        let mut vs = vec![
            vehicle(0, [0.0, 0.0, 2.0], [0.0, 9.0, 2.0]),
            vehicle(1, [5.0, 0.0, 2.5], [0.0, 9.0, 2.0]),
        ];
        let events = start_contacts(&mut vs, &world());
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].vehicle, 1);
        assert_eq!(events[0].event.kind, event_kind::COLLISION);
        assert_eq!(events[0].event.header.frame, 0);
        assert!(vs[1].colliding && !vs[0].colliding);
        assert!(vs[0].clearance.is_finite(), "every clearance is updated");
    }

    #[test]
    fn a_contact_is_reported_when_it_starts_not_while_it_lasts() {
        let w = world();
        let mut pairs = ContactPairs::new();
        let mut vs = vec![vehicle(0, [0.0, 0.0, 2.0], [0.0, 9.0, 2.0])];
        assert!(after_step(&mut vs, &w, &mut pairs, 1, 1_000_000, &|_| 0.2)
            .events
            .is_empty());
        quad(&mut vs[0]).state.position = Vec3::new(3.9, 0.0, 2.0);
        let e = after_step(&mut vs, &w, &mut pairs, 2, 2_000_000, &|_| 0.2);
        assert_eq!(kinds(&e), vec![(0, event_kind::COLLISION)]);
        assert_eq!(e.events[0].event.value, vs[0].clearance);
        assert!(after_step(&mut vs, &w, &mut pairs, 3, 3_000_000, &|_| 0.2)
            .events
            .is_empty());
    }

    #[test]
    fn vehicle_contacts_go_to_the_lower_index_every_frame_they_last() {
        let w = world();
        let mut pairs = ContactPairs::new();
        let mut vs = vec![
            vehicle(0, [0.0, 0.0, 2.0], [0.0, 9.0, 2.0]),
            vehicle(1, [0.0, 0.1, 2.0], [0.0, 9.0, 2.0]),
        ];
        for frame in 1..3 {
            let e = after_step(&mut vs, &w, &mut pairs, frame, frame * 1_000_000, &|_| 0.2);
            assert_eq!(kinds(&e), vec![(0, event_kind::COLLISION)]);
            assert!((e.events[0].event.value - 0.1).abs() < 1e-12, "distance");
        }
    }

    #[test]
    fn a_goal_is_reached_once_and_stamped_with_its_frame() {
        let w = world();
        let mut pairs = ContactPairs::new();
        let mut vs = vec![vehicle(0, [0.0, 0.0, 2.0], [0.0, 0.1, 2.0])];
        let e = after_step(&mut vs, &w, &mut pairs, 4, 4_000_000, &|_| 0.2);
        assert!(e.goal_reached);
        assert_eq!(kinds(&e), vec![(0, event_kind::GOAL_REACHED)]);
        assert_eq!(e.events[0].event.value, 4e-3, "sim time [s]");
        assert_eq!(vs[0].goal_reached_at, Some(4));
        let e = after_step(&mut vs, &w, &mut pairs, 5, 5_000_000, &|_| 0.2);
        assert!(!e.goal_reached && e.events.is_empty());
        assert_eq!(vs[0].goal_reached_at, Some(4));
    }

    #[test]
    fn a_non_finite_state_stops_the_checks_at_that_vehicle() {
        let w = world();
        let mut pairs = ContactPairs::new();
        let mut vs = vec![
            vehicle(0, [0.0, 0.0, 2.0], [0.0, 0.1, 2.0]),
            vehicle(1, [0.0, 5.0, 2.0], [0.0, 9.0, 2.0]),
            vehicle(2, [0.0, -5.0, 2.0], [0.0, -5.1, 2.0]),
        ];
        quad(&mut vs[1]).state.velocity.x = f64::NAN;
        let e = after_step(&mut vs, &w, &mut pairs, 9, 9_000_000, &|_| 0.2);
        assert_eq!(
            e.non_finite,
            Some(NonFiniteState {
                vehicle: 1,
                frame: 9
            })
        );
        // Vehicle 0's goal came before; vehicle 2 was not looked at.
        assert_eq!(kinds(&e), vec![(0, event_kind::GOAL_REACHED)]);
        assert_eq!(vs[2].goal_reached_at, None);
    }
}
