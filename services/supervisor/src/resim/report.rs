//! The result of a resim: per (vehicle, topic) counts ([`TopicStats`]), the divergent
//! outputs ([`Divergence`]) and the text `aviary resim` prints — its first line says
//! whether anything diverged and, if so, where first (frame, sim time, vehicle, topic,
//! field).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::PathBuf;

use super::field_diff::FieldDiff;
use super::inputs::OutputTopic;
use super::ResimService;

/// What went wrong with one output.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DivergenceKind {
    /// Both exist; these leaf fields differ.
    Fields(Vec<FieldDiff>),
    /// Recorded, but the node produced nothing for this frame.
    MissingInResim,
    /// Produced by the node, but not in the recording.
    ExtraInResim,
}

/// One divergent output.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub vehicle: u32,
    pub frame: u64,
    /// Sim time of the frame [ns].
    pub stamp_ns: u64,
    pub topic: OutputTopic,
    pub kind: DivergenceKind,
}

impl Divergence {
    /// Sim time [s].
    pub fn time_s(&self) -> f64 {
        self.stamp_ns as f64 * 1e-9
    }

    fn summary(&self) -> String {
        match &self.kind {
            DivergenceKind::Fields(f) => match f.split_first() {
                Some((first, [])) => first.to_string(),
                Some((first, rest)) => format!("{first} (+{} more field(s))", rest.len()),
                None => "differs".to_string(),
            },
            DivergenceKind::MissingInResim => "recorded, but the resim produced no output".into(),
            DivergenceKind::ExtraInResim => "produced by the resim, not in the recording".into(),
        }
    }
}

/// Counts of one output topic of one vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TopicStats {
    /// Outputs present in both.
    pub compared: u64,
    /// ... of which identical.
    pub identical: u64,
    /// ... of which divergent.
    pub divergent: u64,
    /// Recorded, not produced.
    pub missing: u64,
    /// Produced, not recorded (within the recording's span).
    pub extra: u64,
    /// Produced after the last recorded output of the vehicle (the recording ended
    /// first): not compared.
    pub after_end: u64,
    /// Recorded twice for the same frame (the first one is compared).
    pub duplicates: u64,
}

/// The result of a resim.
#[derive(Debug, Clone, PartialEq)]
pub struct ResimReport {
    pub file: PathBuf,
    pub service: ResimService,
    /// `[strategy] kind` of the planning node re-run (`None` for control).
    pub strategy: Option<String>,
    /// Run name of the recording (its metadata), if present.
    pub run: Option<String>,
    /// Seed of the recorded run (its metadata), if present.
    pub seed: Option<String>,
    /// Where the scenario came from (the recording or `--scenario`).
    pub scenario_origin: String,
    /// Overrides applied (`key=value`).
    pub overrides: Vec<String>,
    pub tolerance: f64,
    /// Input messages fed to the node.
    pub inputs: u64,
    /// Distinct (vehicle, frame) pairs with at least one output compared or unmatched.
    pub frames_compared: u64,
    /// Per (vehicle, topic).
    pub topics: BTreeMap<(u32, OutputTopic), TopicStats>,
    /// Divergent outputs in all (field differences, missing and extra).
    pub divergent_outputs: u64,
    /// The first divergence of each vehicle.
    pub first_per_vehicle: BTreeMap<u32, Divergence>,
    /// The first `max_report` divergences, in (frame, vehicle, topic) order.
    pub divergences: Vec<Divergence>,
}

impl ResimReport {
    /// No output differs, is missing or extra.
    pub fn identical(&self) -> bool {
        self.divergent_outputs == 0
    }

    /// Outputs present in both the recording and the resim.
    pub fn outputs_compared(&self) -> u64 {
        self.topics.values().map(|t| t.compared).sum()
    }

    /// Outputs compared and identical.
    pub fn outputs_identical(&self) -> u64 {
        self.topics.values().map(|t| t.identical).sum()
    }

    /// The earliest divergence (by frame, then vehicle, then topic).
    pub fn first_divergence(&self) -> Option<&Divergence> {
        self.first_per_vehicle
            .values()
            .min_by_key(|d| (d.frame, d.vehicle, d.topic))
    }
}

