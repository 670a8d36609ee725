//! The figures' common style: the bundled font, one fixed colour per
//! algorithm, sizes, grid colours and tick labels.

use super::aggregate::algo_rank;
use super::ReportError;
use plotters::prelude::*;
use std::path::PathBuf;

/// DejaVu Sans 2.37 (see `assets/fonts/README.md` for source and license).
pub static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font family every figure uses.
pub const FONT: &str = "sans-serif";

pub(super) const SIZE: (u32, u32) = (1100, 660);

/// Height of the caption line under a figure.
pub(super) const FOOT: u32 = 46;

/// Width of the legend strip right of a learning-curve figure's panels.
pub(super) const LEGEND_W: u32 = 230;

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

/// Least RGB distance between a figure's colours for spec variants and any
/// other colour of the figure.
pub const MIN_DISTANCE: f64 = 60.0;

/// Euclidean distance of two colours in RGB.
pub fn color_distance(a: RGBColor, b: RGBColor) -> f64 {
    let d = |x: u8, y: u8| (f64::from(x) - f64::from(y)).powi(2);
    (d(a.0, b.0) + d(a.1, b.1) + d(a.2, b.2)).sqrt()
}

/// Colours of one figure's lines, in the order of `algos`: each known
/// algorithm keeps its fixed colour ([`algo_color`]); other labels (spec
/// variants such as `dqn-from-pretrain`) take, in order, colours of a second
/// palette at least [`MIN_DISTANCE`] from every colour the figure uses
/// already, so no two lines look alike.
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
                .find(|c| used.iter().all(|u| color_distance(**c, *u) >= MIN_DISTANCE))
                .copied()
                .unwrap_or(RGBColor(80, 80, 80));
            used.push(c);
            c
        })
        .collect()
}

/// `lo..hi` widened by 5 % (or by 1 when empty or flat).
pub(super) fn padded(lo: f64, hi: f64) -> (f64, f64) {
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

pub(super) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Light major grid, lighter minor grid.
pub(super) const GRID: RGBColor = RGBColor(205, 205, 205);
pub(super) const MINOR_GRID: RGBColor = RGBColor(238, 238, 238);

/// Steps as `12k`, `1.5M`.
pub(super) fn format_steps(x: f64) -> String {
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
pub(super) fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}
