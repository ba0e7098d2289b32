//! Semantic validation of a parsed scenario (raw → checked). Every error names the
//! field (dotted path) and its line in the file.

use super::locate::{line_of_path, Key};
use super::types::*;

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {message}")]
    Io { path: String, message: String },
    #[error("{origin}{}: {message}", fmt_line(*.line))]
    Parse {
        origin: String,
        line: Option<usize>,
        message: String,
    },
    #[error("{origin}{}: field `{field}`: {message}", fmt_line(*.line))]
    Invalid {
        origin: String,
        field: String,
        line: Option<usize>,
        message: String,
    },
}

fn fmt_line(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

struct Checker<'a> {
    text: &'a str,
    origin: &'a str,
}

impl Checker<'_> {
    fn fail(&self, path: &[Key], message: impl Into<String>) -> ScenarioError {
        let field = Key::dotted(path);
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            line: line_of_path(self.text, path),
            field,
            message: message.into(),
        }
    }

    fn finite(&self, path: &[Key], v: f64) -> Result<(), ScenarioError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.fail(path, format!("must be a finite number, got {v}")))
        }
    }

    fn positive(&self, path: &[Key], v: f64) -> Result<(), ScenarioError> {
        self.finite(path, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(path, format!("must be positive, got {v}")))
        }
    }

    fn non_negative(&self, path: &[Key], v: f64) -> Result<(), ScenarioError> {
        self.finite(path, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(self.fail(path, format!("must not be negative, got {v}")))
        }
    }

    fn finite3(&self, path: &[Key], v: &[f64; 3]) -> Result<(), ScenarioError> {
        for x in v {
            if !x.is_finite() {
                return Err(self.fail(path, format!("must be finite, got {v:?}")));
            }
        }
        Ok(())
    }

    /// `v` ≤ `max` (`unit` names the bound's unit).
    fn at_most(&self, path: &[Key], v: f64, max: f64, unit: &str) -> Result<(), ScenarioError> {
        if v <= max {
            Ok(())
        } else {
            Err(self.fail(path, format!("must be at most {max} {unit}, got {v:?}")))
        }
    }

    /// A time [s]: finite, > 0 (or ≥ 0), at most `max`.
    fn time(&self, path: &[Key], v: f64, zero_ok: bool, max: f64) -> Result<(), ScenarioError> {
        match zero_ok {
            true => self.non_negative(path, v)?,
            false => self.positive(path, v)?,
        }
        self.at_most(path, v, max, "s")
    }

    /// A point of the world [m]: finite, every coordinate within ±[`MAX_COORDINATE_M`].
    fn point(&self, path: &[Key], v: &[f64; 3]) -> Result<(), ScenarioError> {
        self.finite3(path, v)?;
        if v.iter().any(|x| x.abs() > MAX_COORDINATE_M) {
            return Err(self.fail(
                path,
                format!("every coordinate must be within ±{MAX_COORDINATE_M} m, got {v:?}"),
            ));
        }
        Ok(())
    }

    /// A rate [Hz] whose period fits in the run: the run lasts at least one period, so
    /// the role it paces runs at least once (a run shorter than one state period would
    /// have no state to answer).
    fn within_run(&self, s: &Scenario, path: &[Key], rate: f64) -> Result<(), ScenarioError> {
        let (period, run) = (s.period_frames(rate), s.final_frame());
        if period > run {
            return Err(self.fail(
                path,
                format!(
                    "its period ({period} frames at sim.physics_hz = {}) is longer than the \
                     run (sim.duration_s = {} s: {run} frames)",
                    s.sim.physics_hz, s.sim.duration_s
                ),
            ));
        }
        Ok(())
    }

    /// A size of the world [m]: positive, at most [`MAX_COORDINATE_M`].
    fn size(&self, path: &[Key], v: f64) -> Result<(), ScenarioError> {
        self.positive(path, v)?;
        self.at_most(path, v, MAX_COORDINATE_M, "m")
    }
}

use Key::{Index as I, Name as N};

/// Refuses an array written longer than its field holds (`start = [0, 0, 2, 5]` for a
/// point: serde reads the first three and drops the rest silently). The file's arrays
/// are compared with the parsed scenario's, serialised back, wherever both have one at
/// the same path.
pub fn array_lengths(s: &Scenario, text: &str, origin: &str) -> Result<(), ScenarioError> {
    let (Ok(raw), Ok(typed)) = (
        toml::from_str::<toml::Value>(text),
        toml::Value::try_from(s),
    ) else {
        return Ok(());
    };
    let c = Checker { text, origin };
    let mut path = Vec::new();
    longer_array(&c, &raw, &typed, &mut path)
}

