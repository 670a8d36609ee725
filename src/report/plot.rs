//! Learning curves and final-return bar charts, as PNG and SVG.
//!
//! Per environment of an experiment, in `figures/<experiment>/`:
//!
//! - `<env>__learning_curve.{png,svg}` ([`super::curves`]): x = env steps, y = eval return; per
//!   algorithm a thin line per seed under the mean over the seeds present at
//!   each evaluation step (a dot per evaluation), with a band of the 95%
//!   bootstrap interval of that mean, clipped to the task's possible returns
//!   ([`super::ranges`]); a mean curve equal to an earlier one at every step
//!   is drawn dashed and named so in the legend, which sits beside the
//!   panels; runs whose budget is under a third of the longest go to a
//!   second panel on the left, and warm-started runs are shifted right by
//!   their source's steps; the paper's cell of an algorithm, where it has
//!   one, is a cross with a bar (its mean ± its printed ±) at the run's
//!   budget; a caption says what is drawn;
//! - `<env>__final_return.{png,svg}`: per algorithm the mean final return
//!   over seeds (a thick stroke), each seed a point, the 95% bootstrap
//!   interval of the mean as a whisker, and the paper's cell as a cross.
//!
//! Text is drawn with DejaVu Sans, bundled in `assets/fonts/` and registered
//! as the `sans-serif` family by [`super::style::register_bundled_font`], so
//! no system font is needed.

use super::aggregate::Group;
use super::curves::Curves;
use super::paper_values::lookup;
use super::ranges::return_range;
use super::stats;
use super::style::{figure_colors, padded, trim, DrawResult, FONT, FOOT, GRID, MINOR_GRID, SIZE};
use super::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A file-name-safe version of an env id.
pub fn file_stem(env: &str) -> String {
    env.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> ReportError + '_ {
    move |e| ReportError::Plot {
        path: path.to_path_buf(),
        msg: e.to_string(),
    }
}

/// Draws `curves` as `<name>.png` and `<name>.svg` in `dir`.
fn draw_curves(curves: &Curves, dir: &Path, name: &str) -> Result<[PathBuf; 2], ReportError> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let size = curves.size();
    curves
        .draw(BitMapBackend::new(&png, size).into_drawing_area())
        .map_err(plot_err(&png))?;
    curves
        .draw(SVGBackend::new(&svg, size).into_drawing_area())
        .map_err(plot_err(&svg))?;
    Ok([png, svg])
}

/// Draws both figures of every environment; returns the files written.
/// `shift` gives, per run label, the steps its runs start after (the
/// budget of the run they are warm-started from).
pub fn draw_experiment(
    experiment: &str,
    groups: &[Group],
    shift: &BTreeMap<String, u64>,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut envs: Vec<&str> = groups.iter().map(|g| g.env.as_str()).collect();
    envs.dedup();
    let mut written = Vec::new();
    for env in envs {
        let members: Vec<&Group> = groups.iter().filter(|g| g.env == env).collect();
        let stem = file_stem(env);
        let offsets: Vec<u64> = members
            .iter()
            .map(|g| shift.get(&g.algo).copied().unwrap_or(0))
            .collect();
        let curves = Curves {
            title: format!("{env} ({experiment}): learning curves"),
            groups: &members,
            offsets: &offsets,
            paper: true,
        };
        written.extend(draw_curves(
            &curves,
            dir,
            &format!("{stem}__learning_curve"),
        )?);
        // A run label beside an outside implementation's `sb3-<label>`
        // (experiments/sb3-check): the two alone, without the paper's
        // cells (its budgets are not the paper's).
        for (i, g) in members.iter().enumerate() {
            let outside = format!("sb3-{}", g.algo);
            if let Some(j) = members.iter().position(|o| o.algo == outside) {
                let pair = [members[i], members[j]];
                let curves = Curves {
                    title: format!("{env} ({experiment}): {} and {outside}", g.algo),
                    groups: &pair,
                    offsets: &[offsets[i], offsets[j]],
                    paper: false,
                };
                let name = format!("{stem}__{}_vs_{outside}", g.algo);
                written.extend(draw_curves(&curves, dir, &name)?);
            }
        }

        let title = format!("{env} ({experiment}): final return");
        let png = dir.join(format!("{stem}__final_return.png"));
        let svg = dir.join(format!("{stem}__final_return.svg"));
        draw_bars(
            BitMapBackend::new(&png, SIZE).into_drawing_area(),
            &title,
            &members,
        )
        .map_err(plot_err(&png))?;
        draw_bars(
            SVGBackend::new(&svg, SIZE).into_drawing_area(),
            &title,
            &members,
        )
        .map_err(plot_err(&svg))?;
        written.push(png);
        written.push(svg);
    }
    Ok(written)
}

