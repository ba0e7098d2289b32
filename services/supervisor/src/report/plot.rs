//! What a figure is, independent of how it is drawn: panels of tagged series,
//! threshold lines, filled shapes and markers. Figures build a [`Plot`]; the renderer
//! draws it to SVG and PNG (`render.rs`). Every element carries an `id` that the SVG
//! keeps (`data-series`), so tests and readers can find a series in the file.

/// RGB colour.
pub type Rgb = (u8, u8, u8);

/// A series' `(x, y)` points.
pub type Points = Vec<(f64, f64)>;

/// The palette (Okabe–Ito, colour-blind safe), by vehicle or series index.
pub const PALETTE: [Rgb; 7] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (120, 120, 120),
];

/// Colour of series `k`.
pub fn palette(k: usize) -> Rgb {
    PALETTE[k % PALETTE.len()]
}

/// Obstacle fill.
pub const OBSTACLE: Rgb = (150, 150, 150);
/// Threshold line colours: d₀, C, d_safe, V̄ / rate bounds.
pub const D0: Rgb = (0, 150, 60);
pub const C_LINE: Rgb = (230, 159, 0);
pub const D_SAFE: Rgb = (200, 30, 30);
pub const BOUND: Rgb = (200, 30, 30);

/// A figure: `rows × cols` panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<Panel>,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// One metre is as long on both axes (paths).
    pub equal_aspect: bool,
    /// Data lines; a non-finite point breaks a line into segments.
    pub lines: Vec<Line>,
    /// Horizontal threshold lines.
    pub hlines: Vec<HLine>,
    /// Filled polygons (obstacle cross-sections), drawn first.
    pub shapes: Vec<Shape>,
    /// Point markers, drawn last.
    pub markers: Vec<Marker>,
    /// Named y values (a mode timeline's modes); ticks elsewhere are not labelled.
    pub y_names: Vec<(f64, String)>,
    /// Text drawn where there is nothing to plot (e.g. "no reference topic").
    pub note: Option<String>,
}

/// A polyline series.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub id: String,
    /// Legend text (empty: not in the legend).
    pub label: String,
    pub color: Rgb,
    pub width: u32,
    pub points: Vec<(f64, f64)>,
}

/// A horizontal line at `y` across the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    pub id: String,
    pub label: String,
    pub color: Rgb,
    pub y: f64,
}

/// A filled closed polygon.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    pub id: String,
    pub color: Rgb,
    pub outline: Vec<(f64, f64)>,
}

/// How a marker looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerKind {
    /// Filled circle (start).
    Dot,
    /// Cross (goal).
    Cross,
    /// Filled triangle (mode switch).
    Triangle,
    /// Small filled circle and small cross (the starts and ends of a large swarm).
    SmallDot,
    SmallCross,
}

/// Markers of one kind and colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub id: String,
    pub label: String,
    pub color: Rgb,
    pub kind: MarkerKind,
    pub points: Vec<(f64, f64)>,
}

impl Panel {
    /// A panel with a title and axis labels.
    pub fn new(title: impl Into<String>, x: impl Into<String>, y: impl Into<String>) -> Panel {
        Panel {
            title: title.into(),
            x_label: x.into(),
            y_label: y.into(),
            ..Panel::default()
        }
    }

    pub fn line(
        &mut self,
        id: impl Into<String>,
        label: impl Into<String>,
        color: Rgb,
        points: Vec<(f64, f64)>,
    ) {
        self.lines.push(Line {
            id: id.into(),
            label: label.into(),
            color,
            width: 2,
            points,
        });
    }

    /// A threshold line, if the value is known and finite.
    pub fn hline(&mut self, id: &str, label: impl Into<String>, color: Rgb, y: Option<f64>) {
        if let Some(y) = y.filter(|y| y.is_finite()) {
            self.hlines.push(HLine {
                id: id.to_string(),
                label: label.into(),
                color,
                y,
            });
        }
    }

    /// The data ranges of everything in the panel, padded, never empty or non-finite.
    pub fn ranges(&self) -> (Range, Range) {
        let mut x = Extent::default();
        let mut y = Extent::default();
        let mut add = |p: &(f64, f64)| {
            x.add(p.0);
            y.add(p.1);
        };
        self.lines.iter().flat_map(|l| &l.points).for_each(&mut add);
        self.shapes
            .iter()
            .flat_map(|s| &s.outline)
            .for_each(&mut add);
        self.markers
            .iter()
            .flat_map(|m| &m.points)
            .for_each(&mut add);
        for h in &self.hlines {
            y.add(h.y);
        }
        for (v, _) in &self.y_names {
            y.add(v - 0.4);
            y.add(v + 0.4);
        }
        (x.range(), y.range())
    }
}

