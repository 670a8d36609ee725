//! The learning-curve figure of one environment (see [`super::plot`] for
//! what it draws).
//!
//! Panels, left to right: runs whose budget is under a third of the
//! longest ("short budgets") before the rest; and, in a figure of more than
//! [`CROWDED`] series, each of those split by question: warm-started runs
//! apart from runs from scratch when there are both, else one panel per
//! algorithm family (a baseline with its HI variants and spec variants,
//! e.g. `dqn`, `hi-dqn-k5`, `dqn-from-pretrain`). All panels share one
//! y-range, so heights compare across panels. The y-range covers every mean,
//! band and paper cell and every single-seed value, unless the few most
//! extreme seed values would stretch it by more than a quarter beyond what
//! the rest need (the means, bands, paper cells and the 2nd to 98th
//! percentile of the seed values): then it ends a tenth beyond that, the
//! single-seed lines are drawn at its edge there, and the caption gives the
//! lowest and highest value cut.

use super::aggregate::{CurvePoint, Group};
use super::paper_values::{lookup, PaperCell};
use super::ranges::return_range;
use super::style::{
    figure_colors, format_steps, padded, trim, DrawResult, FONT, FOOT, GRID, LEGEND_W, MINOR_GRID,
    SIZE,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// More series than this in one figure split its panels by question.
pub const CROWDED: usize = 6;

/// Width of one panel when a figure has more than two.
const PANEL_W: u32 = 470;

/// The learning-curve figure of one env.
pub(super) struct Curves<'a> {
    pub title: String,
    pub groups: &'a [&'a Group],
    /// Per group: steps its curve is shifted right by.
    pub offsets: &'a [u64],
    /// Mark the paper's cell of each group at its budget.
    pub paper: bool,
}

/// The algorithm family of a run label: the longest non-HI algorithm name
/// that the label, without a leading `hi-`, equals or starts with followed
/// by `-` (`hi-dqn-k5` and `dqn-from-pretrain` are `dqn`); else the label.
pub fn family(label: &str) -> String {
    let bare = label.strip_prefix("hi-").unwrap_or(label);
    crate::agent::algorithms()
        .iter()
        .map(|a| a.name)
        .filter(|n| !n.starts_with("hi-"))
        .filter(|n| bare == *n || bare.starts_with(&format!("{n}-")))
        .max_by_key(|n| n.len())
        .unwrap_or(bare)
        .to_string()
}

/// A y-range and what it cut off of the single-seed lines.
struct YRange {
    lo: f64,
    hi: f64,
    /// Lowest and highest single-seed value outside `lo..hi`, if any.
    cut: (Option<f64>, Option<f64>),
}

