//! The hook for the forecast's calibration (predicted E\[T_alloc\] against the time
//! it really took), rendered from the `calibration` block of a WGC `summary.json`
//! when there is one. The block's exact fields belong to the calibration module;
//! this reads it loosely: every number in it goes in a table, and the first array
//! (at any depth, e.g. `recommendations.deciles`) whose entries have a predicted
//! and a realised value (`predicted`, `mean_predicted`, `predicted_mean`;
//! `realised`, `mean_realised`, and the like) becomes a reliability diagram.

use super::html::{esc, num};
use crate::plot::{LineChart, Series};

const PREDICTED: [&str; 3] = ["predicted", "mean_predicted", "predicted_mean"];
const REALISED: [&str; 9] = [
    "realised",
    "realized",
    "observed",
    "mean_realised",
    "mean_realized",
    "mean_observed",
    "realised_mean",
    "realized_mean",
    "observed_mean",
];

fn field(o: &serde_json::Map<String, serde_json::Value>, names: &[&str]) -> Option<f64> {
    names
        .iter()
        .find_map(|n| o.get(*n).and_then(|v| v.as_f64()))
}

/// The (predicted, realised) points of an array of bins, if it has any.
fn bins(v: &serde_json::Value) -> Option<Vec<(f64, f64)>> {
    let pts: Vec<(f64, f64)> = v
        .as_array()?
        .iter()
        .filter_map(|it| {
            let o = it.as_object()?;
            Some((field(o, &PREDICTED)?, field(o, &REALISED)?))
        })
        .collect();
    (!pts.is_empty()).then_some(pts)
}

/// The reliability points of the first array of bins in the block, at any depth.
fn reliability(block: &serde_json::Value) -> Option<(String, Vec<(f64, f64)>)> {
    let obj = block.as_object()?;
    for (name, v) in obj {
        if v.is_array() {
            if let Some(pts) = bins(v) {
                return Some((name.clone(), pts));
            }
        } else if let Some(found) = reliability(v) {
            return Some(found);
        }
    }
    None
}

fn scalars(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                scalars(&key, x, out);
            }
        }
        serde_json::Value::Number(n) => out.push((prefix.to_string(), num(n.as_f64(), 3))),
        serde_json::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        serde_json::Value::Bool(b) => out.push((prefix.to_string(), b.to_string())),
        _ => {}
    }
}

/// The calibration section's body: the block rendered, or why there is none.
pub fn calibration_section(summary: &serde_json::Value, strategy: &str) -> String {
    let Some(block) = summary.get("calibration").filter(|b| !b.is_null()) else {
        // WGC and its variants (`wgc-paper`) forecast a time to allocation.
        return if strategy.starts_with("wgc") {
            "<p class=\"na\" id=\"calibration-status\">Calibration not available for this run: \
its summary.json has no <code>calibration</code> block.</p>\n"
                .into()
        } else {
            format!(
                "<p class=\"na\" id=\"calibration-status\">Calibration not available for this strategy \
({}): only WGC predicts a time to allocation.</p>\n",
                esc(strategy)
            )
        };
    };
    let mut s = String::from(
        "<p id=\"calibration-status\">From summary.json's <code>calibration</code> block.</p>\n",
    );
    let mut rows = Vec::new();
    scalars("", block, &mut rows);
    if !rows.is_empty() {
        s.push_str("<table><tr><th class=\"l\">calibration</th><th>value</th></tr>\n");
        for (k, v) in rows {
            s.push_str(&format!(
                "<tr><td class=\"l\">{}</td><td data-key=\"calibration.{}\">{}</td></tr>\n",
                esc(&k),
                esc(&k),
                esc(&v)
            ));
        }
        s.push_str("</table>\n");
    }
    // `wgc`'s two sets of deciles, the reported (recalibrated) and the model's own,
    // side by side; any other block, its first set of bins.
    let mut sets: Vec<(String, Vec<(f64, f64)>)> = [
        ("reported", "/recommendations/deciles"),
        ("model", "/model/deciles"),
    ]
    .into_iter()
    .filter_map(|(label, at)| {
        let pts = bins(block.pointer(at)?)?;
        Some((format!("{label}: deciles"), pts))
    })
    .collect();
    if sets.is_empty() {
        sets.extend(reliability(block).map(|(name, pts)| (format!("{name} bins"), pts)));
    }
    if !sets.is_empty() {
        let mut c = LineChart::new(
            "Reliability: predicted against realised time to allocation",
            "predicted E[T_alloc] (s)",
            "realised time to allocation (s)",
        );
        c.markers = true;
        c.label_ends = true;
        c.width = 580.0;
        c.height = 380.0;
        let hi = sets
            .iter()
            .flat_map(|(_, pts)| pts)
            .fold(0.0f64, |m, p| m.max(p.0).max(p.1));
        for (name, pts) in sets {
            c.series.push(Series::new(name, pts));
        }
        let mut eq = Series::new("perfect", vec![(0.0, 0.0), (hi, hi)]);
        eq.dashed = true;
        c.series.push(eq);
        s.push_str(&c.to_svg());
    }
    s
}
