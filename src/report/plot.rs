//! Learning curves and final-return bar charts, as PNG and SVG.
//!
//! Per environment of an experiment, in `figures/<experiment>/`:
//!
//! - `<env>__learning_curve.{png,svg}`: x = env steps, y = eval return; per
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
//! as the `sans-serif` family by [`register_bundled_font`], so no system font
//! is needed.

use super::aggregate::{algo_rank, Group};
use super::paper_values::lookup;
use super::ranges::return_range;
use super::stats;
use super::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// DejaVu Sans 2.37 (see `assets/fonts/README.md` for source and license).
pub static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font family every figure uses.
pub const FONT: &str = "sans-serif";

const SIZE: (u32, u32) = (1100, 660);

/// Height of the caption line under a figure.
const FOOT: u32 = 46;

/// Width of the legend strip right of a learning-curve figure's panels.
const LEGEND_W: u32 = 230;

/// Registers the bundled font as [`FONT`]; safe to call more than once.
pub fn register_bundled_font() -> Result<(), ReportError> {
    plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).map_err(|_| {
        ReportError::Plot {
            path: PathBuf::from("assets/fonts/DejaVuSans.ttf"),
            msg: "the bundled font could not be parsed".into(),
        }
    })
}

/// A fixed, distinct colour per algorithm, so one algorithm looks the same
/// in every figure: warm hues for the HI variants, cool or grey ones for the
/// baselines.
pub fn algo_color(algo: &str) -> RGBColor {
    const COLORS: [RGBColor; 12] = [
        RGBColor(214, 39, 40),   // hi-dqn: red
        RGBColor(31, 119, 180),  // dqn: blue
        RGBColor(188, 189, 34),  // ddqn: olive
        RGBColor(127, 127, 127), // dueling-dqn: grey
        RGBColor(255, 127, 14),  // hi-ppo: orange
        RGBColor(44, 160, 44),   // ppo: green
        RGBColor(0, 0, 128),     // a2c: navy
        RGBColor(227, 119, 194), // hi-sac: pink
        RGBColor(0, 200, 200),   // sac: cyan
        RGBColor(120, 70, 0),    // hi-td3: brown
        RGBColor(118, 42, 200),  // td3: purple
        RGBColor(20, 20, 20),    // ddpg: black
    ];
    let (rank, _) = algo_rank(algo);
    COLORS.get(rank).copied().unwrap_or(RGBColor(80, 80, 80))
}

/// Colours of one figure's lines, in the order of `algos`: each known
/// algorithm keeps its fixed colour ([`algo_color`]); other labels (spec
/// variants such as `dqn-from-pretrain`) take, in order, colours of a second
/// palette that no line of the figure uses yet, so no two lines share one.
pub fn figure_colors(algos: &[&str]) -> Vec<RGBColor> {
    const OTHERS: [RGBColor; 20] = [
        RGBColor(80, 80, 80),
        RGBColor(128, 0, 0),
        RGBColor(0, 100, 0),
        RGBColor(75, 0, 130),
        RGBColor(230, 171, 2),
        RGBColor(102, 194, 165),
        RGBColor(166, 86, 40),
        RGBColor(231, 41, 138),
        RGBColor(0, 0, 0),
        RGBColor(117, 112, 179),
        RGBColor(31, 120, 180),
        RGBColor(178, 223, 138),
        RGBColor(251, 154, 153),
        RGBColor(253, 191, 111),
        RGBColor(202, 178, 214),
        RGBColor(177, 89, 40),
        RGBColor(0, 139, 139),
        RGBColor(154, 205, 50),
        RGBColor(255, 105, 180),
        RGBColor(70, 130, 180),
    ];
    let known = |a: &str| algo_rank(a).0 < 12;
    let mut used: Vec<RGBColor> = algos
        .iter()
        .filter(|a| known(a))
        .map(|a| algo_color(a))
        .collect();
    let mut next = OTHERS.iter().cycle();
    algos
        .iter()
        .map(|a| {
            if known(a) {
                return algo_color(a);
            }
            let c = next
                .by_ref()
                .take(OTHERS.len())
                .find(|c| !used.contains(c))
                .copied()
                .unwrap_or(RGBColor(80, 80, 80));
            used.push(c);
            c
        })
        .collect()
}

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
        };
        let png = dir.join(format!("{stem}__learning_curve.png"));
        let svg = dir.join(format!("{stem}__learning_curve.svg"));
        curves
            .draw(BitMapBackend::new(&png, SIZE).into_drawing_area())
            .map_err(plot_err(&png))?;
        curves
            .draw(SVGBackend::new(&svg, SIZE).into_drawing_area())
            .map_err(plot_err(&svg))?;
        written.push(png);
        written.push(svg);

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