fn longer_array(
    c: &Checker<'_>,
    raw: &toml::Value,
    typed: &toml::Value,
    path: &mut Vec<Key>,
) -> Result<(), ScenarioError> {
    match (raw, typed) {
        (toml::Value::Table(r), toml::Value::Table(t)) => {
            for (k, rv) in r {
                if let Some(tv) = t.get(k) {
                    path.push(Key::Field(k.clone()));
                    longer_array(c, rv, tv, path)?;
                    path.pop();
                }
            }
        }
        (toml::Value::Array(r), toml::Value::Array(t)) => {
            if r.len() > t.len() {
                return Err(c.fail(
                    path,
                    format!("{} elements given, the field holds {}", r.len(), t.len()),
                ));
            }
            for (i, (rv, tv)) in r.iter().zip(t).enumerate() {
                path.push(I(i));
                longer_array(c, rv, tv, path)?;
                path.pop();
            }
        }
        _ => {}
    }
    Ok(())
}

/// Generates the agents of a `[swarm]` scenario into `vehicles` (which must then be
/// absent from the file); errors name the `swarm` field and its line.
pub fn expand_swarm(s: &mut Scenario, text: &str, origin: &str) -> Result<(), ScenarioError> {
    let c = Checker { text, origin };
    if s.consensus.is_some() && s.swarm.is_none() {
        return Err(c.fail(
            &[N("consensus")],
            "a `[consensus]` run needs its agents from a `[swarm]` section",
        ));
    }
    let Some(swarm) = &s.swarm else {
        if s.vehicles.is_empty() {
            return Err(c.fail(
                &[N("vehicles")],
                "at least one `[[vehicles]]` (or a `[swarm]`) is needed",
            ));
        }
        return Ok(());
    };
    if !s.vehicles.is_empty() {
        return Err(c.fail(
            &[N("vehicles")],
            "a `[swarm]` scenario generates its agents: remove `[[vehicles]]`",
        ));
    }
    s.vehicles = swarm
        .generate(s.seed)
        .map_err(|e| c.fail(&[N("swarm"), N(e.field)], e.message))?;
    if let Some(per) = s.consensus.as_ref().and_then(|c| c.agents_per_process) {
        if per == 0 {
            return Err(c.fail(
                &[N("consensus"), N("agents_per_process")],
                "must be at least 1",
            ));
        }
    }
    if s.consensus_groups().len() > super::MAX_CONSENSUS_PROCESSES {
        return Err(c.fail(
            &[N("consensus"), N("agents_per_process")],
            format!(
                "{} processes for {} agents: at most {} consensus processes",
                s.consensus_groups().len(),
                s.vehicles.len(),
                super::MAX_CONSENSUS_PROCESSES
            ),
        ));
    }
    Ok(())
}