/// A plotting range `lo < hi`, both finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
}

impl Range {
    pub fn span(&self) -> f64 {
        self.hi - self.lo
    }

    /// Grows the range about its centre to `span` (if larger).
    pub fn widen_to(self, span: f64) -> Range {
        if !(span.is_finite() && span > self.span()) {
            return self;
        }
        let c = 0.5 * (self.lo + self.hi);
        Range {
            lo: c - 0.5 * span,
            hi: c + 0.5 * span,
        }
    }
}

/// Running min/max of finite values (values beyond ±1e12 are ignored as not plottable).
#[derive(Debug, Clone, Copy)]
pub struct Extent {
    lo: f64,
    hi: f64,
}

impl Default for Extent {
    fn default() -> Self {
        Extent {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

/// Largest magnitude plotted.
pub const MAX_ABS: f64 = 1e12;

impl Extent {
    pub fn add(&mut self, v: f64) {
        if v.is_finite() && v.abs() <= MAX_ABS {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    /// Padded by 5 % (at least 0.5 for a single value); `[0, 1]` when empty.
    pub fn range(&self) -> Range {
        if self.lo > self.hi {
            return Range { lo: 0.0, hi: 1.0 };
        }
        let span = self.hi - self.lo;
        let pad = if span > 1e-9 * self.hi.abs().max(1.0) {
            0.05 * span
        } else {
            0.5 * self.hi.abs().max(1.0)
        };
        Range {
            lo: self.lo - pad,
            hi: self.hi + pad,
        }
    }
}

/// Splits a series at non-finite (or unplottably large) points into drawable runs.
pub fn segments(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    let ok = |p: &(f64, f64)| {
        p.0.is_finite() && p.1.is_finite() && p.0.abs() <= MAX_ABS && p.1.abs() <= MAX_ABS
    };
    points.split(|p| !ok(p)).filter(|s| !s.is_empty()).collect()
}

/// Step series of a piecewise-constant signal: `(t, v)` samples to points that hold
/// each value until the next sample.
pub fn steps(samples: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut end = None;
    for (t, v) in samples {
        if let Some(&(_, last)) = out.last() {
            if last != v {
                out.push((t, last));
            }
        }
        if out.last().map(|p| p.1) != Some(v) {
            out.push((t, v));
        }
        end = Some(t);
    }
    // Hold the last value to the last sample.
    if let (Some(t), Some(&(t_last, v))) = (end, out.last()) {
        if t > t_last {
            out.push((t, v));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_survive_empty_constant_and_non_finite_data() {
        let mut p = Panel::new("t", "x", "y");
        assert_eq!(
            p.ranges(),
            (Range { lo: 0.0, hi: 1.0 }, Range { lo: 0.0, hi: 1.0 })
        );
        p.line(
            "a",
            "",
            (0, 0, 0),
            vec![(f64::NAN, 1.0), (2.0, f64::INFINITY), (3.0, 3.0)],
        );
        let (x, y) = p.ranges();
        for r in [x, y] {
            assert!(r.lo.is_finite() && r.hi.is_finite() && r.lo < r.hi, "{r:?}");
            assert!(r.lo < 3.0 && r.hi > 3.0);
        }
        p.line("b", "", (0, 0, 0), vec![(1e300, -1e300)]);
        let (x, _) = p.ranges();
        assert!(x.hi < 10.0, "huge values are ignored: {x:?}");
    }

    #[test]
    fn segments_break_at_gaps_and_steps_hold_values() {
        let pts = [
            (0.0, 1.0),
            (1.0, f64::INFINITY),
            (2.0, 2.0),
            (3.0, 2.5),
            (4.0, f64::NAN),
        ];
        let s = segments(&pts);
        assert_eq!(s, vec![&pts[0..1], &pts[2..4]]);
        let st = steps([(0.0, 1.0), (1.0, 1.0), (2.0, 2.0), (3.0, 2.0), (4.0, 1.0)]);
        assert_eq!(
            st,
            vec![(0.0, 1.0), (2.0, 1.0), (2.0, 2.0), (4.0, 2.0), (4.0, 1.0)]
        );
        assert_eq!(
            steps([(0.0, 1.0), (5.0, 1.0)]),
            vec![(0.0, 1.0), (5.0, 1.0)]
        );
    }
}
