//! CarRacing's random track, as Gymnasium 1.4.0 builds it in `reset`
//! (`gymnasium/envs/box2d/car_racing.py`, `CarRacing._create_track`, with
//! `domain_randomize=False`, so the colours are fixed and draw nothing).
//!
//! Twelve noisy checkpoints around a circle are chased by a point that turns
//! at a bounded rate; from the path it draws, one lap between two crossings
//! of the start angle becomes the track, or the attempt fails and the next
//! one continues the same random stream. Hard turns get red/white kerbs.
//!
//! The port keeps Python's floating-point operations in Python's order (and
//! `f64::sin`/`cos`/`atan2` are the same libm as Python's `math` on Linux),
//! so for a seed it gives Gymnasium's points and polygons bit for bit:
//! `tests/carracing_track.rs` compares every `f64` with
//! `tests/python/carracing_tracks.py`.

use crate::env::Pcg64;
use std::f64::consts::PI;

/// World units per track unit.
pub(crate) const SCALE: f64 = 6.0;
/// Radius of the circle the track is morphed from.
pub(crate) const TRACK_RAD: f64 = 900.0 / SCALE;
/// Half-size of the playing field (leaving it ends the episode).
pub(crate) const PLAYFIELD: f64 = 2000.0 / SCALE;
/// Half-width of the road.
pub(crate) const TRACK_WIDTH: f64 = 40.0 / SCALE;
/// Side of one grass square of the background.
pub(crate) const GRASS_DIM: f64 = PLAYFIELD / 20.0;
/// Road colour (RGB, 0..255).
pub const ROAD_COLOR: [f64; 3] = [102.0, 102.0, 102.0];
/// Background colour.
pub const BG_COLOR: [f64; 3] = [102.0, 204.0, 102.0];
/// Grass-square colour.
pub const GRASS_COLOR: [f64; 3] = [102.0, 230.0, 102.0];

const CHECKPOINTS: usize = 12;
const TRACK_DETAIL_STEP: f64 = 21.0 / SCALE;
const TRACK_TURN_RATE: f64 = 0.31;
const BORDER: f64 = 8.0 / SCALE;
const BORDER_MIN_COUNT: usize = 4;
/// Steps of the centre-line walk before it gives up.
const MAX_STEPS: usize = 2500;

/// One centre-line point of the track: Python's `(alpha, beta, x, y)`, the
/// polar angle of the point, the heading angle of the road there, and the
/// position.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackPoint {
    /// Polar angle of the point around the origin.
    pub alpha: f64,
    /// Direction of the road's normal (the road runs along `beta + pi/2`).
    pub beta: f64,
    /// Position, x.
    pub x: f64,
    /// Position, y.
    pub y: f64,
}

/// What a road polygon is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolyKind {
    /// Road tile number `idx` (the index into [`Track::points`]).
    Tile {
        /// Tile index.
        idx: usize,
    },
    /// Red or white kerb beside the preceding tile.
    Border,
}

/// One polygon of Gymnasium's `road_poly`.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadPoly {
    /// Corners, in Gymnasium's order.
    pub vertices: [[f64; 2]; 4],
    /// RGB, 0..255.
    pub color: [f64; 3],
    /// Tile or kerb.
    pub kind: PolyKind,
}

/// A generated track.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Centre line, one point per tile (Gymnasium's `track`).
    pub points: Vec<TrackPoint>,
    /// Road polygons in Gymnasium's order: for each tile `i`, the tile, then
    /// its kerb if it has one (Gymnasium's `road_poly`).
    pub polys: Vec<RoadPoly>,
    /// Calls of `_create_track` until one succeeded (1 if the first did).
    pub attempts: usize,
}

impl Track {
    /// The track `reset(seed)` builds from `rng` (the env's `np_random`):
    /// attempts are repeated until one succeeds, each continuing the stream.
    #[must_use]
    pub fn generate(rng: &mut Pcg64) -> Track {
        let mut attempts = 0;
        loop {
            attempts += 1;
            if let Some(points) = try_points(rng) {
                let polys = polygons(&points, &borders(&points));
                return Track {
                    points,
                    polys,
                    attempts,
                };
            }
        }
    }

    /// Number of tiles, Python's `len(self.track)`.
    #[must_use]
    pub fn tiles(&self) -> usize {
        self.points.len()
    }
}