/// Validates everything that can be checked before a process starts.
pub fn validate(s: &Scenario, text: &str, origin: &str) -> Result<(), ScenarioError> {
    let c = Checker { text, origin };
    if s.name.is_empty()
        || s.name.len() > 48
        || !s
            .name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-')
    {
        return Err(c.fail(&[N("name")], "must be 1–48 characters of [a-z0-9_-]"));
    }
    c.positive(&[N("sim"), N("physics_hz")], s.sim.physics_hz)?;
    if s.sim.physics_hz > 100_000.0 {
        return Err(c.fail(&[N("sim"), N("physics_hz")], "must be at most 100000 Hz"));
    }
    c.time(
        &[N("sim"), N("duration_s")],
        s.sim.duration_s,
        false,
        MAX_SIM_TIME_S,
    )?;
    if s.final_frame() == 0 {
        return Err(c.fail(
            &[N("sim"), N("duration_s")],
            format!(
                "{} s is shorter than one physics step (1 / sim.physics_hz = {} s)",
                s.sim.duration_s,
                1.0 / s.sim.physics_hz
            ),
        ));
    }
    c.time(
        &[N("sim"), N("settle_s")],
        s.sim.settle_s,
        true,
        MAX_SIM_TIME_S,
    )?;
    c.time(
        &[N("lockstep"), N("timeout_s")],
        s.lockstep.timeout_s,
        false,
        MAX_TIMEOUT_S,
    )?;
    if s.lockstep.timeout_s < MIN_TIMEOUT_S {
        return Err(c.fail(
            &[N("lockstep"), N("timeout_s")],
            format!(
                "must be at least {MIN_TIMEOUT_S} s (the sim's heartbeat comes every {} ms), got {}",
                crate::topics::HEARTBEAT_PERIOD.as_millis(),
                s.lockstep.timeout_s
            ),
        ));
    }
    if s.lockstep.max_lag_frames == 0 || s.lockstep.max_lag_frames > 100_000 {
        return Err(c.fail(
            &[N("lockstep"), N("max_lag_frames")],
            "must be between 1 and 100000",
        ));
    }
    for (name, rate) in [
        ("state_hz", s.rates.state_hz),
        ("planning_hz", s.rates.planning_hz),
        ("control_hz", s.rates.control_hz),
    ] {
        c.positive(&[N("rates"), N(name)], rate)?;
        if rate > s.sim.physics_hz {
            return Err(c.fail(
                &[N("rates"), N(name)],
                format!("{rate} Hz is above sim.physics_hz = {}", s.sim.physics_hz),
            ));
        }
        c.within_run(s, &[N("rates"), N(name)], rate)?;
    }
    let p_state = s.period_frames(s.rates.state_hz);
    for (name, rate) in [
        ("planning_hz", s.rates.planning_hz),
        ("control_hz", s.rates.control_hz),
    ] {
        if !s.period_frames(rate).is_multiple_of(p_state) {
            return Err(c.fail(
                &[N("rates"), N(name)],
                format!(
                    "its period ({} frames) must be a multiple of the state period ({p_state} frames)",
                    s.period_frames(rate)
                ),
            ));
        }
    }

    for (i, o) in s.world.obstacles.iter().enumerate() {
        let base = [N("world"), N("obstacles"), I(i)];
        let at = |k: &'static str| [base[0].clone(), base[1].clone(), I(i), N(k)];
        match o {
            ObstacleConfig::Sphere { center, radius } => {
                c.point(&at("center"), center)?;
                c.size(&at("radius"), *radius)?;
            }
            ObstacleConfig::Box {
                center,
                half_extents,
                yaw_deg,
            } => {
                c.point(&at("center"), center)?;
                for h in half_extents {
                    c.size(&at("half_extents"), *h)?;
                }
                c.finite(&at("yaw_deg"), *yaw_deg)?;
            }
            ObstacleConfig::Cylinder {
                center,
                radius,
                half_height,
            } => {
                c.point(&at("center"), center)?;
                c.size(&at("radius"), *radius)?;
                c.size(&at("half_height"), *half_height)?;
            }
            ObstacleConfig::Ellipsoid {
                center,
                semi_axes,
                rotation_deg,
            } => {
                c.point(&at("center"), center)?;
                for a in semi_axes {
                    c.size(&at("semi_axes"), *a)?;
                }
                c.finite3(&at("rotation_deg"), rotation_deg)?;
            }
            ObstacleConfig::Mesh {
                vertices,
                triangles,
            } => {
                if vertices.len() < 3 || triangles.is_empty() {
                    return Err(c.fail(&base, "a mesh needs at least 3 vertices and 1 triangle"));
                }
                for (j, v) in vertices.iter().enumerate() {
                    let p = [base[0].clone(), base[1].clone(), I(i), N("vertices"), I(j)];
                    c.point(&p, v)?;
                }
                for (j, t) in triangles.iter().enumerate() {
                    if t.iter().any(|&k| k as usize >= vertices.len()) {
                        let p = [base[0].clone(), base[1].clone(), I(i), N("triangles"), I(j)];
                        return Err(c.fail(
                            &p,
                            format!(
                                "vertex index out of range (mesh has {} vertices)",
                                vertices.len()
                            ),
                        ));
                    }
                }
            }
        }
    }

    if s.vehicles.is_empty() {
        return Err(c.fail(
            &[N("vehicles")],
            "at least one [[vehicles]] entry is required",
        ));
    }
    if s.vehicles.len() > 1024 {
        return Err(c.fail(&[N("vehicles")], "at most 1024 vehicles"));
    }
    for (i, v) in s.vehicles.iter().enumerate() {
        let at = |k: &'static str| [N("vehicles"), I(i), N(k)];
        if v.name.is_empty() || v.name.len() > 31 {
            return Err(c.fail(&at("name"), "must be 1–31 characters"));
        }
        if v.name.chars().any(char::is_control) {
            return Err(c.fail(
                &at("name"),
                format!(
                    "{:?} contains a control character (NUL, newline, …)",
                    v.name
                ),
            ));
        }
        if s.vehicles[..i].iter().any(|o| o.name == v.name) {
            return Err(c.fail(&at("name"), format!("duplicate vehicle name `{}`", v.name)));
        }
        c.point(&at("start"), &v.start)?;
        c.point(&at("goal"), &v.goal)?;
        c.finite(&at("start_yaw_deg"), v.start_yaw_deg)?;
        for (k, o) in s.world.obstacles.iter().enumerate() {
            if point_inside(o, v.goal) {
                return Err(c.fail(
                    &at("goal"),
                    format!("goal {:?} is inside obstacle world.obstacles[{k}]", v.goal),
                ));
            }
            if point_inside(o, v.start) {
                return Err(c.fail(
                    &at("start"),
                    format!(
                        "start {:?} is inside obstacle world.obstacles[{k}]",
                        v.start
                    ),
                ));
            }
        }
        if let Some(it) = &v.i_t {
            c.finite3(&at("i_T"), it)?;
            if it.iter().map(|x| x * x).sum::<f64>() < 1e-12 {
                return Err(c.fail(&at("i_T"), "must not be the zero vector"));
            }
        }
        let cam = &v.camera;
        let cat = |k: &'static str| [N("vehicles"), I(i), N("camera"), N(k)];
        if cam.width == 0 || cam.width > 4096 {
            return Err(c.fail(&cat("width"), "must be between 1 and 4096"));
        }
        if cam.height == 0 || cam.height > 4096 {
            return Err(c.fail(&cat("height"), "must be between 1 and 4096"));
        }
        c.positive(&cat("rate_hz"), cam.rate_hz)?;
        if cam.rate_hz > s.sim.physics_hz {
            return Err(c.fail(&cat("rate_hz"), "must not exceed sim.physics_hz"));
        }
        c.within_run(s, &cat("rate_hz"), cam.rate_hz)?;
        for (k, fov) in [("h_fov_deg", cam.h_fov_deg), ("v_fov_deg", cam.v_fov_deg)] {
            c.positive(&cat(k), fov)?;
            if fov >= 179.0 {
                return Err(c.fail(&cat(k), "must be below 179° (pinhole camera)"));
            }
        }
        c.size(&cat("range_min"), cam.range_min)?;
        c.size(&cat("range_max"), cam.range_max)?;
        if cam.range_max <= cam.range_min {
            return Err(c.fail(&cat("range_max"), "must be greater than range_min"));
        }
        c.non_negative(&cat("noise_std"), cam.noise_std)?;
    }

    if s.strategy.kind.is_empty() {
        return Err(c.fail(&[N("strategy"), N("kind")], "must name a strategy"));
    }
    if let Some(ctl) = &s.control {
        if ctl.kind.is_empty() {
            return Err(c.fail(&[N("control"), N("kind")], "must name a controller"));
        }
    }
    c.size(
        &[N("success"), N("goal_tolerance")],
        s.success.goal_tolerance,
    )?;
    c.non_negative(&[N("success"), N("min_clearance")], s.success.min_clearance)?;
    c.time(
        &[N("success"), N("max_mission_time_s")],
        s.success.max_mission_time_s,
        false,
        MAX_SIM_TIME_S,
    )?;
    validate_processes(&c, s)
}