/// `lo..hi` widened by 5 % (or by 1 when empty or flat).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(1.0) {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo - 0.05 * span, hi + 0.05 * span)
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Light major grid, lighter minor grid.
const GRID: RGBColor = RGBColor(205, 205, 205);
const MINOR_GRID: RGBColor = RGBColor(238, 238, 238);

/// The learning-curve figure of one env.
struct Curves<'a> {
    title: String,
    groups: &'a [&'a Group],
    /// Per group: steps its curve is shifted right by.
    offsets: &'a [u64],
}

impl Curves<'_> {
    /// Indices of the groups in the short-budget panel (budget under a
    /// third of the longest) and in the main one.
    fn panels(&self) -> (Vec<usize>, Vec<usize>) {
        let end = |i: usize| self.groups[i].budget() + self.offsets[i];
        let longest = (0..self.groups.len()).map(end).max().unwrap_or(0);
        (0..self.groups.len()).partition(|&i| end(i) * 3 < longest)
    }

    /// Per group: the earlier group whose mean curve it equals exactly
    /// (drawn dashed over it and named in the legend), if any.
    fn identical_to(&self) -> Vec<Option<usize>> {
        (0..self.groups.len())
            .map(|i| {
                (0..i).find(|&j| {
                    let (a, b) = (&self.groups[i].curve, &self.groups[j].curve);
                    self.offsets[i] == self.offsets[j]
                        && a.len() == b.len()
                        && a.iter()
                            .zip(b)
                            .all(|(p, q)| p.step == q.step && p.mean == q.mean)
                })
            })
            .collect()
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (body, foot) = root.split_vertically(SIZE.1 - FOOT);
        let body = body.titled(&self.title, (FONT, 24))?;
        let (body, legend) = body.split_horizontally(SIZE.0 - LEGEND_W);
        let (short, long) = self.panels();
        let colors = figure_colors(
            &self
                .groups
                .iter()
                .map(|g| g.algo.as_str())
                .collect::<Vec<_>>(),
        );
        let same = self.identical_to();
        if short.is_empty() {
            self.panel(&body, &long, &colors, &same, "")?;
        } else {
            let (left, right) = body.split_horizontally((SIZE.0 - LEGEND_W) * 2 / 5);
            self.panel(&left, &short, &colors, &same, "short budgets")?;
            self.panel(&right, &long, &colors, &same, "long budgets")?;
        }
        self.legend(&legend, &colors, &same)?;
        let range = self.groups.first().and_then(|g| return_range(&g.env));
        let clip = match range.and_then(|r| r.min.zip(r.max)) {
            Some((lo, hi)) => format!(
                ", clipped to the possible returns [{}, {}]",
                trim(lo),
                trim(hi)
            ),
            None => String::new(),
        };
        let shifted = if self.offsets.iter().any(|&o| o > 0) {
            "; warm-started runs start at their source's last step"
        } else {
            ""
        };
        foot.draw(&Text::new(
            "Thick line: mean over the seeds present at each step (n in the legend), a dot per evaluation; thin lines: single seeds; dashed: equal to an earlier line."
                .to_string(),
            (12, 4),
            (FONT, 14),
        ))?;
        let paper = if self
            .groups
            .iter()
            .any(|g| lookup(&g.env, &g.algo).is_some())
        {
            " Cross with bar at a run's budget: the paper's cell (mean ± its printed ±)."
        } else {
            ""
        };
        foot.draw(&Text::new(
            format!("Band: 95% bootstrap interval of the mean over seeds{clip}{shifted}.{paper}"),
            (12, 24),
            (FONT, 14),
        ))?;
        root.present()
    }

    /// The legend, beside the panels (never over the data).
    fn legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        colors: &[RGBColor],
        same: &[Option<usize>],
    ) -> DrawResult<DB> {
        let mut y = 60;
        for (i, g) in self.groups.iter().enumerate() {
            let color = colors[i];
            if same[i].is_some() {
                area.draw(&PathElement::new(
                    vec![(8, y + 8), (18, y + 8)],
                    color.stroke_width(3),
                ))?;
                area.draw(&PathElement::new(
                    vec![(26, y + 8), (36, y + 8)],
                    color.stroke_width(3),
                ))?;
            } else {
                area.draw(&PathElement::new(
                    vec![(8, y + 8), (36, y + 8)],
                    color.stroke_width(3),
                ))?;
            }
            let mut label = format!("{} (n={})", g.algo, g.runs.len());
            if self.offsets[i] > 0 {
                label.push_str(&format!(", from {}", format_steps(self.offsets[i] as f64)));
            }
            area.draw(&Text::new(label, (42, y), (FONT, 14)))?;
            y += 20;
            if let Some(j) = same[i] {
                area.draw(&Text::new(
                    format!("= {} at every step", self.groups[j].algo),
                    (42, y),
                    (FONT, 12),
                ))?;
                y += 18;
            }
        }
        if self
            .groups
            .iter()
            .any(|g| lookup(&g.env, &g.algo).is_some())
        {
            y += 6;
            area.draw(&Cross::new((22, y + 8), 7, BLACK.stroke_width(2)))?;
            area.draw(&Text::new("paper's cell", (42, y), (FONT, 14)))?;
        }
        Ok(())
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        members: &[usize],
        colors: &[RGBColor],
        same: &[Option<usize>],
        label: &str,
    ) -> DrawResult<DB> {
        let range = self.groups.first().and_then(|g| return_range(&g.env));
        let clip = |y: f64| range.map_or(y, |r| r.clip(y));
        let band = |p: &super::aggregate::CurvePoint| {
            (p.n >= 2 && p.mean_interval.is_finite())
                .then(|| (clip(p.mean_interval.lo), clip(p.mean_interval.hi)))
        };
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &i in members {
            let off = self.offsets[i] as f64;
            for p in &self.groups[i].curve {
                x0 = x0.min(p.step as f64 + off);
                x1 = x1.max(p.step as f64 + off);
                let (lo, hi) = band(p).unwrap_or((p.mean, p.mean));
                y0 = y0.min(lo);
                y1 = y1.max(hi);
            }
            for r in &self.groups[i].runs {
                for &(_, v) in &r.points {
                    if v.is_finite() {
                        y0 = y0.min(v);
                        y1 = y1.max(v);
                    }
                }
            }
            if let Some(c) = lookup(&self.groups[i].env, &self.groups[i].algo) {
                y0 = y0.min(clip(c.mean - c.std));
                y1 = y1.max(clip(c.mean + c.std));
            }
        }
        let x0 = x0.min(0.0);
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { padded(x0, x1) };
        let (y0, y1) = padded(y0, y1);
        let mut chart = ChartBuilder::on(area)
            .caption(label, (FONT, 16))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .bold_line_style(GRID)
            .light_line_style(MINOR_GRID)
            .max_light_lines(1)
            .x_desc("env steps")
            .y_desc("eval return")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_label_formatter(&|x| format_steps(*x))
            .y_label_formatter(&|y| trim(*y))
            .draw()?;
        for &i in members {
            let (g, color, off) = (self.groups[i], colors[i], self.offsets[i] as f64);
            for r in &g.runs {
                let line: Vec<(f64, f64)> = r
                    .points
                    .iter()
                    .filter(|p| p.1.is_finite())
                    .map(|&(s, v)| (s as f64 + off, v))
                    .collect();
                chart.draw_series(LineSeries::new(line, color.mix(0.35).stroke_width(1)))?;
            }
            let banded: Vec<(f64, (f64, f64))> = g
                .curve
                .iter()
                .filter_map(|p| band(p).map(|b| (p.step as f64 + off, b)))
                .collect();
            if !banded.is_empty() && same[i].is_none() {
                let upper = banded.iter().map(|&(x, (_, hi))| (x, hi));
                let lower = banded.iter().rev().map(|&(x, (lo, _))| (x, lo));
                chart.draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    color.mix(0.15).filled(),
                )))?;
            }
            let line: Vec<(f64, f64)> = g
                .curve
                .iter()
                .map(|p| (p.step as f64 + off, p.mean))
                .collect();
            if same[i].is_some() {
                chart.draw_series(DashedLineSeries::new(
                    line.clone(),
                    10,
                    8,
                    color.stroke_width(3),
                ))?;
            } else {
                chart.draw_series(LineSeries::new(line.clone(), color.stroke_width(3)))?;
            }
            // A dot at each evaluation, where they are few enough to see.
            if line.len() <= 60 {
                chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
            }
            // The paper's cell for this algorithm, at the run's budget.
            if let Some(c) = lookup(&g.env, &g.algo) {
                let x = g.budget() as f64 + off;
                let (lo, hi) = (clip(c.mean - c.std), clip(c.mean + c.std));
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x, lo), (x, hi)],
                    color.stroke_width(2),
                )))?;
                chart.draw_series(std::iter::once(Cross::new(
                    (x, c.mean),
                    9,
                    color.stroke_width(3),
                )))?;
            }
        }
        Ok(())
    }
}

/// Steps as `12k`, `1.5M`.
fn format_steps(x: f64) -> String {
    let a = x.abs();
    if a >= 1e6 {
        format!("{}M", trim(x / 1e6))
    } else if a >= 1e3 {
        format!("{}k", trim(x / 1e3))
    } else {
        trim(x)
    }
}

/// A tick value without trailing zeros (`500`, not `500.0`).
fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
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
