//! The report's section of gait-lab tables: the spatio-temporal parameters per cycle, their mean +- SD and the
//! sagittal deviation of each joint from the normative mean.
//!
//! **In:** the capture's [`Tables`] ([`crate::analysis::cycles`]). **Out:** HTML text (the same numbers as
//! `spatiotemporal.csv` and `summary.csv`).

use std::fmt::Write as _;

use crate::analysis::cycles::{Spatiotemporal, Tables};
use crate::analysis::events::Side;

fn cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.decimals$}"))
}

/// Decimals shown per column of [`Spatiotemporal::COLUMNS`].
const DECIMALS: [usize; 8] = [2, 2, 2, 1, 2, 1, 1, 1];

/// The section, `<section id="tables">`.
pub fn section(t: &Tables) -> String {
    let mut h =
        String::from("<section id=\"tables\"><h2>Spatio-temporal parameters and deviation</h2>");
    if t.cycles.is_empty() {
        h.push_str("<p class=\"note\">No whole gait cycle was captured, so there is nothing to tabulate.</p></section>\n");
        return h;
    }
    h.push_str("<p class=\"note\">One row per leg and cycle (heel strike to the same foot's next), as in spatiotemporal.csv; lengths at the capture's metre scale (the walker's height). <b>Sagittal deviation</b>: the RMS difference between the cycle's curve and the normative mean over the 101 points of the cycle, degrees, per joint (the ankle after its constant image-plane offset is removed). It is a sagittal-only score, not the Gait Profile Score, which needs nine variables in three planes.</p>");
    h.push_str("<table><thead><tr><th>leg</th><th>cycle</th><th>frames</th>");
    for c in Spatiotemporal::COLUMNS {
        let _ = write!(h, "<th>{}</th>", c.replace('_', " "));
    }
    h.push_str(
        "<th>hip dev. (°)</th><th>knee dev. (°)</th><th>ankle dev. (°)</th></tr></thead><tbody>",
    );
    let mut count = [0usize; 2];
    for ((c, p), d) in t.cycles.iter().zip(&t.params).zip(&t.deviations) {
        let k = &mut count[usize::from(c.side == Side::Right)];
        *k += 1;
        let side = if c.side == Side::Left {
            "left"
        } else {
            "right"
        };
        let _ = write!(
            h,
            "<tr><td>{side}</td><td>{k}</td><td>{:.1}–{:.1}</td>",
            c.start, c.end
        );
        for (v, dec) in p.values().into_iter().zip(DECIMALS) {
            let _ = write!(h, "<td>{}</td>", cell(v, dec));
        }
        for v in d {
            let _ = write!(h, "<td>{v:.1}</td>");
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table><h3>Mean ± SD</h3><table><thead><tr><th>quantity</th><th>left</th><th>right</th><th>both</th></tr></thead><tbody>");
    let mut quantities: Vec<&str> = Vec::new();
    for r in &t.summary {
        if !quantities.contains(&r.quantity.as_str()) {
            quantities.push(&r.quantity);
        }
    }
    for q in quantities {
        let _ = write!(h, "<tr><td>{}</td>", q.replace('_', " "));
        for leg in ["left", "right", "both"] {
            match t.summary.iter().find(|r| r.leg == leg && r.quantity == q) {
                Some(r) => {
                    let _ = write!(h, "<td>{:.2} ± {:.2} (n = {})</td>", r.mean, r.sd, r.n);
                }
                None => h.push_str("<td>–</td>"),
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table></section>\n");
    h
}
