use std::fmt::Write;

use super::axis::{label, nice_ticks, svg_open, y_grid};
use super::{esc, PALETTE};

/// One named line, optionally with a symmetric error band (e.g. a 95% interval).
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Half-widths of an error bar at each point, drawn when present.
    pub errors: Option<Vec<f64>>,
    pub dashed: bool,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            errors: None,
            dashed: false,
        }
    }
}

/// A line chart with axes, round ticks and a legend.
#[derive(Debug, Clone)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub width: f64,
    pub height: f64,
    /// Draw markers at the points (for few points, e.g. fleet sizes).
    pub markers: bool,
    /// Start the y axis at zero.
    pub y_from_zero: bool,
    /// Name each line at its right end (in its colour) instead of a legend box, so
    /// lines are told apart without matching colours.
    pub label_ends: bool,
    /// Fixed y range (e.g. 0 to 1 for shares) instead of the data's.
    pub y_range: Option<(f64, f64)>,
}

impl LineChart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            width: 760.0,
            height: 440.0,
            markers: false,
            y_from_zero: true,
            label_ends: false,
            y_range: None,
        }
    }

    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let (ml, mr, mt, mb) = (70.0, 170.0, 40.0, 55.0);
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let xmin = pts().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let xmax = pts().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        let mut ymin = f64::INFINITY;
        let mut ymax = f64::NEG_INFINITY;
        for s in &self.series {
            for (i, p) in s.points.iter().enumerate() {
                let e = s
                    .errors
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .copied()
                    .unwrap_or(0.0);
                ymin = ymin.min(p.1 - e);
                ymax = ymax.max(p.1 + e);
            }
        }
        if self.y_from_zero && ymin > 0.0 {
            ymin = 0.0;
        }
        if let Some((lo, hi)) = self.y_range {
            (ymin, ymax) = (lo, hi);
        }
        let (xt, x0, x1) = nice_ticks(xmin, xmax, 6);
        let (yt, y0, y1) = nice_ticks(ymin, ymax, 5);
        let pw = w - ml - mr;
        let ph = h - mt - mb;
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| mt + ph - (y - y0) / (y1 - y0) * ph;

        let mut s = svg_open(w, h, ml + pw / 2.0, &self.title);
        y_grid(&mut s, &yt, sy, ml, pw);
        for &t in &xt {
            let x = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{mt}" x2="{x:.1}" y2="{:.1}" stroke="#f0f0f0"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                mt + ph,
                mt + ph + 18.0,
                label(t)
            );
        }
        let _ = writeln!(
            s,
            r##"<rect x="{ml}" y="{mt}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#444"/>
<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>
<text transform="translate(18,{:.1}) rotate(-90)" text-anchor="middle">{}</text>"##,
            ml + pw / 2.0,
            h - 12.0,
            esc(&self.x_label),
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        // End labels, pushed apart so that none overlaps the one above it.
        let mut ends: Vec<(f64, usize)> = self
            .series
            .iter()
            .enumerate()
            .filter_map(|(i, ser)| ser.points.last().map(|p| (sy(p.1), i)))
            .collect();
        ends.sort_by(|a, b| a.0.total_cmp(&b.0));
        for k in 1..ends.len() {
            if ends[k].0 < ends[k - 1].0 + 13.0 {
                ends[k].0 = ends[k - 1].0 + 13.0;
            }
        }
        for (i, ser) in self.series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            if let Some(errs) = &ser.errors {
                for (p, e) in ser.points.iter().zip(errs) {
                    let x = sx(p.0);
                    let _ = writeln!(
                        s,
                        r#"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="{c}" stroke-width="1.2"/>"#,
                        sy(p.1 - e),
                        sy(p.1 + e)
                    );
                }
            }
            let path: Vec<String> = ser
                .points
                .iter()
                .map(|p| format!("{:.1},{:.1}", sx(p.0), sy(p.1)))
                .collect();
            let dash = if ser.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{c}" stroke-width="2"{dash} points="{}"/>"#,
                path.join(" ")
            );
            if self.markers {
                for p in &ser.points {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{c}"/>"#,
                        sx(p.0),
                        sy(p.1)
                    );
                }
            }
            if self.label_ends {
                if let Some(&(y, _)) = ends.iter().find(|e| e.1 == i) {
                    let _ = writeln!(
                        s,
                        r#"<text x="{:.1}" y="{:.1}" fill="{c}" font-weight="bold">{}</text>"#,
                        ml + pw + 6.0,
                        y + 4.0,
                        esc(&ser.name)
                    );
                }
                continue;
            }
            let ly = mt + 10.0 + i as f64 * 20.0;
            let lx = ml + pw + 14.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#,
                lx + 22.0,
                lx + 28.0,
                ly + 4.0,
                esc(&ser.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_has_every_series_and_escapes_names() {
        let mut c = LineChart::new("Drivers <over> time", "t (s)", "drivers");
        c.series.push(Series::new(
            "idle & cruising",
            vec![(0.0, 10.0), (600.0, 4.0)],
        ));
        let mut b = Series::new("occupied", vec![(0.0, 0.0), (600.0, 6.0)]);
        b.errors = Some(vec![0.5, 1.0]);
        c.series.push(b);
        let svg = c.to_svg();
        assert!(svg.starts_with("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("idle &amp; cruising"));
        assert!(svg.contains("Drivers &lt;over&gt; time"));
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn empty_chart_is_still_valid_svg() {
        let svg = LineChart::new("t", "x", "y").to_svg();
        assert!(svg.contains("</svg>") && !svg.contains("NaN") && !svg.contains("inf"));
    }
}