/// `(alpha, x, y)` of a checkpoint.
type Checkpoint = (f64, f64, f64);

/// Python's `2 * math.pi * c / CHECKPOINTS`, evaluated left to right.
fn checkpoint_angle(c: f64) -> f64 {
    2.0 * PI * c / CHECKPOINTS as f64
}

/// One attempt of `_create_track` up to the closed lap: `None` if it fails.
fn try_points(rng: &mut Pcg64) -> Option<Vec<TrackPoint>> {
    let checkpoints = checkpoints(rng);
    let line = centre_line(&checkpoints);
    cut_lap(&line)
}

/// The 12 checkpoints; every one draws an angle noise and a radius, but the
/// first and last are then pinned on the start line's circle.
fn checkpoints(rng: &mut Pcg64) -> [Checkpoint; CHECKPOINTS] {
    let mut out = [(0.0, 0.0, 0.0); CHECKPOINTS];
    for (c, slot) in out.iter_mut().enumerate() {
        let noise = rng.uniform(0.0, checkpoint_angle(1.0));
        let mut alpha = checkpoint_angle(c as f64) + noise;
        let mut rad = rng.uniform(TRACK_RAD / 3.0, TRACK_RAD);
        if c == 0 {
            alpha = 0.0;
            rad = 1.5 * TRACK_RAD;
        }
        if c == CHECKPOINTS - 1 {
            alpha = checkpoint_angle(c as f64);
            rad = 1.5 * TRACK_RAD;
        }
        *slot = (alpha, rad * alpha.cos(), rad * alpha.sin());
    }
    out
}

/// The angle a lap starts and ends at (`self.start_alpha`).
fn start_alpha() -> f64 {
    2.0 * PI * (-0.5) / CHECKPOINTS as f64
}

/// Walks from `(1.5 * TRACK_RAD, 0)` towards the checkpoints in turn, one
/// `TRACK_DETAIL_STEP` at a time, steering by at most `TRACK_TURN_RATE`,
/// until more than four laps or `MAX_STEPS` steps.
fn centre_line(checkpoints: &[Checkpoint; CHECKPOINTS]) -> Vec<TrackPoint> {
    let n = checkpoints.len();
    let (mut x, mut y, mut beta) = (1.5 * TRACK_RAD, 0.0_f64, 0.0_f64);
    let mut dest_i = 0usize;
    let mut laps = 0;
    let mut visited_other_side = false;
    let mut line = Vec::new();
    for _ in 0..MAX_STEPS {
        let mut alpha = y.atan2(x);
        if visited_other_side && alpha > 0.0 {
            laps += 1;
            visited_other_side = false;
        }
        if alpha < 0.0 {
            visited_other_side = true;
            alpha += 2.0 * PI;
        }

        // Next checkpoint ahead of `alpha`; past the last one, look a turn
        // back and search again.
        let (dest_x, dest_y) = loop {
            let found = loop {
                let (dest_alpha, dx, dy) = checkpoints[dest_i % n];
                if alpha <= dest_alpha {
                    break Some((dx, dy));
                }
                dest_i += 1;
                if dest_i.is_multiple_of(n) {
                    break None;
                }
            };
            match found {
                Some(d) => break d,
                None => alpha -= 2.0 * PI,
            }
        };

        let r1x = beta.cos();
        let r1y = beta.sin();
        let (p1x, p1y) = (-r1y, r1x);
        let dest_dx = dest_x - x;
        let dest_dy = dest_y - y;
        let mut proj = r1x * dest_dx + r1y * dest_dy;
        while beta - alpha > 1.5 * PI {
            beta -= 2.0 * PI;
        }
        while beta - alpha < -1.5 * PI {
            beta += 2.0 * PI;
        }
        let prev_beta = beta;
        proj *= SCALE;
        if proj > 0.3 {
            beta -= TRACK_TURN_RATE.min((0.001 * proj).abs());
        }
        if proj < -0.3 {
            beta += TRACK_TURN_RATE.min((0.001 * proj).abs());
        }
        x += p1x * TRACK_DETAIL_STEP;
        y += p1y * TRACK_DETAIL_STEP;
        line.push(TrackPoint {
            alpha,
            beta: prev_beta * 0.5 + beta * 0.5,
            x,
            y,
        });
        if laps > 4 {
            break;
        }
    }
    line
}

