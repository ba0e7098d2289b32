//! `index.html`: the figures beside the run summary, one self-contained page (inline
//! CSS, relative image paths, no script, nothing fetched) that opens from disk.

use std::fmt::Write as _;
use std::path::Path;

use super::data::RunData;
use super::WrittenFigure;

/// HTML-escapes text.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Percent-encodes a relative file name for an attribute (our names are plain ASCII).
fn href(name: &str) -> String {
    name.bytes()
        .map(|b| match b {
            b'a'..=b'z' | b'A'..=b'Z' | b'0'..=b'9' | b'.' | b'-' | b'_' => (b as char).to_string(),
            b => format!("%{b:02X}"),
        })
        .collect()
}

fn num(v: f64, unit: &str) -> String {
    if v.is_finite() {
        format!("{v:.3} {unit}")
    } else if v > 0.0 {
        "∞".into()
    } else {
        "—".into()
    }
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#111;max-width:1300px}\
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:.25em .6em;text-align:left}\
th{background:#eee}td.n{text-align:right;font-variant-numeric:tabular-nums}\
.pass{color:#075;font-weight:bold}.fail{color:#b00;font-weight:bold}\
figure{margin:1.2em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#333;max-width:70em}";

/// The page.
pub fn page(
    run: &RunData,
    recording: &Path,
    figures: &[WrittenFigure],
    size: (u32, u32),
) -> String {
    let s = &run.summary;
    let failures = s.failures(&run.scenario);
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>Aviary report — {name}</title><style>{STYLE}</style></head><body>\n\
         <h1>Aviary report — {name}</h1>\n<p>{desc}</p>\n",
        name = esc(&run.scenario.name),
        desc = esc(&run.scenario.description),
    );
    let _ = writeln!(h, "<h2>Run</h2>\n<table>");
    let mut row = |k: &str, v: String| {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), v);
    };
    row("recording", esc(&recording.display().to_string()));
    for key in ["run", "seed", "scenario_path", "git", "started"] {
        if let Some(v) = run.meta.get(key) {
            row(key, esc(v));
        }
    }
    row("strategy", esc(&run.scenario.strategy.kind));
    row("sim time", num(run.end_s, "s"));
    let verdict = if failures.is_empty() {
        "<span class=\"pass\" id=\"verdict\">PASS</span>".to_string()
    } else {
        "<span class=\"fail\" id=\"verdict\">FAIL</span>".to_string()
    };
    row("success criteria", verdict);
    if let Some(rtf) = s.real_time_factor() {
        row("real-time factor", format!("{rtf:.2}"));
    }
    let _ = writeln!(h, "</table>");
    if !failures.is_empty() {
        let _ = writeln!(h, "<ul>");
        for f in &failures {
            let _ = writeln!(h, "<li class=\"fail\">{}</li>", esc(f));
        }
        let _ = writeln!(h, "</ul>");
    }

    let c = &run.scenario.success;
    let _ = writeln!(
        h,
        "<h2>Criteria and vehicles</h2>\n<p>goal reached within {} m{}; min clearance ≥ d_safe = {} m; {}</p>",
        c.goal_tolerance,
        if c.goal_reached {
            format!(" by {} s", c.max_mission_time_s)
        } else {
            " (not required)".into()
        },
        c.min_clearance,
        if c.no_collision { "no collision" } else { "collisions allowed" }
    );
    let _ = writeln!(
        h,
        "<table><tr><th>vehicle</th><th>goal reached</th><th>min clearance</th><th>collisions</th>\
         <th>final goal distance</th><th>path length</th><th>mode switches</th></tr>"
    );
    for v in &s.vehicles {
        let ok = v.min_clearance >= c.min_clearance;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n {}\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            esc(&v.name),
            v.goal_reached_s.map_or("no".to_string(), |t| num(t, "s")),
            if ok { "pass" } else { "fail" },
            num(v.min_clearance, "m"),
            v.collisions,
            num(v.final_goal_distance, "m"),
            num(v.path_length, "m"),
            v.mode_switches
        );
    }
    let _ = writeln!(h, "</table>");

    if let Some(w) = &s.swarm {
        swarm_table(&mut h, w, run);
    }

    if let Some(st) = s.stats {
        let frames = st.frames.max(1) as f64;
        let per = |ns: u64| format!("{:.1} µs", ns as f64 / frames / 1e3);
        let _ = writeln!(
            h,
            "<h2>Per-frame costs</h2>\n<table><tr><th>frames</th><th>wall</th><th>physics</th>\
             <th>camera</th><th>publish</th><th>wait</th><th>sync p50</th><th>sync p99</th></tr>\n\
             <tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{:.1} µs</td><td class=\"n\">{:.1} µs</td></tr></table>",
            st.frames,
            per(st.wall_ns),
            per(st.physics_ns),
            per(st.camera_ns),
            per(st.publish_ns),
            per(st.wait_ns),
            st.sync_p50_ns as f64 / 1e3,
            st.sync_p99_ns as f64 / 1e3,
        );
    }
    if !s.faults.is_empty() {
        let _ = writeln!(h, "<h2>Faults</h2>\n<ul>");
        for f in s.faults.iter().take(200) {
            let _ = writeln!(h, "<li>{}</li>", esc(f));
        }
        let _ = writeln!(h, "</ul>");
    }

    let _ = writeln!(h, "<h2>Figures</h2>");
    for f in figures {
        let Some(img) = f.svg.as_ref().or(f.png.as_ref()) else {
            continue;
        };
        let _ = write!(
            h,
            "<figure id=\"fig-{name}\"><img class=\"figure\" src=\"{src}\" width=\"{w}\" height=\"{hh}\" alt=\"{alt}\">\
             <figcaption><b>{alt}.</b> {cap}",
            name = esc(f.name),
            src = href(img),
            w = size.0,
            hh = size.1,
            alt = esc(&f.title),
            cap = esc(f.caption),
        );
        for (fmt, file) in [("SVG", &f.svg), ("PNG", &f.png)] {
            if let Some(file) = file {
                let _ = write!(h, " <a href=\"{}\">{fmt}</a>", href(file));
            }
        }
        let _ = writeln!(h, "</figcaption></figure>");
    }

    let _ = writeln!(
        h,
        "<h2>Channels</h2>\n<table><tr><th>channel</th><th>messages</th></tr>"
    );
    for (ch, n) in &s.channel_counts {
        let _ = writeln!(h, "<tr><td>{}</td><td class=\"n\">{n}</td></tr>", esc(ch));
    }
    let _ = writeln!(h, "</table>\n</body></html>");
    h
}