fn draw_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    groups: &[&Group],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (body, foot) = root.split_vertically(SIZE.1 - FOOT);
    // Per group: the 95% bootstrap interval of the mean final return.
    let intervals: Vec<stats::Interval> = groups
        .iter()
        .map(|g| stats::mean_interval(&g.values(super::aggregate::Metric::Final, None)))
        .collect();
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (g, ci) in groups.iter().zip(&intervals) {
        let m = g.final_return.mean;
        if m.is_finite() {
            y0 = y0.min(m);
            y1 = y1.max(m);
        }
        if ci.is_finite() {
            y0 = y0.min(ci.lo);
            y1 = y1.max(ci.hi);
        }
        for r in &g.runs {
            if r.final_return.is_finite() {
                y0 = y0.min(r.final_return);
                y1 = y1.max(r.final_return);
            }
        }
        if let Some(c) = lookup(&g.env, &g.algo) {
            y0 = y0.min(c.mean);
            y1 = y1.max(c.mean);
        }
    }
    // Points and whiskers, not bars: a bar from an arbitrary axis minimum
    // would give its length no meaning.
    let (y0, y1) = padded(y0, y1);
    // n after each name, or once in the caption when every bar has the same.
    let same_n = groups
        .first()
        .map(|g| g.runs.len())
        .filter(|&n| groups.iter().all(|g| g.runs.len() == n));
    let names: Vec<String> = groups
        .iter()
        .map(|g| match same_n {
            Some(_) => g.algo.clone(),
            None => format!("{} ({})", g.algo, g.runs.len()),
        })
        .collect();
    let range = groups.first().and_then(|g| return_range(&g.env));
    let clip = |y: f64| range.map_or(y, |r| r.clip(y));
    let mut chart = ChartBuilder::on(&body)
        .caption(title, (FONT, 24))
        .margin(15)
        .x_label_area_size(60)
        .y_label_area_size(75)
        .build_cartesian_2d(names.as_slice().into_segmented(), y0..y1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .bold_line_style(GRID)
        .light_line_style(MINOR_GRID)
        .max_light_lines(1)
        .x_desc(if same_n.is_some() {
            "algorithm"
        } else {
            "algorithm (n seeds)"
        })
        .y_desc("final return")
        .label_style((FONT, if names.len() > 8 { 11 } else { 14 }))
        .axis_desc_style((FONT, 16))
        .x_labels(names.len().max(1))
        .y_label_formatter(&|y| trim(*y))
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(name) | SegmentValue::Exact(name) => name.to_string(),
            SegmentValue::Last => String::new(),
        })
        .draw()?;
    let colors = figure_colors(&groups.iter().map(|g| g.algo.as_str()).collect::<Vec<_>>());
    for (i, g) in groups.iter().enumerate() {
        let m = g.final_return.mean;
        if !m.is_finite() {
            continue;
        }
        let color = colors[i];
        let x = SegmentValue::CenterOf(&names[i]);
        // The mean: a thick 40-pixel stroke across the group's slot.
        chart.draw_series(std::iter::once(
            EmptyElement::at((x.clone(), m))
                + PathElement::new(vec![(-20, 0), (20, 0)], color.stroke_width(5)),
        ))?;
        // Each seed's final return, spread across the slot.
        let k = g.runs.len();
        chart.draw_series(
            g.runs
                .iter()
                .enumerate()
                .filter(|(_, r)| r.final_return.is_finite())
                .map(|(j, r)| {
                    let dx = if k > 1 {
                        (j as i32 * 40 / (k as i32 - 1)) - 20
                    } else {
                        0
                    };
                    EmptyElement::at((x.clone(), r.final_return))
                        + Circle::new((dx, 0), 3, color.mix(0.8).filled())
                }),
        )?;
        // The paper's cell, right of the slot's centre.
        if let Some(c) = lookup(&g.env, &g.algo) {
            chart.draw_series(std::iter::once(
                EmptyElement::at((x.clone(), c.mean))
                    + Cross::new((34, 0), 7, BLACK.stroke_width(2)),
            ))?;
        }
        // Whisker: the 95% bootstrap interval of the mean, with 14-pixel
        // caps (drawn by hand: plotters' ErrorBar needs a feature we do not
        // enable).
        let ci = intervals[i];
        if k >= 2 && ci.is_finite() {
            let style = BLACK.stroke_width(2);
            let (lo, hi) = (clip(ci.lo), clip(ci.hi));
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x.clone(), lo), (x.clone(), hi)],
                style,
            )))?;
            chart.draw_series([lo, hi].into_iter().map(|y| {
                EmptyElement::at((x.clone(), y)) + PathElement::new(vec![(-7, 0), (7, 0)], style)
            }))?;
        }
    }
    let clipped = if range.is_some_and(|r| r.min.is_some() || r.max.is_some()) {
        ", clipped to the possible returns"
    } else {
        ""
    };
    let n = same_n.map_or("n after each name".to_string(), |n| format!("n = {n} each"));
    let paper = if groups.iter().any(|g| lookup(&g.env, &g.algo).is_some()) {
        "; cross: the paper's cell"
    } else {
        ""
    };
    foot.draw(&Text::new(
        format!(
            "Thick stroke: mean final return over seeds ({n}); points: single seeds; whisker: 95% bootstrap interval of the mean{clipped}{paper}."
        ),
        (12, 12),
        (FONT, 14),
    ))?;
    root.present()
}
