//! Draws a [`Plot`] with plotters, to SVG and to PNG, the same way for both.
//!
//! Text is laid out with ab_glyph over DejaVu Sans (embedded by the `dejavu` crate; no
//! system fonts). Series are found again in the SVG by colour: before drawing, every
//! element of a plot gets a colour of its own (its nominal colour, nudged by a unit or
//! two per channel if another element already has it, which no eye can tell), and
//! [`tag_svg`] adds `class="series" data-series="<id>"` to every SVG element drawn in
//! an element's colour. Legend samples get colours of their own, so they are not
//! counted as data.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::plot::{segments, MarkerKind, Panel, Plot, Rgb};

/// Colours that the axes, grid and text use (never given to an element).
const RESERVED: [Rgb; 5] = [
    (255, 255, 255),
    (0, 0, 0),
    (225, 225, 225),
    (242, 242, 242),
    (60, 60, 60),
];
const GRID_BOLD: RGBColor = RGBColor(225, 225, 225);
const GRID_LIGHT: RGBColor = RGBColor(242, 242, 242);
const TEXT: RGBColor = RGBColor(0, 0, 0);
const NOTE: RGBColor = RGBColor(60, 60, 60);
const FONT: &str = "sans-serif";

/// Drawing a figure failed (the backend's message).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

fn draw_err<E: std::fmt::Display>(e: E) -> DrawError {
    DrawError(e.to_string())
}

/// Registers the embedded font under the family name the figures use (once).
pub fn register_fonts() -> Result<(), DrawError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(DrawError(
            "the embedded DejaVu Sans font does not load".into(),
        ))
    }
}

/// Colours of a plot's elements, unique per element, and what each one is.
#[derive(Debug, Clone, Default)]
pub struct Colors {
    /// `#RRGGBB` → element id.
    pub ids: BTreeMap<String, String>,
    /// Legend sample colour of each labelled element, by id.
    pub legend: BTreeMap<String, Rgb>,
}

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Gives every element of `plot` a colour no other element (nor the axes) has.
pub fn assign_colors(plot: &mut Plot) -> Colors {
    let mut used: BTreeSet<Rgb> = RESERVED.into_iter().collect();
    let mut colors = Colors::default();
    let mut unique = |c: Rgb| -> Rgb {
        const STEPS: [i16; 7] = [0, 1, -1, 2, -2, 3, -3];
        for db in STEPS {
            for dg in STEPS {
                for dr in STEPS {
                    let nudge = |v: u8, d: i16| (v as i16 + d).clamp(0, 255) as u8;
                    let n = (nudge(c.0, dr), nudge(c.1, dg), nudge(c.2, db));
                    if used.insert(n) {
                        return n;
                    }
                }
            }
        }
        c
    };
    for panel in &mut plot.panels {
        let mut tag = |id: &str, label: &str, c: &mut Rgb| {
            *c = unique(*c);
            colors.ids.entry(hex(*c)).or_insert_with(|| id.to_string());
            if !label.is_empty() {
                colors.legend.insert(id.to_string(), unique(*c));
            }
        };
        for s in &mut panel.shapes {
            tag(&s.id, "", &mut s.color);
        }
        for l in &mut panel.lines {
            tag(&l.id, &l.label, &mut l.color);
        }
        for h in &mut panel.hlines {
            tag(&h.id, &h.label, &mut h.color);
        }
        for m in &mut panel.markers {
            tag(&m.id, &m.label, &mut m.color);
        }
    }
    colors
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Draws `plot` on `root` (any plotters backend).
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &Plot,
    colors: &Colors,
) -> Result<(), DrawError> {
    register_fonts()?;
    root.fill(&WHITE).map_err(draw_err)?;
    let body = root
        .titled(
            &plot.title,
            (FONT, 22).into_font().style(FontStyle::Bold).color(&TEXT),
        )
        .map_err(draw_err)?;
    let cells = body.split_evenly((plot.rows.max(1), plot.cols.max(1)));
    for (area, panel) in cells.iter().zip(&plot.panels) {
        draw_panel(area, panel, colors)?;
    }
    root.present().map_err(draw_err)
}