/// The swarm outcome (`SwarmSummary`, as `aviary run` judges it) beside
/// `[success.swarm]`.
fn swarm_table(h: &mut String, w: &crate::summary::SwarmSummary, run: &RunData) {
    let c = run.scenario.success.swarm.as_ref();
    let n = run.summary.vehicles.len();
    let judged = |ok: bool| if ok { "n pass" } else { "n fail" };
    let class = |ok: Option<bool>| ok.map_or("n", judged);
    let _ = writeln!(
        h,
        "<h2>Swarm</h2>\n<table id=\"swarm\"><tr><th>measure</th><th>value</th><th>criterion</th></tr>"
    );
    let mut row = |k: &str, ok: Option<bool>, v: String, crit: String| {
        let _ = writeln!(
            h,
            "<tr><th>{}</th><td class=\"{}\">{v}</td><td>{}</td></tr>",
            esc(k),
            class(ok),
            esc(&crit)
        );
    };
    row("frames", None, w.frames.to_string(), String::new());
    row(
        "minimum inter-agent distance",
        c.map(|c| w.min_distance >= c.min_separation),
        format!(
            "{} at t = {}",
            num(w.min_distance, "m"),
            num(w.min_distance_at_s, "s")
        ),
        c.map_or_else(String::new, |c| format!("≥ {} m", c.min_separation)),
    );
    row(
        "communication graph",
        c.filter(|c| c.connected).map(|_| w.always_connected),
        match w.disconnected_at_s {
            None => "connected at every frame".to_string(),
            Some(t) => format!("disconnected at t = {}", num(t, "s")),
        },
        c.filter(|c| c.connected)
            .map_or_else(String::new, |_| "connected".into()),
    );
    row(
        "minimum λ2",
        None,
        w.min_lambda2.map_or_else(
            || "not computed (over 200 agents)".to_string(),
            |l| format!("{l:.4} ({} frames)", w.lambda2_frames),
        ),
        String::new(),
    );
    row(
        "final formation error",
        c.map(|c| w.final_formation_error <= c.formation_tolerance),
        num(w.final_formation_error, "m"),
        c.map_or_else(String::new, |c| format!("≤ {} m", c.formation_tolerance)),
    );
    row(
        "final velocity spread",
        c.map(|c| w.final_velocity_spread <= c.velocity_tolerance),
        num(w.final_velocity_spread, "m/s"),
        c.map_or_else(String::new, |c| format!("≤ {} m/s", c.velocity_tolerance)),
    );
    row(
        "agents in G at the end",
        c.filter(|c| c.in_goal_at_end).map(|_| w.final_in_goal >= n),
        format!(
            "{} of {n} (farthest {} from q_G)",
            w.final_in_goal,
            num(w.final_max_goal_distance, "m")
        ),
        c.filter(|c| c.in_goal_at_end)
            .map_or_else(String::new, |_| "all".into()),
    );
    let _ = writeln!(h, "</table>");
}
