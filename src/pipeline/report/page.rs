//! The report's page: `report.html`'s markup around its figures, the summary table an engineer
//! reads first and the tables of the mill's figures, the stages' times and the scene.

use super::{Figure, StageLine, X50Line};
use crate::plot::tick_label;
use std::fmt::Write as _;

/// `s` with the HTML special characters escaped.
pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number in at most four significant digits (the plots' tick formatter).
fn num(v: f64) -> String {
    tick_label(&v)
}

/// The figures an engineer reads first: power, specific energy, stress frequency and energy,
/// x50 at the start and the end, and how much of the rate came from outside the tables.
fn summary_table(
    mill: &serde_json::Value,
    product_mass_kg: Option<f64>,
    x50: &[X50Line],
    share_outside: f64,
) -> String {
    let mut rows: Vec<(&str, String)> = Vec::new();
    let f = |ptr: &str| mill.pointer(ptr).and_then(|v| v.as_f64());
    if let Some(p) = f("/power_w") {
        rows.push(("stirrer power (W)", num(p.abs())));
    }
    if let Some(m) = product_mass_kg {
        rows.push(("product solids in the mill (kg)", num(m)));
    }
    if let Some(e) = x50.last().and_then(|r| r.specific_energy_kj_kg) {
        rows.push(("specific energy at the end (kJ/kg)", num(e)));
    }
    if let Some(v) = f("/collisions_per_s") {
        rows.push(("bead-bead collisions per second", num(v)));
    }
    if let Some(v) = f("/stress_events_per_s") {
        rows.push((
            "bead-bead stress events per second (what the rates read)",
            num(v),
        ));
    }
    if let Some(v) = f("/stress_energy/mean_j") {
        rows.push(("mean bead-bead collision energy (J)", num(v)));
    }
    if let Some(v) = f("/stress_event_energy/mean_j") {
        rows.push(("mean bead-bead stress event energy (J)", num(v)));
    }
    if let Some(v) = f("/stress_event_energy/median_j") {
        rows.push(("median bead-bead stress event energy (J)", num(v)));
    }
    if let (Some(a), Some(b)) = (x50.first(), x50.last()) {
        rows.push((
            "x50 (um)",
            format!(
                "{} at t = 0 -> {} at t = {} s",
                num(a.x50_um),
                num(b.x50_um),
                num(b.t_s)
            ),
        ));
    }
    rows.push((
        "breakage rate from outside the tables (%)",
        num(100.0 * share_outside),
    ));
    let mut h = String::from("<h2>Summary</h2>\n<table class=\"summary\">\n");
    for (k, v) in rows {
        let _ = writeln!(
            h,
            "<tr><td style=\"text-align:left\">{}</td><td>{}</td></tr>",
            esc(k),
            esc(&v)
        );
    }
    h.push_str("</table>\n");
    h
}

/// The whole page of a run: scene, summary, warnings, x50 over time, figures, the mill's
/// figures, the tables used, the stages' times and the scene's text.
#[allow(clippy::too_many_arguments)]
pub(super) fn html(
    scene: &crate::pipeline::scene::Scene,
    figures: &[Figure],
    stages: &[StageLine],
    x50: &[X50Line],
    warnings: &[String],
    mill: &serde_json::Value,
    product_mass_kg: Option<f64>,
    tables_html: &str,
    share_outside: f64,
) -> String {
    let title = scene
        .file
        .title
        .clone()
        .unwrap_or_else(|| "comminute run".into());
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{t}</title><style>\
         body{{font-family:sans-serif;max-width:900px;margin:2em auto;color:#222}}\
         figure{{margin:1.5em 0}} figure svg{{width:100%;height:auto;border:1px solid #ddd}}\
         table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:2px 8px;\
         text-align:right}} pre{{background:#f6f6f6;padding:1em;overflow:auto}}\
         .warn{{color:#a40}}</style></head>\n<body>\n<h1>{t}</h1>\n",
        t = esc(&title)
    );
    let _ = writeln!(
        h,
        "<p>Scene: <code>{}</code>. Stages: tables &rarr; mill &rarr; rates &rarr; PBE &rarr; \
         report; each is cached by a hash of its inputs.</p>",
        esc(&scene.origin)
    );
    h.push_str(&summary_table(mill, product_mass_kg, x50, share_outside));
    h.push_str("<h2>Warnings</h2>\n");
    if warnings.is_empty() {
        h.push_str("<p>None.</p>\n");
    } else {
        h.push_str("<ul>\n");
        for w in warnings {
            let _ = writeln!(h, "<li class=\"warn\">{}</li>", esc(w));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2>Product size over time</h2>\n<p>Specific energy E<sub>m</sub> = P t / m<sub>P</sub>: stirrer power times grinding time over the mass of product solids in the mill.</p>\n<table><tr><th>t (s)</th><th>x10 (um)</th><th>x50 (um)</th><th>x90 (um)</th><th>E<sub>m</sub> (kJ/kg)</th></tr>\n");
    for r in x50 {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(r.t_s),
            num(r.x10_um),
            num(r.x50_um),
            num(r.x90_um),
            r.specific_energy_kj_kg
                .map(num)
                .unwrap_or_else(|| "-".into())
        );
    }
    h.push_str("</table>\n<h2>Plots</h2>\n");
    for f in figures {
        let _ = writeln!(
            h,
            "<figure class=\"plot\" id=\"plot-{}\">{}<figcaption>{}</figcaption></figure>",
            esc(&f.id),
            f.svg,
            esc(&f.caption)
        );
    }
    if let Some(obj) = mill.as_object() {
        h.push_str("<h2>Mill: every figure of its summary</h2>\n<table>\n");
        for (k, v) in obj {
            let shown = match v {
                serde_json::Value::Number(n) => n.as_f64().map(num),
                serde_json::Value::String(t) => Some(t.clone()),
                serde_json::Value::Bool(b) => Some(b.to_string()),
                _ => None,
            };
            if let Some(v) = shown {
                let _ = writeln!(
                    h,
                    "<tr><td style=\"text-align:left\">{}</td><td>{}</td></tr>",
                    esc(k),
                    esc(&v)
                );
            }
        }
        h.push_str("</table>\n");
    }
    h.push_str(tables_html);
    h.push_str("<h2>Run times per stage</h2>\n<table><tr><th>stage</th><th>computed in (s)</th><th>reused from cache in this run</th></tr>\n");
    for s in stages {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&s.name),
            num(s.computed_seconds),
            if s.cached { "yes" } else { "no" }
        );
    }
    h.push_str("</table>\n");
    let _ = writeln!(
        h,
        "<h2>Scene</h2>\n<pre>{}</pre>\n<p>Data: <code>x50.csv</code>, <code>psd.csv</code>, \
         <code>rates.csv</code>, <code>stress_energy.csv</code>, <code>stage_times.csv</code>, \
         <code>summary.json</code> beside this page; every stage's files under \
         <code>stages/</code>.</p>",
        esc(&scene.text)
    );
    // Marks each plot with its rendered size and line count, so a headless browser's DOM dump
    // shows that every plot was laid out (scripts/check_report.sh).
    h.push_str(
        "<script>(function(){var n=0;\
         document.querySelectorAll('figure.plot').forEach(function(f){var s=f.querySelector('svg');\
         if(!s)return;var r=s.getBoundingClientRect();f.dataset.renderedWidth=Math.round(r.width);\
         f.dataset.renderedHeight=Math.round(r.height);\
         f.dataset.lines=s.querySelectorAll('polyline,path').length;if(r.width>0&&r.height>0)n++;});\
         document.body.dataset.plotsRendered=n;})();</script>\n</body></html>\n",
    );
    h
}