/// Names a custom process may not take (built-in nodes).
const RESERVED_NAMES: [&str; 8] = [
    "sim",
    "sensing",
    "planning",
    "control",
    "recorder",
    "supervisor",
    "replay",
    "tool",
];

fn validate_processes(c: &Checker<'_>, s: &Scenario) -> Result<(), ScenarioError> {
    use crate::topics::{grantable, parse_relative};
    let vehicles = s.vehicles.len() as u32;
    let exists = |t: &crate::topics::RelativeTopic| match t.vehicle {
        Some(v) => v < vehicles,
        None => t
            .process
            .as_ref()
            .is_none_or(|n| s.processes.iter().any(|p| &p.name == n && p.lockstep)),
    };
    for (i, p) in s.processes.iter().enumerate() {
        let at = |f: &'static str| [N("process"), I(i), N(f)];
        let ok_name = !p.name.is_empty()
            && p.name.len() <= 32
            && p.name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-');
        if !ok_name {
            return Err(c.fail(&at("name"), "must be 1–32 characters of [a-z0-9_-]"));
        }
        if RESERVED_NAMES.contains(&p.name.as_str()) {
            return Err(c.fail(
                &at("name"),
                format!("`{}` is the name of a built-in process", p.name),
            ));
        }
        if s.processes[..i].iter().any(|q| q.name == p.name) {
            return Err(c.fail(&at("name"), format!("duplicate process `{}`", p.name)));
        }
        if p.command.trim().is_empty() {
            return Err(c.fail(&at("command"), "must not be empty"));
        }
        for (j, t) in p.subscribe.iter().enumerate() {
            let path = [N("process"), I(i), N("subscribe"), I(j)];
            match parse_relative(t) {
                Some(r) if exists(&r) => {}
                _ => {
                    return Err(c.fail(
                        &path,
                        format!("no topic `{t}` in this scenario ({vehicles} vehicle(s))"),
                    ))
                }
            }
        }
        for (j, t) in p.publish.iter().enumerate() {
            let path = [N("process"), I(i), N("publish"), I(j)];
            let Some(r) = parse_relative(t).filter(|r| exists(r)) else {
                return Err(c.fail(
                    &path,
                    format!("no topic `{t}` in this scenario ({vehicles} vehicle(s))"),
                ));
            };
            if !grantable(r.kind) {
                return Err(c.fail(
                    &path,
                    format!(
                        "`{t}` cannot be granted: only a vehicle's perception, reference, \
                         command and the event topics can"
                    ),
                ));
            }
            let handed_over = r.kind != crate::topics::TopicKind::Events;
            if handed_over && s.grants(t) > 1 {
                return Err(c.fail(
                    &path,
                    format!("`{t}` is granted to more than one process (it has one publisher)"),
                ));
            }
        }
        for k in p.env.keys() {
            if k.starts_with("AVIARY_") {
                return Err(c.fail(
                    &[N("process"), I(i), N("env")],
                    format!("`{k}`: AVIARY_* variables are set by the supervisor"),
                ));
            }
        }
    }
    Ok(())
}

