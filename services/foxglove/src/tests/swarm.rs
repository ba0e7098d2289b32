//! `/foxglove/swarm`: the swarm scene of a swarm run.

use super::*;

/// Frame `frame` of 100 Hz physics (10 ms a frame).
fn frame_ns(frame: u64) -> u64 {
    frame * 10_000_000
}

/// A whole (joined) swarm slice as the recorder hands it to the converter: the CDR
/// body after the 4-byte encapsulation header, i.e. `SwarmHeader` (48 bytes), the
/// `u32` count, padding to the elements' 8-byte alignment (CDR counts from the end of
/// the encapsulation header), the elements.
fn swarm_payload<E: PlainOldDataWithoutPadding>(frame: u64, elements: &[E]) -> Vec<u8> {
    let n = elements.len() as u32;
    let h = SwarmHeader::part(Header::new(RUN_LEVEL, frame, frame_ns(frame), 0), 0, n, n);
    let mut b = as_bytes(&h).to_vec();
    b.extend_from_slice(&n.to_le_bytes());
    b.resize(b.len().next_multiple_of(align_of::<E>()), 0);
    b.extend_from_slice(slice_as_bytes(elements));
    b
}

fn agents(n: usize, frame: u64) -> Vec<AgentState> {
    (0..n)
        .map(|i| {
            let f = frame as f64;
            AgentState {
                position: [i as f64 * 5.0 + 0.25, -(i as f64) * 0.5 + f, 40.0 + f * 0.1],
                velocity: [1.0, -0.5 * (i % 3) as f64, 0.25],
                attitude: [1.0, 0.0, 0.0, 0.0],
                speed: 1.0,
                vehicle: i as u32,
                status: if i == 3 { STATUS_COLLIDING } else { 0 },
                ..Default::default()
            }
        })
        .collect()
}

fn beacons(states: &[AgentState], flags: impl Fn(usize) -> u32) -> Vec<Beacon> {
    states
        .iter()
        .enumerate()
        .map(|(i, s)| Beacon {
            position: s.position,
            velocity: s.velocity,
            heading: [1.0, 0.0, 0.0],
            vehicle: i as u32,
            flags: flags(i),
        })
        .collect()
}

fn swarm_state(fox: &mut FoxgloveConverter, frame: u64, states: &[AgentState]) -> Vec<SceneUpdate> {
    decode_swarm(feed(
        fox,
        TopicKind::SwarmState,
        None,
        frame_ns(frame),
        &swarm_payload(frame, states),
    ))
}

fn swarm_beacons(fox: &mut FoxgloveConverter, frame: u64, b: &[Beacon]) -> Vec<SceneUpdate> {
    decode_swarm(feed(
        fox,
        TopicKind::Beacon,
        None,
        frame_ns(frame),
        &swarm_payload(frame, b),
    ))
}

fn decode_swarm(got: Vec<(String, u64, Vec<u8>)>) -> Vec<SceneUpdate> {
    got.into_iter()
        .map(|(topic, t, data)| {
            assert_eq!(topic, "/foxglove/swarm");
            let u = SceneUpdate::decode(data.as_slice()).expect("decodes");
            let ts = u.entities[0].timestamp.expect("stamped").total_nanos();
            assert_eq!(ts, t, "entity timestamp = log time = the state's stamp");
            u
        })
        .collect()
}

/// Frame flags of agent `i` in the tests: 0 at goal, 1 near an obstacle, 2 both.
fn test_flags(i: usize) -> u32 {
    match i % 4 {
        0 => BEACON_AT_GOAL,
        1 => BEACON_NEAR_OBSTACLE,
        2 => BEACON_AT_GOAL | BEACON_NEAR_OBSTACLE,
        _ => 0,
    }
}

fn color(c: Option<Color>) -> [f64; 4] {
    let c = c.expect("coloured");
    [c.r, c.g, c.b, c.a]
}