/// Pixel sizes of a panel's furniture (for the equal-aspect ranges).
const MARGIN: u32 = 10;
const X_LABELS: u32 = 40;
const Y_LABELS: u32 = 64;
const CAPTION: u32 = 26;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    colors: &Colors,
) -> Result<(), DrawError> {
    let empty = panel.lines.is_empty()
        && panel.hlines.is_empty()
        && panel.shapes.is_empty()
        && panel.markers.is_empty();
    if empty {
        return draw_note_panel(area, panel);
    }
    let (mut x, mut y) = panel.ranges();
    // Named values (modes) need room for their names.
    let y_labels = if panel.y_names.is_empty() {
        Y_LABELS
    } else {
        2 * Y_LABELS
    };
    if panel.equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let pw = w.saturating_sub(y_labels + 2 * MARGIN).max(1) as f64;
        let ph = h.saturating_sub(X_LABELS + CAPTION + 2 * MARGIN).max(1) as f64;
        let scale = (x.span() / pw).max(y.span() / ph);
        x = x.widen_to(scale * pw);
        y = y.widen_to(scale * ph);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 16).into_font().color(&TEXT))
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(y_labels)
        .build_cartesian_2d(x.lo..x.hi, y.lo..y.hi)
        .map_err(draw_err)?;
    let names = &panel.y_names;
    let name_of = |v: &f64| -> String {
        if names.is_empty() {
            return format_tick(*v);
        }
        names
            .iter()
            .find(|(n, _)| (n - v).abs() < 1e-6)
            .map(|(_, s)| s.clone())
            .unwrap_or_default()
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .axis_style(TEXT)
        .label_style((FONT, 13).into_font().color(&TEXT))
        .axis_desc_style((FONT, 14).into_font().color(&TEXT))
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&name_of)
        .y_labels(if names.is_empty() {
            8
        } else {
            2 * names.len() + 3
        })
        .draw()
        .map_err(draw_err)?;

    let legend = |id: &str| rgb(colors.legend.get(id).copied().unwrap_or((128, 128, 128)));
    for s in &panel.shapes {
        let pts: Vec<(f64, f64)> = segments(&s.outline).concat();
        if pts.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts,
                    rgb(s.color).mix(0.55).filled(),
                )))
                .map_err(draw_err)?;
        }
    }
    for h in &panel.hlines {
        let style = rgb(h.color).stroke_width(2);
        let anno = chart
            .draw_series(DashedLineSeries::new(
                [(x.lo, h.y), (x.hi, h.y)],
                8,
                5,
                style,
            ))
            .map_err(draw_err)?;
        let c = legend(&h.id);
        anno.label(h.label.as_str()).legend(move |(px, py)| {
            PathElement::new(vec![(px, py), (px + 18, py)], c.stroke_width(2))
        });
    }
    for l in &panel.lines {
        let style = rgb(l.color).stroke_width(l.width);
        let mut labelled = l.label.is_empty();
        for seg in segments(&l.points) {
            let anno = chart
                .draw_series(LineSeries::new(seg.iter().copied(), style))
                .map_err(draw_err)?;
            if !labelled {
                labelled = true;
                let c = legend(&l.id);
                anno.label(l.label.as_str()).legend(move |(px, py)| {
                    PathElement::new(vec![(px, py), (px + 18, py)], c.stroke_width(2))
                });
            }
        }
    }
    for m in &panel.markers {
        let c = rgb(m.color);
        let pts: Vec<(f64, f64)> = segments(&m.points).concat();
        let anno = match m.kind {
            MarkerKind::Dot => {
                chart.draw_series(pts.iter().map(|p| Circle::new(*p, 6, c.filled())))
            }
            MarkerKind::Cross => {
                chart.draw_series(pts.iter().map(|p| Cross::new(*p, 7, c.stroke_width(3))))
            }
            MarkerKind::Triangle => {
                chart.draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 7, c.filled())))
            }
            MarkerKind::SmallDot => {
                chart.draw_series(pts.iter().map(|p| Circle::new(*p, 2, c.filled())))
            }
            MarkerKind::SmallCross => {
                chart.draw_series(pts.iter().map(|p| Cross::new(*p, 3, c.stroke_width(1))))
            }
        }
        .map_err(draw_err)?;
        if !m.label.is_empty() && !pts.is_empty() {
            let lc = legend(&m.id);
            let anno = anno.label(m.label.as_str());
            match m.kind {
                MarkerKind::Dot => {
                    anno.legend(move |(px, py)| Circle::new((px + 9, py), 5, lc.filled()));
                }
                MarkerKind::Cross => {
                    anno.legend(move |(px, py)| Cross::new((px + 9, py), 5, lc.stroke_width(2)));
                }
                MarkerKind::Triangle => {
                    anno.legend(move |(px, py)| TriangleMarker::new((px + 9, py), 6, lc.filled()));
                }
                MarkerKind::SmallDot => {
                    anno.legend(move |(px, py)| Circle::new((px + 9, py), 2, lc.filled()));
                }
                MarkerKind::SmallCross => {
                    anno.legend(move |(px, py)| Cross::new((px + 9, py), 3, lc.stroke_width(1)));
                }
            }
        }
    }
    let labelled = panel
        .lines
        .iter()
        .any(|l| !l.label.is_empty() && !segments(&l.points).is_empty())
        || panel.hlines.iter().any(|h| !h.label.is_empty())
        || panel
            .markers
            .iter()
            .any(|m| !m.label.is_empty() && !segments(&m.points).is_empty());
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(TEXT)
            .label_font((FONT, 13).into_font().color(&TEXT))
            .draw()
            .map_err(draw_err)?;
    }
    if let Some(note) = &panel.note {
        let (w, h) = area.dim_in_pixel();
        area.draw(&Text::new(
            note.clone(),
            (w as i32 / 3, h as i32 / 2),
            (FONT, 15).into_font().color(&NOTE),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// A panel of text only: its title, then its note line by line.
fn draw_note_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawError> {
    let title = (FONT, 16).into_font().color(&TEXT);
    area.draw(&Text::new(panel.title.clone(), (24, 14), title))
        .map_err(draw_err)?;
    let style = (FONT, 14).into_font().color(&NOTE);
    let lines = panel.note.as_deref().unwrap_or_default().lines();
    let (_, h) = area.dim_in_pixel();
    for (k, line) in lines.enumerate() {
        let y = 44 + 20 * k as i32;
        if y > h as i32 - 10 {
            break;
        }
        area.draw(&Text::new(line.to_string(), (24, y), style.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Tick text: short, no float noise.
fn format_tick(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Renders `plot` as SVG text, its elements tagged (see the module doc).
pub fn svg(plot: &Plot, colors: &Colors, size: (u32, u32)) -> Result<String, DrawError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        draw(&root, plot, colors)?;
    }
    Ok(tag_svg(&out, colors))
}

/// Renders `plot` as a PNG file at `path`.
pub fn png(plot: &Plot, colors: &Colors, size: (u32, u32), path: &Path) -> Result<(), DrawError> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    draw(&root, plot, colors)
}

/// Adds `class="series" data-series="<id>"` to each SVG element drawn in an element's
/// colour (plotters writes one element per line).
pub fn tag_svg(svg: &str, colors: &Colors) -> String {
    let mut out = String::with_capacity(svg.len() + svg.len() / 8);
    for line in svg.split_inclusive('\n') {
        let shape = ["<polyline ", "<polygon ", "<circle ", "<line ", "<rect "]
            .iter()
            .find(|t| line.starts_with(**t));
        let id = shape.and_then(|_| {
            ["stroke=\"", "fill=\""].iter().find_map(|attr| {
                let at = line.find(attr)? + attr.len();
                colors.ids.get(line.get(at..at + 7)?)
            })
        });
        match (shape, id) {
            (Some(tag), Some(id)) => {
                let name = &tag[..tag.len() - 1];
                out.push_str(name);
                out.push_str(" class=\"series\" data-series=\"");
                out.push_str(&escape_attr(id));
                out.push_str("\" ");
                out.push_str(&line[tag.len()..]);
            }
            _ => out.push_str(line),
        }
    }
    out
}

fn escape_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
}