/// Whether `p` lies inside obstacle `o` (analytic for primitives, ray parity for
/// meshes).
pub fn point_inside(o: &ObstacleConfig, p: [f64; 3]) -> bool {
    let d = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    match o {
        ObstacleConfig::Sphere { center, radius } => {
            let v = d(p, *center);
            v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < radius * radius
        }
        ObstacleConfig::Box {
            center,
            half_extents,
            yaw_deg,
        } => {
            let v = d(p, *center);
            let (s, co) = yaw_deg.to_radians().sin_cos();
            let x = co * v[0] + s * v[1];
            let y = -s * v[0] + co * v[1];
            x.abs() < half_extents[0] && y.abs() < half_extents[1] && v[2].abs() < half_extents[2]
        }
        ObstacleConfig::Cylinder {
            center,
            radius,
            half_height,
        } => {
            let v = d(p, *center);
            v[0] * v[0] + v[1] * v[1] < radius * radius && v[2].abs() < *half_height
        }
        ObstacleConfig::Ellipsoid {
            center,
            semi_axes,
            rotation_deg,
        } => crate::geometry::Ellipsoid::new(
            (*center).into(),
            (*semi_axes).into(),
            crate::geometry::rotation_from_rpy_deg(*rotation_deg),
        )
        .is_ok_and(|e| e.contains(&p.into())),
        ObstacleConfig::Mesh {
            vertices,
            triangles,
        } => {
            // Parity of crossings of a ray along a fixed irrational-ish direction.
            let dir = [0.577_215_664_9, 0.618_033_988_7, 0.527_864_045];
            let mut crossings = 0;
            for t in triangles {
                let (Some(a), Some(b), Some(cc)) = (
                    vertices.get(t[0] as usize),
                    vertices.get(t[1] as usize),
                    vertices.get(t[2] as usize),
                ) else {
                    continue;
                };
                if ray_hits_triangle(p, dir, *a, *b, *cc) {
                    crossings += 1;
                }
            }
            crossings % 2 == 1
        }
    }
}

/// Möller–Trumbore ray/triangle test (t > 0).
fn ray_hits_triangle(o: [f64; 3], d: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let cross = |x: [f64; 3], y: [f64; 3]| {
        [
            x[1] * y[2] - x[2] * y[1],
            x[2] * y[0] - x[0] * y[2],
            x[0] * y[1] - x[1] * y[0],
        ]
    };
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let e1 = sub(b, a);
    let e2 = sub(c, a);
    let h = cross(d, e2);
    let det = dot(e1, h);
    if det.abs() < 1e-12 {
        return false;
    }
    let inv = 1.0 / det;
    let s = sub(o, a);
    let u = inv * dot(s, h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = cross(s, e1);
    let v = inv * dot(d, q);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    inv * dot(e2, q) > 1e-12
}