impl Curves<'_> {
    /// The paper's cell of `g`, when this figure marks them.
    fn paper_cell(&self, g: &Group) -> Option<&'static PaperCell> {
        if self.paper {
            lookup(&g.env, &g.algo)
        } else {
            None
        }
    }

    /// The panels, left to right: (caption, group indices).
    pub fn panels(&self) -> Vec<(String, Vec<usize>)> {
        let end = |i: usize| self.groups[i].budget() + self.offsets[i];
        let longest = (0..self.groups.len()).map(end).max().unwrap_or(0);
        let (short, long): (Vec<usize>, Vec<usize>) =
            (0..self.groups.len()).partition(|&i| end(i) * 3 < longest);
        let two_budgets = !short.is_empty();
        let mut out = Vec::new();
        for (budget, members) in [("short budgets", short), ("long budgets", long)] {
            if members.is_empty() {
                continue;
            }
            for (question, part) in self.by_question(members) {
                let caption = match (two_budgets, question.is_empty()) {
                    (false, _) => question,
                    (true, true) => budget.to_string(),
                    (true, false) => format!("{budget}: {question}"),
                };
                out.push((caption, part));
            }
        }
        out
    }

    /// `members` split by question when the figure is crowded.
    fn by_question(&self, members: Vec<usize>) -> Vec<(String, Vec<usize>)> {
        if self.groups.len() <= CROWDED {
            return vec![(String::new(), members)];
        }
        let (warm, scratch): (Vec<usize>, Vec<usize>) =
            members.iter().partition(|&&i| self.offsets[i] > 0);
        if !warm.is_empty() && !scratch.is_empty() {
            return vec![
                ("from scratch".to_string(), scratch),
                ("warm-started".to_string(), warm),
            ];
        }
        let mut families: Vec<(String, Vec<usize>)> = Vec::new();
        for i in members {
            let f = family(&self.groups[i].algo);
            match families.iter_mut().find(|(g, _)| *g == f) {
                Some((_, v)) => v.push(i),
                None => families.push((f, vec![i])),
            }
        }
        if families.len() == 1 {
            families[0].0.clear();
        } else {
            for (f, _) in &mut families {
                *f = format!("{f} family");
            }
        }
        families
    }

    /// Width of the panels' area.
    fn body_width(&self) -> u32 {
        let n = self.panels().len() as u32;
        (SIZE.0 - LEGEND_W).max(n * PANEL_W)
    }

    /// Height of the caption under the panels.
    fn foot(&self) -> u32 {
        let lines = self.caption(&self.y_range()).len() as u32;
        FOOT.max(6 + 20 * lines)
    }

    /// Width and height of the figure.
    pub fn size(&self) -> (u32, u32) {
        (self.body_width() + LEGEND_W, SIZE.1 - FOOT + self.foot())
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

    fn clip(&self, y: f64) -> f64 {
        let range = self.groups.first().and_then(|g| return_range(&g.env));
        range.map_or(y, |r| r.clip(y))
    }

    fn band(&self, p: &CurvePoint) -> Option<(f64, f64)> {
        (p.n >= 2 && p.mean_interval.is_finite())
            .then(|| (self.clip(p.mean_interval.lo), self.clip(p.mean_interval.hi)))
    }

    /// The y-range shared by every panel (see the module doc).
    fn y_range(&self) -> YRange {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for g in self.groups {
            for p in &g.curve {
                let (a, b) = self.band(p).unwrap_or((p.mean, p.mean));
                lo = lo.min(a.min(p.mean));
                hi = hi.max(b.max(p.mean));
            }
            if let Some(c) = self.paper_cell(g) {
                lo = lo.min(self.clip(c.mean - c.std));
                hi = hi.max(self.clip(c.mean + c.std));
            }
        }
        let mut seeds: Vec<f64> = self
            .groups
            .iter()
            .flat_map(|g| &g.runs)
            .flat_map(|r| r.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
            .collect();
        seeds.sort_by(f64::total_cmp);
        let mut cut = (None, None);
        if let (Some(&min), Some(&max)) = (seeds.first(), seeds.last()) {
            let q = |f: f64| seeds[((seeds.len() - 1) as f64 * f).round() as usize];
            let (rlo, rhi) = (lo.min(q(0.02)), hi.max(q(0.98)));
            let (flo, fhi) = (lo.min(min), hi.max(max));
            if fhi - flo <= 1.25 * (rhi - rlo) {
                (lo, hi) = (flo, fhi);
            } else {
                let margin = 0.1 * (rhi - rlo);
                (lo, hi) = ((rlo - margin).max(flo), (rhi + margin).min(fhi));
                cut = ((min < lo).then_some(min), (max > hi).then_some(max));
            }
        }
        let (lo, hi) = padded(lo, hi);
        YRange { lo, hi, cut }
    }

    pub fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, h) = self.size();
        root.fill(&WHITE)?;
        let (body, foot) = root.split_vertically(h - self.foot());
        let body = body.titled(&self.title, (FONT, 24))?;
        let (body, legend) = body.split_horizontally(w - LEGEND_W);
        let panels = self.panels();
        let colors = figure_colors(
            &self
                .groups
                .iter()
                .map(|g| g.algo.as_str())
                .collect::<Vec<_>>(),
        );
        let same = self.identical_to();
        let y = self.y_range();
        let short_w = (w - LEGEND_W) * 2 / 5;
        if panels.len() == 2 && panels[0].0 == "short budgets" {
            let (left, right) = body.split_horizontally(short_w);
            self.panel(&left, &panels[0], &colors, &same, &y)?;
            self.panel(&right, &panels[1], &colors, &same, &y)?;
        } else {
            let areas = body.split_evenly((1, panels.len()));
            for (area, p) in areas.iter().zip(&panels) {
                self.panel(area, p, &colors, &same, &y)?;
            }
        }
        self.legend(&legend, &colors, &same)?;
        for (k, line) in self.caption(&y).iter().enumerate() {
            foot.draw(&Text::new(
                line.as_str(),
                (12, 4 + 20 * k as i32),
                (FONT, 14),
            ))?;
        }
        root.present()
    }

    /// The caption under the panels, wrapped to the figure's width.
    fn caption(&self, y: &YRange) -> Vec<String> {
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
        let cut = match y.cut {
            (None, None) => String::new(),
            (lo, hi) => {
                let parts: Vec<String> = [("lowest", lo), ("highest", hi)]
                    .iter()
                    .filter_map(|(w, v)| v.map(|v| format!("{w} {}", trim(v))))
                    .collect();
                format!(
                    " Single seeds outside the y-range are drawn at its edge ({}).",
                    parts.join(", ")
                )
            }
        };
        let paper = if self.groups.iter().any(|g| self.paper_cell(g).is_some()) {
            " Cross with bar at a run's budget: the paper's cell (mean ± its printed ±)."
        } else {
            ""
        };
        let text = [
            format!("Thick line: mean over the seeds present at each step (n in the legend), a dot per evaluation; thin lines: single seeds; dashed: equal to an earlier line.{cut}"),
            format!("Band: 95% bootstrap interval of the mean over seeds{clip}{shifted}.{paper}"),
        ];
        let width = self.body_width() + LEGEND_W;
        let max_chars = ((width - 24) / 7) as usize;
        text.iter().flat_map(|t| wrap(t, max_chars)).collect()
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
            let label = format!("{} (n={})", g.algo, g.runs.len());
            area.draw(&Text::new(label, (42, y), (FONT, 14)))?;
            y += 20;
            if self.offsets[i] > 0 {
                let from = format!("from {}", format_steps(self.offsets[i] as f64));
                area.draw(&Text::new(from, (42, y), (FONT, 12)))?;
                y += 18;
            }
            if let Some(j) = same[i] {
                area.draw(&Text::new(
                    format!("= {} at every step", self.groups[j].algo),
                    (42, y),
                    (FONT, 12),
                ))?;
                y += 18;
            }
        }
        if self.groups.iter().any(|g| self.paper_cell(g).is_some()) {
            y += 6;
            area.draw(&Cross::new((22, y + 8), 7, BLACK.stroke_width(2)))?;
            area.draw(&Text::new("paper's cell", (42, y), (FONT, 14)))?;
        }
        Ok(())
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (label, members): &(String, Vec<usize>),
        colors: &[RGBColor],
        same: &[Option<usize>],
        y: &YRange,
    ) -> DrawResult<DB> {
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for &i in members {
            let off = self.offsets[i] as f64;
            for p in &self.groups[i].curve {
                x0 = x0.min(p.step as f64 + off);
                x1 = x1.max(p.step as f64 + off);
            }
        }
        // From 0, unless every run of the panel is warm-started.
        let x0 = if members.iter().any(|&i| self.offsets[i] == 0) {
            x0.min(0.0)
        } else {
            x0
        };
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { padded(x0, x1) };
        let mut chart = ChartBuilder::on(area)
            .caption(label, (FONT, 16))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y.lo..y.hi)?;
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
        // Single-seed values beyond the y-range are drawn at its edge.
        let inside = |v: f64| v.clamp(y.lo, y.hi);
        for &i in members {
            let (g, color, off) = (self.groups[i], colors[i], self.offsets[i] as f64);
            for r in &g.runs {
                let line: Vec<(f64, f64)> = r
                    .points
                    .iter()
                    .filter(|p| p.1.is_finite())
                    .map(|&(s, v)| (s as f64 + off, inside(v)))
                    .collect();
                chart.draw_series(LineSeries::new(line, color.mix(0.35).stroke_width(1)))?;
            }
            let banded: Vec<(f64, (f64, f64))> = g
                .curve
                .iter()
                .filter_map(|p| self.band(p).map(|b| (p.step as f64 + off, b)))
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
            if let Some(c) = self.paper_cell(g) {
                let x = g.budget() as f64 + off;
                let (lo, hi) = (self.clip(c.mean - c.std), self.clip(c.mean + c.std));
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

/// `text` in lines of at most `max` characters, broken at spaces.
fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split(' ') {
        let line = lines.last_mut().expect("one line at least");
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > max {
            lines.push(word.to_string());
        } else {
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::{family, wrap, Curves};
    use crate::report::aggregate::{group_runs, Group};
    use crate::report::load::{Point, Run};

    fn groups(labels: &[&str], budget: u64, low_seed: f64) -> Vec<Group> {
        let mut runs = Vec::new();
        for label in labels {
            for seed in 1..=10 {
                let v = |k: u64| k as f64 + seed as f64;
                let mut points: Vec<Point> = (0..=4)
                    .map(|k| Point {
                        step: k * budget / 4,
                        wall_s: k as f64,
                        eval_return_mean: v(k),
                    })
                    .collect();
                if seed == 3 {
                    points[2].eval_return_mean = low_seed;
                }
                runs.push(Run {
                    experiment: "e".into(),
                    env: "Env-v0".into(),
                    algo: label.to_string(),
                    seed,
                    path: format!("Env-v0__{label}__{seed}.csv").into(),
                    points,
                });
            }
        }
        group_runs(&runs)
    }

    fn panels(groups: &[Group], offsets: &[u64]) -> Vec<(String, Vec<String>)> {
        let refs: Vec<&Group> = groups.iter().collect();
        let c = Curves {
            title: String::new(),
            groups: &refs,
            offsets,
            paper: true,
        };
        c.panels()
            .into_iter()
            .map(|(cap, m)| (cap, m.iter().map(|&i| groups[i].algo.clone()).collect()))
            .collect()
    }

    #[test]
    fn a_crowded_figure_splits_by_family_and_a_small_one_does_not() {
        let labels = [
            "dqn",
            "ppo",
            "hi-dqn-k1",
            "hi-dqn-k2",
            "hi-dqn-k5",
            "hi-ppo-k1",
            "hi-ppo-k2",
        ];
        let g = groups(&labels, 100, 3.0);
        let p = panels(&g, &vec![0; g.len()]);
        assert_eq!(p.len(), 2, "{p:?}");
        assert_eq!(p[0].0, "dqn family");
        assert_eq!(p[1].0, "ppo family");
        assert!(p[0].1.iter().all(|l| family(l) == "dqn") && p[0].1.len() == 4);
        assert!(p[1].1.iter().all(|l| family(l) == "ppo") && p[1].1.len() == 3);
        let g = groups(&labels[..5], 100, 3.0);
        let p = panels(&g, &vec![0; g.len()]);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].0, "");
    }

    #[test]
    fn a_crowded_figure_with_warm_starts_splits_them_from_the_runs_from_scratch() {
        let labels = [
            "pretrain",
            "dqn",
            "hi-dqn",
            "hi-dqn-expert",
            "dqn-from-pretrain",
            "hi-dqn-from-pretrain",
            "hi-dqn-from-pretrain-expert",
        ];
        let g = groups(&labels, 100, 3.0);
        let offsets: Vec<u64> = g
            .iter()
            .map(|x| if x.algo.contains("from-") { 100 } else { 0 })
            .collect();
        let p = panels(&g, &offsets);
        assert_eq!(p.len(), 2, "{p:?}");
        assert_eq!(p[0].0, "from scratch");
        assert_eq!(p[1].0, "warm-started");
        assert!(p[1].1.iter().all(|l| l.contains("from-")) && p[1].1.len() == 3);
    }

    /// The y-range of two labels' curves whose seed 3 reads `low_seed` at
    /// the middle evaluation, and the caption's text.
    fn y_of(low_seed: f64) -> (f64, f64, (Option<f64>, Option<f64>), String) {
        let g = groups(&["dqn", "hi-dqn"], 100, low_seed);
        let refs: Vec<&Group> = g.iter().collect();
        let c = Curves {
            title: String::new(),
            groups: &refs,
            offsets: &[0, 0],
            paper: true,
        };
        let y = c.y_range();
        let caption = c.caption(&y).join(" ");
        (y.lo, y.hi, y.cut, caption)
    }

    #[test]
    fn a_far_single_seed_is_cut_off_and_named_but_a_near_one_widens_the_range() {
        let (lo, hi, cut, caption) = y_of(-1000.0);
        assert!(lo > -1000.0 && lo < 1.0, "{lo}");
        assert!(hi > 14.0, "every high seed inside: {hi}");
        assert_eq!(cut, (Some(-1000.0), None));
        assert!(caption.contains("lowest -1000"), "{caption}");
        let (lo, _, cut, caption) = y_of(0.0);
        assert_eq!(cut, (None, None));
        assert!(lo < 0.0, "the near seed is inside: {lo}");
        assert!(!caption.contains("edge"), "{caption}");
    }

    #[test]
    fn wrap_breaks_at_spaces_within_the_width() {
        assert_eq!(wrap("aa bb cc", 5), ["aa bb", "cc"]);
        assert_eq!(wrap("aa bb cc", 100), ["aa bb cc"]);
        assert_eq!(wrap("toolongword x", 4), ["toolongword", "x"]);
    }

    #[test]
    fn family_is_the_longest_baseline_the_label_names() {
        assert_eq!(family("hi-dqn-k5"), "dqn");
        assert_eq!(family("dqn-from-pretrain"), "dqn");
        assert_eq!(family("hi-ppo-constant"), "ppo");
        assert_eq!(family("dueling-dqn"), "dueling-dqn");
        assert_eq!(family("hi-sac"), "sac");
        assert_eq!(family("pretrain"), "pretrain");
    }
}