#[test]
fn a_swarm_run_has_one_swarm_scene_channel_and_no_per_vehicle_ones() {
    for file in ["ch8_n4_obstacle.toml", "ch8_n100.toml"] {
        let fox = FoxgloveConverter::new(&scenario(file));
        let topics: Vec<&str> = fox.channels().iter().map(|c| c.topic.as_str()).collect();
        assert_eq!(
            topics,
            ["/foxglove/scene", "/foxglove/log", "/foxglove/swarm"],
            "{file}"
        );
        let c = &fox.channels()[2];
        assert_eq!(c.schema_name, "foxglove.SceneUpdate");
        assert_eq!(
            (c.schema_encoding.as_str(), c.message_encoding.as_str()),
            ("protobuf", "protobuf")
        );
        assert!(!c.schema_data.is_empty());
        assert_eq!(aviary_interfaces::topics::parse_relative(&c.topic), None);
    }
    for file in [
        "default.toml",
        "two_vehicles.toml",
        "ch4_single_ellipsoid.toml",
        "ch5_case3.toml",
    ] {
        let mut fox = FoxgloveConverter::new(&scenario(file));
        assert!(
            fox.channels().iter().all(|c| c.topic != "/foxglove/swarm"),
            "{file}"
        );
        // Swarm topics in a non-swarm run produce nothing (and are no rejection).
        let s = agents(3, 0);
        assert!(swarm_state(&mut fox, 0, &s).is_empty());
        assert!(swarm_beacons(&mut fox, 0, &beacons(&s, |_| 0)).is_empty());
        assert_eq!(fox.rejected(), 0);
    }
}