/// The last complete lap: from the second-to-last crossing of the start
/// angle to just before the last one, if there are two crossings and the
/// lap's ends meet within `TRACK_DETAIL_STEP` across the road.
fn cut_lap(line: &[TrackPoint]) -> Option<Vec<TrackPoint>> {
    let start = start_alpha();
    let crosses = |i: usize| line[i].alpha > start && line[i - 1].alpha <= start;
    let mut i = line.len();
    let mut i2 = None;
    let i1 = loop {
        i = i.checked_sub(1).filter(|&i| i > 0)?;
        if crosses(i) {
            if i2.is_none() {
                i2 = Some(i);
            } else {
                break i;
            }
        }
    };
    let lap = line[i1..i2? - 1].to_vec();

    let (first, last) = (lap.first()?, lap.last()?);
    let perp_x = first.beta.cos();
    let perp_y = first.beta.sin();
    let gap_x = perp_x * (first.x - last.x);
    let gap_y = perp_y * (first.y - last.y);
    let glue = (gap_x * gap_x + gap_y * gap_y).sqrt();
    if glue > TRACK_DETAIL_STEP {
        None
    } else {
        Some(lap)
    }
}

/// NumPy's `np.sign` of a float: 1, -1, +0 for either zero, NaN for NaN.
pub(crate) fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// Which tiles get a kerb: those ending `BORDER_MIN_COUNT` successive sharp
/// turns in one direction, widened to the `BORDER_MIN_COUNT - 1` tiles before
/// (indices wrap around the closed lap, as Python's negative indices do).
fn borders(lap: &[TrackPoint]) -> Vec<bool> {
    let n = lap.len();
    let back = |i: usize, k: usize| (i + n * BORDER_MIN_COUNT - k) % n;
    let mut border: Vec<bool> = (0..n)
        .map(|i| {
            let mut good = true;
            let mut oneside = 0.0;
            for neg in 0..BORDER_MIN_COUNT {
                let d = lap[back(i, neg)].beta - lap[back(i, neg + 1)].beta;
                good &= d.abs() > TRACK_TURN_RATE * 0.2;
                oneside += sign(d);
            }
            good && oneside.abs() == BORDER_MIN_COUNT as f64
        })
        .collect();
    // In place and in order, as in Python: a kerb spread to the lap's end
    // from tile 0 spreads again when the loop reaches those tiles.
    for i in 0..n {
        for neg in 0..BORDER_MIN_COUNT {
            let b = border[i];
            border[back(i, neg)] |= b;
        }
    }
    border
}

/// `(x + k * cos(beta), y + k * sin(beta))` for a point. With `k = -w` this
/// is bit-for-bit Python's `x - w * cos(beta)` (`a - b` is `a + (-b)` in
/// IEEE arithmetic).
fn offset(p: &TrackPoint, k: f64) -> [f64; 2] {
    [p.x + k * p.beta.cos(), p.y + k * p.beta.sin()]
}

/// Gymnasium's `road_poly`: tile `i` spans points `i - 1 .. i`, followed by
/// its kerb on the outer side of the turn when `border[i]`.
fn polygons(lap: &[TrackPoint], border: &[bool]) -> Vec<RoadPoly> {
    let n = lap.len();
    let mut polys = Vec::with_capacity(n + n / 2);
    for (i, &has_border) in border.iter().enumerate() {
        let p1 = &lap[i];
        let p2 = &lap[(i + n - 1) % n];
        let c = 0.01 * (i % 3) as f64 * 255.0;
        polys.push(RoadPoly {
            vertices: [
                offset(p1, -TRACK_WIDTH),
                offset(p1, TRACK_WIDTH),
                offset(p2, TRACK_WIDTH),
                offset(p2, -TRACK_WIDTH),
            ],
            color: ROAD_COLOR.map(|v| v + c),
            kind: PolyKind::Tile { idx: i },
        });
        if has_border {
            let side = sign(p2.beta - p1.beta);
            let inner = side * TRACK_WIDTH;
            let outer = side * (TRACK_WIDTH + BORDER);
            polys.push(RoadPoly {
                vertices: [
                    offset(p1, inner),
                    offset(p1, outer),
                    offset(p2, outer),
                    offset(p2, inner),
                ],
                color: if i % 2 == 0 {
                    [255.0, 255.0, 255.0]
                } else {
                    [255.0, 0.0, 0.0]
                },
                kind: PolyKind::Border,
            });
        }
    }
    polys
}