impl fmt::Display for ResimReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.first_divergence() {
            None => writeln!(
                f,
                "no divergence: {} frames, {} outputs identical",
                self.frames_compared,
                self.outputs_identical()
            )?,
            Some(d) => writeln!(
                f,
                "first divergence at frame {} (t = {:.3} s), {}, topic {}: {}",
                d.frame,
                d.time_s(),
                d.topic.subject(d.vehicle),
                d.topic.channel(d.vehicle),
                d.summary()
            )?,
        }
        writeln!(
            f,
            "  {} resim{} of {}{}: scenario {}, {} input messages, tolerance {}",
            self.service,
            match &self.strategy {
                Some(k) => format!(" ({k})"),
                None => String::new(),
            },
            self.file.display(),
            match (&self.run, &self.seed) {
                (Some(r), Some(s)) => format!(" (run `{r}`, seed {s})"),
                (Some(r), None) => format!(" (run `{r}`)"),
                (None, Some(s)) => format!(" (seed {s})"),
                (None, None) => String::new(),
            },
            self.scenario_origin,
            self.inputs,
            if self.tolerance == 0.0 {
                "0 (bit equality)".to_string()
            } else {
                format!("{:e} (max abs difference of float fields)", self.tolerance)
            }
        )?;
        for o in &self.overrides {
            writeln!(f, "  --set {o}")?;
        }
        for (label, s) in self.topic_lines() {
            write!(
                f,
                "  {label}: {} compared, {} identical, {} divergent, {} missing, {} extra",
                s.compared, s.identical, s.divergent, s.missing, s.extra
            )?;
            if s.after_end > 0 {
                write!(f, ", {} after the recording's end", s.after_end)?;
            }
            if s.duplicates > 0 {
                write!(f, ", {} recorded twice", s.duplicates)?;
            }
            writeln!(f)?;
        }
        if self.identical() {
            return Ok(());
        }
        writeln!(
            f,
            "{} divergent output(s); first of each vehicle and the first {} listed:",
            self.divergent_outputs,
            self.divergences.len()
        )?;
        let listed: BTreeSet<_> = self
            .divergences
            .iter()
            .map(|d| (d.frame, d.vehicle, d.topic))
            .collect();
        let extra_firsts: Vec<&Divergence> = self
            .first_per_vehicle
            .values()
            .filter(|d| !listed.contains(&(d.frame, d.vehicle, d.topic)))
            .collect();
        let shown = extra_firsts.len().min(MAX_EXTRA_FIRSTS);
        for d in extra_firsts[..shown]
            .iter()
            .copied()
            .chain(&self.divergences)
        {
            writeln!(
                f,
                "  frame {} (t = {:.3} s), {}, {}:",
                d.frame,
                d.time_s(),
                d.topic.subject(d.vehicle),
                d.topic.label(d.vehicle)
            )?;
            match &d.kind {
                DivergenceKind::Fields(fields) => {
                    for x in fields {
                        writeln!(f, "    {x}")?;
                    }
                }
                _ => writeln!(f, "    {}", d.summary())?,
            }
        }
        if shown < extra_firsts.len() {
            writeln!(
                f,
                "  ... and the first divergence of {} more vehicle(s) or agent(s)",
                extra_firsts.len() - shown
            )?;
        }
        Ok(())
    }
}

/// Most first divergences of vehicles (agents) beyond the listed ones printed.
const MAX_EXTRA_FIRSTS: usize = 20;

impl ResimReport {
    /// One line per (vehicle, topic); a swarm topic's agents summed on one line.
    fn topic_lines(&self) -> Vec<(String, TopicStats)> {
        let mut lines: Vec<(String, TopicStats)> = Vec::new();
        let mut swarm: BTreeMap<OutputTopic, (u32, TopicStats)> = BTreeMap::new();
        for ((v, t), s) in &self.topics {
            if !t.is_swarm() {
                lines.push((t.label(*v), *s));
                continue;
            }
            let (agents, sum) = swarm.entry(*t).or_default();
            *agents += 1;
            sum.compared += s.compared;
            sum.identical += s.identical;
            sum.divergent += s.divergent;
            sum.missing += s.missing;
            sum.extra += s.extra;
            sum.after_end += s.after_end;
            sum.duplicates += s.duplicates;
        }
        for (t, (agents, sum)) in swarm {
            lines.push((format!("{} ({agents} agents)", t.channel(0)), sum));
        }
        lines
    }
}

#[cfg(test)]
mod tests {
    use super::super::field_diff::tests::{diff, reference};
    use super::*;

    #[test]
    fn the_first_report_line_says_whether_anything_diverged() {
        let mut r = ResimReport {
            file: PathBuf::from("x.mcap"),
            service: ResimService::Planning,
            strategy: Some("reactive_ch5".into()),
            run: None,
            seed: None,
            scenario_origin: "x".into(),
            overrides: Vec::new(),
            tolerance: 0.0,
            inputs: 3,
            frames_compared: 2,
            topics: BTreeMap::from([(
                (0, OutputTopic::Reference),
                TopicStats {
                    compared: 2,
                    identical: 2,
                    ..Default::default()
                },
            )]),
            divergent_outputs: 0,
            first_per_vehicle: BTreeMap::new(),
            divergences: Vec::new(),
        };
        let text = r.to_string();
        assert!(
            text.starts_with(
                "no divergence: 2 frames, 2 outputs identical\n  planning resim (reactive_ch5) \
                 of x.mcap: scenario x, 3 input messages, tolerance 0 (bit equality)\n"
            ),
            "{text}"
        );
        let d = Divergence {
            vehicle: 0,
            frame: 10,
            stamp_ns: 10_000_000,
            topic: OutputTopic::Reference,
            kind: DivergenceKind::Fields(diff(
                &reference(),
                &{
                    let mut b = reference();
                    b.velocity[1] = 0.5301;
                    b
                },
                0.0,
            )),
        };
        r.divergent_outputs = 1;
        r.first_per_vehicle.insert(0, d.clone());
        r.divergences.push(d);
        let text = r.to_string();
        assert!(
            text.starts_with(
                "first divergence at frame 10 (t = 0.010 s), vehicle 0, topic /v0/reference: \
                 velocity[1]: recorded 0.5123 resim 0.5301"
            ),
            "{text}"
        );
    }
}