#[test]
fn a_swarm_frame_is_one_entity_with_every_agent_at_its_recorded_position() {
    let mut fox = FoxgloveConverter::new(&scenario("ch8_n100.toml"));
    let n = 100;
    let states = agents(n, 40);
    let payload = swarm_payload(40, &states);
    assert_eq!(
        payload.len(),
        56 + n * size_of::<AgentState>(),
        "48-byte header, count, 4 bytes of padding, the agents"
    );
    assert!(
        swarm_beacons(&mut fox, 40, &beacons(&states, test_flags)).is_empty(),
        "beacons alone draw nothing"
    );
    let got = swarm_state(&mut fox, 40, &states);
    assert_eq!(got.len(), 1, "one SceneUpdate per state frame");
    let u = &got[0];
    assert!(u.deletions.is_empty());
    assert_eq!(u.entities.len(), 1, "one entity for the whole swarm");
    let e = &u.entities[0];
    assert_eq!(
        (e.id.as_str(), e.frame_id.as_str()),
        (SWARM_AGENTS_ID, "world")
    );
    assert!(
        e.lifetime.is_none(),
        "stays until the next frame replaces it"
    );
    assert_eq!(e.spheres.len(), n);
    for (i, (s, a)) in e.spheres.iter().zip(&states).enumerate() {
        let p = s.pose.expect("pose").position.expect("position");
        assert_eq!([p.x, p.y, p.z], a.position, "agent {i}");
        let size = s.size.expect("size");
        assert_eq!([size.x, size.y, size.z], [AGENT_MARKER_DIAMETER_M; 3]);
        let want = match (a.status, test_flags(i)) {
            (STATUS_COLLIDING, _) => AGENT_COLLIDING_COLOR,
            (_, f) if f & BEACON_NEAR_OBSTACLE != 0 => AGENT_NEAR_OBSTACLE_COLOR,
            (_, BEACON_AT_GOAL) => AGENT_AT_GOAL_COLOR,
            _ => AGENT_COLOR,
        };
        assert_eq!(color(s.color), color(Some(want)), "agent {i}");
    }
    // Agent 3 collides (its state) though its beacon has no flag; agent 4 is at the goal.
    assert_eq!(
        color(e.spheres[3].color),
        color(Some(AGENT_COLLIDING_COLOR))
    );
    assert_eq!(color(e.spheres[4].color), color(Some(AGENT_AT_GOAL_COLOR)));
    assert_eq!(color(e.spheres[7].color), color(Some(AGENT_COLOR)));
    // One line list: segment i from q_i to q_i + v_i T.
    assert_eq!(e.lines.len(), 1);
    let l = &e.lines[0];
    assert_eq!(l.r#type, line_primitive::Type::LineList as i32);
    assert_eq!(l.points.len(), 2 * n);
    for (i, a) in states.iter().enumerate() {
        let (p, q) = (&l.points[2 * i], &l.points[2 * i + 1]);
        assert_eq!([p.x, p.y, p.z], a.position);
        let tip: [f64; 3] =
            std::array::from_fn(|k| a.position[k] + a.velocity[k] * VELOCITY_LINE_S);
        assert_eq!([q.x, q.y, q.z], tip);
    }
    assert_eq!(fox.rejected(), 0);
}

#[test]
fn a_swarm_frame_is_coloured_by_its_own_beacons_whatever_the_drain_order() {
    let s = scenario("ch8_n4_obstacle.toml");
    let frames: Vec<u64> = (0..6).map(|k| 10 * k).collect();
    let flags_at = |frame: u64| {
        move |i: usize| {
            if (frame / 10 + i as u64).is_multiple_of(2) {
                BEACON_AT_GOAL
            } else {
                0
            }
        }
    };
    // Interleaved as produced, states first, beacons first, and all states then all
    // beacons: the same messages, byte for byte.
    let mut outputs = Vec::new();
    for order in 0..4 {
        let mut fox = FoxgloveConverter::new(&s);
        let mut got = Vec::new();
        let st = |fox: &mut FoxgloveConverter, f: u64| {
            feed(
                fox,
                TopicKind::SwarmState,
                None,
                frame_ns(f),
                &swarm_payload(f, &agents(4, f)),
            )
        };
        let bc = |fox: &mut FoxgloveConverter, f: u64| {
            let b = beacons(&agents(4, f), flags_at(f));
            feed(
                fox,
                TopicKind::Beacon,
                None,
                frame_ns(f),
                &swarm_payload(f, &b),
            )
        };
        match order {
            0 => frames.iter().for_each(|&f| {
                got.extend(st(&mut fox, f));
                got.extend(bc(&mut fox, f));
            }),
            1 => frames.iter().for_each(|&f| {
                got.extend(bc(&mut fox, f));
                got.extend(st(&mut fox, f));
            }),
            2 => {
                frames.iter().for_each(|&f| got.extend(st(&mut fox, f)));
                frames.iter().for_each(|&f| got.extend(bc(&mut fox, f)));
            }
            _ => {
                frames.iter().for_each(|&f| got.extend(bc(&mut fox, f)));
                frames.iter().for_each(|&f| got.extend(st(&mut fox, f)));
            }
        }
        outputs.push(got);
    }
    assert_eq!(outputs[0].len(), frames.len());
    for o in &outputs[1..] {
        assert!(*o == outputs[0], "the drain order changed the output");
    }
    for ((_, t, data), &f) in outputs[0].iter().zip(&frames) {
        assert_eq!(*t, frame_ns(f));
        let u = SceneUpdate::decode(data.as_slice()).expect("decodes");
        for (i, sphere) in u.entities[0].spheres.iter().enumerate() {
            let want = agent_color(if i == 3 { STATUS_COLLIDING } else { 0 }, flags_at(f)(i));
            assert_eq!(
                color(sphere.color),
                color(Some(want)),
                "frame {f}, agent {i}"
            );
        }
    }

    // Planning slower than the states: a state frame between beacon frames takes the
    // latest beacon at or before it, once a later beacon shows none is missing.
    let mut fox = FoxgloveConverter::new(&s);
    let st = agents(4, 0);
    assert!(swarm_beacons(&mut fox, 0, &beacons(&st, |_| BEACON_NEAR_OBSTACLE)).is_empty());
    assert_eq!(swarm_state(&mut fox, 0, &st).len(), 1);
    assert!(
        swarm_state(&mut fox, 10, &agents(4, 10)).is_empty(),
        "waits"
    );
    let got = swarm_beacons(&mut fox, 20, &beacons(&st, |_| BEACON_AT_GOAL));
    assert_eq!(got.len(), 1, "frame 10 released by the beacons of frame 20");
    assert_eq!(
        color(got[0].entities[0].spheres[0].color),
        color(Some(AGENT_NEAR_OBSTACLE_COLOR)),
        "frame 10 has the flags of frame 0, not of frame 20"
    );
}

#[test]
fn swarm_frames_without_beacons_are_still_drawn_after_a_bounded_wait_or_at_finish() {
    let s = scenario("ch8_n4_obstacle.toml");
    let mut fox = FoxgloveConverter::new(&s);
    let mut drawn = Vec::new();
    for k in 0..100u64 {
        drawn.extend(swarm_state(&mut fox, 10 * k, &agents(4, 10 * k)));
    }
    // state_hz = planning_hz: at most 16 + 2 frames wait.
    assert!((100 - 18..100).contains(&drawn.len()), "{}", drawn.len());
    let rest = decode_swarm(run(&mut fox, |fox, out| {
        fox.finish(&mut |c, t, d| out(c, t, d))
    }));
    drawn.extend(rest);
    assert_eq!(drawn.len(), 100, "finish draws the frames still waiting");
    let stamps: Vec<u64> = drawn
        .iter()
        .map(|u| u.entities[0].timestamp.expect("t").total_nanos())
        .collect();
    assert!(stamps.windows(2).all(|w| w[0] < w[1]), "in order");
    // No beacon: no flag (only the colliding agent differs).
    let e = &drawn[50].entities[0];
    assert_eq!(color(e.spheres[0].color), color(Some(AGENT_COLOR)));
    assert_eq!(
        color(e.spheres[3].color),
        color(Some(AGENT_COLLIDING_COLOR))
    );
    assert!(run(&mut fox, |fox, out| fox.finish(&mut |c, t, d| out(c, t, d))).is_empty());
    assert_eq!(fox.rejected(), 0);
}

#[test]
fn bad_swarm_payloads_are_rejected_naming_the_channel() {
    let mut fox = FoxgloveConverter::new(&scenario("ch8_n4_obstacle.toml"));
    let states = agents(4, 0);
    let good = swarm_payload(0, &states);
    let good_beacons = swarm_payload(0, &beacons(&states, |_| 0));
    let mut cases: Vec<(&str, TopicKind, Vec<u8>)> = Vec::new();
    for (kind, good) in [
        (TopicKind::SwarmState, &good),
        (TopicKind::Beacon, &good_beacons),
    ] {
        for len in [0, 1, 47, 48, 51, 52, 55, 56, good.len() - 1] {
            cases.push(("truncated", kind, good[..len].to_vec()));
        }
        let mut long = good.clone();
        long.push(0);
        cases.push(("trailing byte", kind, long));
        // The count says more agents than there are bytes (and would not fit at all).
        for count in [5u32, u32::MAX] {
            let mut b = good.clone();
            b[48..52].copy_from_slice(&count.to_le_bytes());
            cases.push(("count", kind, b));
        }
        // A part, not a joined frame: agents 2..4 of 4 with 2 elements.
        let part = SwarmHeader::part(Header::new(RUN_LEVEL, 0, 0, 0), 2, 2, 4);
        let mut b = as_bytes(&part).to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.resize(56, 0);
        b.extend_from_slice(&good[56 + 2 * (good.len() - 56) / 4..]);
        cases.push(("part", kind, b));
    }
    for (i, (what, kind, bytes)) in cases.iter().enumerate() {
        let got = feed(&mut fox, *kind, None, 0, bytes);
        assert!(got.is_empty(), "{what} {kind:?} of {} bytes", bytes.len());
        assert_eq!(fox.rejected(), i as u64 + 1, "{what} {kind:?}");
        let r = fox.last_rejection().expect("a rejection");
        let channel = match kind {
            TopicKind::SwarmState => "/swarm/state",
            _ => "/swarm/beacon",
        };
        assert_eq!(r.channel, channel, "{what}: {r}");
        assert!(r.to_string().starts_with(&format!("{channel}: ")), "{r}");
        assert!(!r.reason.is_empty());
    }
    // Nothing bad was queued: the good frame alone is drawn, with its 4 agents.
    assert!(swarm_beacons(&mut fox, 0, &beacons(&states, |_| 0)).is_empty());
    let got = swarm_state(&mut fox, 0, &states);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].entities[0].spheres.len(), 4);
    // And an empty swarm is an empty frame, not an error.
    assert!(swarm_beacons(&mut fox, 10, &[]).is_empty());
    let got = swarm_state(&mut fox, 10, &[]);
    assert_eq!(got.len(), 1);
    assert!(got[0].entities[0].spheres.is_empty());
    assert_eq!(fox.rejected(), cases.len() as u64);
}

