//! Learning curves and final-return bar charts, as PNG and SVG.
//!
//! Per environment of an experiment, in `figures/<experiment>/`:
//!
//! - `<env>__learning_curve.{png,svg}`: x = env steps, y = eval return; one
//!   line per algorithm (mean over the seeds present at each evaluation
//!   step) with a shaded band of ± one std over seeds;
//! - `<env>__final_return.{png,svg}`: one bar per algorithm, the mean over
//!   seeds of each run's final return, with a ± one std error bar.
//!
//! Text is drawn with DejaVu Sans, bundled in `assets/fonts/` and registered
//! as the `sans-serif` family by [`register_bundled_font`], so no system font
//! is needed.

use super::aggregate::{algo_rank, Group};
use super::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// DejaVu Sans 2.37 (see `assets/fonts/README.md` for source and license).
pub static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font family every figure uses.
pub const FONT: &str = "sans-serif";

const SIZE: (u32, u32) = (900, 560);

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
        RGBColor(23, 190, 207),  // sac: cyan
        RGBColor(140, 86, 75),   // hi-td3: brown
        RGBColor(148, 103, 189), // td3: purple
        RGBColor(0, 128, 128),   // ddpg: teal
    ];
    let (rank, _) = algo_rank(algo);
    COLORS.get(rank).copied().unwrap_or(RGBColor(80, 80, 80))
}

/// Colours of one figure's lines, in the order of `algos`: each known
/// algorithm keeps its fixed colour ([`algo_color`]); other labels (spec
/// variants such as `dqn-from-pretrain`) take, in order, colours of a second
/// palette that no line of the figure uses yet, so no two lines share one.
pub fn figure_colors(algos: &[&str]) -> Vec<RGBColor> {
    const OTHERS: [RGBColor; 10] = [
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
pub fn draw_experiment(
    experiment: &str,
    groups: &[Group],
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut envs: Vec<&str> = groups.iter().map(|g| g.env.as_str()).collect();
    envs.dedup();
    let mut written = Vec::new();
    for env in envs {
        let members: Vec<&Group> = groups.iter().filter(|g| g.env == env).collect();
        let stem = file_stem(env);

        let title = format!("{env} ({experiment}): learning curves");
        let png = dir.join(format!("{stem}__learning_curve.png"));
        let svg = dir.join(format!("{stem}__learning_curve.svg"));
        draw_curves(
            BitMapBackend::new(&png, SIZE).into_drawing_area(),
            &title,
            &members,
        )
        .map_err(plot_err(&png))?;
        draw_curves(
            SVGBackend::new(&svg, SIZE).into_drawing_area(),
            &title,
            &members,
        )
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

fn draw_curves<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    groups: &[&Group],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let points = groups.iter().flat_map(|g| g.curve.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in points {
        x0 = x0.min(p.step as f64);
        x1 = x1.max(p.step as f64);
        y0 = y0.min(p.mean - p.std);
        y1 = y1.max(p.mean + p.std);
    }
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { padded(x0, x1) };
    let (y0, y1) = padded(y0, y1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("env steps")
        .y_desc("eval return (mean ± std over seeds)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .x_label_formatter(&|x| format_steps(*x))
        .draw()?;
    let colors = figure_colors(&groups.iter().map(|g| g.algo.as_str()).collect::<Vec<_>>());
    for (g, &color) in groups.iter().zip(&colors) {
        let upper = g.curve.iter().map(|p| (p.step as f64, p.mean + p.std));
        let lower = g
            .curve
            .iter()
            .rev()
            .map(|p| (p.step as f64, p.mean - p.std));
        chart.draw_series(std::iter::once(Polygon::new(
            upper.chain(lower).collect::<Vec<_>>(),
            color.mix(0.2).filled(),
        )))?;
        let line: Vec<(f64, f64)> = g.curve.iter().map(|p| (p.step as f64, p.mean)).collect();
        let seeds = g.runs.len();
        chart
            .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))?
            .label(format!(
                "{} ({} seed{})",
                g.algo,
                seeds,
                if seeds == 1 { "" } else { "s" }
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()?;
    root.present()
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

fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn draw_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    groups: &[&Group],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (mut y0, mut y1) = (0.0f64, 0.0f64);
    for g in groups {
        let (m, s) = (g.final_return.mean, g.final_return.std);
        if m.is_finite() {
            y0 = y0.min(m - s);
            y1 = y1.max(m + s);
        }
    }
    let (y0, y1) = padded(y0, y1);
    let names: Vec<String> = groups.iter().map(|g| g.algo.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(names.as_slice().into_segmented(), y0..y1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("algorithm")
        .y_desc("final return (mean ± std over seeds)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .x_labels(names.len().max(1))
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(name) | SegmentValue::Exact(name) => name.to_string(),
            SegmentValue::Last => String::new(),
        })
        .draw()?;
    let colors = figure_colors(&groups.iter().map(|g| g.algo.as_str()).collect::<Vec<_>>());
    for (i, g) in groups.iter().enumerate() {
        let (m, s) = (g.final_return.mean, g.final_return.std);
        if !m.is_finite() {
            continue;
        }
        let color = colors[i];
        // The bar spans its segment: from its left edge to the next
        // segment's left edge (or the axis end), less a 12-pixel margin.
        let right = names
            .get(i + 1)
            .map_or(SegmentValue::Last, SegmentValue::Exact);
        let mut bar = Rectangle::new(
            [(SegmentValue::Exact(&names[i]), 0.0), (right, m)],
            color.mix(0.8).filled(),
        );
        bar.set_margin(0, 0, 12, 12);
        chart.draw_series(std::iter::once(bar))?;
        // Error bar: a vertical line from m - s to m + s with 14-pixel caps
        // (drawn by hand: plotters' ErrorBar needs a feature we do not enable).
        let x = SegmentValue::CenterOf(&names[i]);
        let style = BLACK.stroke_width(2);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.clone(), m - s), (x.clone(), m + s)],
            style,
        )))?;
        chart.draw_series([m - s, m + s].into_iter().map(|y| {
            EmptyElement::at((x.clone(), y)) + PathElement::new(vec![(-7, 0), (7, 0)], style)
        }))?;
    }
    root.present()
}