#[test]
fn the_swarm_world_scene_has_the_obstacles_and_one_goal_region() {
    let s = scenario("ch8_n4_obstacle.toml");
    let swarm = s.swarm.clone().expect("[swarm]");
    let mut fox = FoxgloveConverter::new(&s);
    let c = Clock {
        header: Header::new(u32::MAX, 0, 0, 0),
        dt_ns: 10_000_000,
        final_frame: 100,
        flags: 0,
        pad: 0,
    };
    let got = feed(&mut fox, TopicKind::Clock, None, 0, as_bytes(&c));
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].0, "/foxglove/scene");
    let u = SceneUpdate::decode(got[0].2.as_slice()).expect("decodes");
    let ids: Vec<&str> = u.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["obstacle/0", SWARM_GOAL_ID], "not one goal per agent");
    let o = u.entities[0].spheres[0].size.expect("size");
    assert_eq!(
        [o.x, o.y, o.z],
        [10.0; 3],
        "the 5 m sphere at its true size"
    );
    let g = &u.entities[1].spheres[0];
    let p = g.pose.expect("p").position.expect("p");
    assert_eq!([p.x, p.y, p.z], swarm.goal);
    let size = g.size.expect("size");
    assert_eq!([size.x, size.y, size.z], [2.0 * swarm.goal_radius; 3]);
    assert!(g.color.expect("c").a < 1.0, "translucent");
}

#[test]
fn a_swarm_frame_costs_a_bounded_number_of_bytes_per_agent() {
    let mut fox = FoxgloveConverter::new(&scenario("ch8_n100.toml"));
    let mut sizes = Vec::new();
    for n in [10usize, 1000] {
        let st = agents(n, 1);
        swarm_beacons(&mut fox, 1, &beacons(&st, test_flags));
        let got = feed(
            &mut fox,
            TopicKind::SwarmState,
            None,
            1,
            &swarm_payload(1, &st),
        );
        assert_eq!(got.len(), 1);
        sizes.push(got[0].2.len());
    }
    // Per agent at most: a sphere of 111 bytes (tag and length 2, pose 42 = position
    // 29 + identity orientation 11 + 2, size 29, colour 38: Foxglove's colours are
    // doubles) and two line points of 29 bytes; a few hundred bytes of entity overhead.
    let per_agent = (sizes[1] - sizes[0]) as f64 / 990.0;
    assert!(per_agent <= 170.0, "{per_agent} bytes per agent");
    assert!(
        sizes[0] < 10 * 170 + 300,
        "{} bytes for 10 agents",
        sizes[0]
    );
}
