//! The 96x96 `state_pixels` observation of CarRacing-v3 (Gymnasium 1.4.0,
//! `gymnasium/envs/box2d/car_racing.py`: `_render`, `_render_road`,
//! `_render_indicators`, `_draw_colored_polygon`, `_create_image_array`;
//! `car_dynamics.py`: `Car.draw` without particles), drawn from plain data
//! ([`Scene`]), without pygame or Box2D.
//!
//! Gymnasium draws a 1000x800 pygame surface (background quad, grass squares
//! and road polygons with `gfxdraw.aapolygon` + `gfxdraw.filled_polygon`, the
//! car's fixtures with `pygame.draw.polygon`), flips it vertically, draws the
//! HUD (bars, reward text) and shrinks it with `pygame.transform.smoothscale`.
//! Here, in two parts:
//!
//! - **The view** (output rows 0..84, source rows 0..700). The surface is
//!   only sampled: [`SX`] x [`SY`] source pixels per output pixel, the rows
//!   of a pixel taking turns across so its samples sit in `SX * SY` distinct
//!   columns. Every polygon is scanned on the sample rows with the fill rule
//!   of the function that draws it (SDL_gfx `filledPolygonColorMT` for the
//!   road, pygame `draw_fillpoly` for the car), from the same integer
//!   vertices (Python's `int()` of the same f64 rotation, zoom and
//!   translation, of Box2D's f32 `b2Mul` for the car), into spans in
//!   painter's order. Each output row's sample rows are then painted in a
//!   small buffer and averaged, with smoothscale's truncations modelled
//!   (`VIEW_BIAS`). So a sample has exactly Gymnasium's colour, except
//!   where `aapolygon`'s antialiased outline (not drawn; about 0.05 of the
//!   mean difference) blends it, and a flat area comes out exact
//!   (smoothscale makes a flat `v` into `v - 2`); the difference is in
//!   pixels crossed by an edge.
//! - **The HUD** (output rows 84..96, source rows 700..800; source row 699
//!   weighs 28/16384 in output row 84, which smoothscale truncates away):
//!   the black bar, the bars and the text are axis-aligned, so each distinct
//!   source row is built from runs and put through smoothscale's own
//!   arithmetic (`filter_shrink_X_SSE` / `filter_shrink_Y_SSE`, pygame
//!   `src_c/scale_mmx64_gcc.c`, the filter pygame 2.6.1 uses on x86-64). The
//!   text, `f"{reward:04.0f}"` in pygame's default font (freesansbold.ttf,
//!   size 42, antialiased), is laid out from the glyph masks and kerning of
//!   `assets/car_racing/glyphs.txt` as SDL_ttf 2.20 does. These 12 rows are
//!   bit-exact.
//!
//! The grid, 4 x 2, was picked by measuring: against Gymnasium's frames of
//! `tests/carracing_render.rs` (reset, the zoom animation, driving on and
//! off the road, kerbs, a negative reward) the mean absolute difference per
//! value is 0.18 (max 72; 0.5% of values off by more than 8) in about 47 us
//! a frame once zoomed in (80 us during the first second's zoom, the whole
//! track in view), where 4 x 4 gives 0.11 in 74 us and 4 x 3 0.13 in 64 us.
//! That test asserts bounds a little above these (and a bit-exact HUD) on
//! frames dumped by `tests/python/carracing_frames.py`.

use super::text::{format_reward, Font, TEXT_H, TEXT_MAX_CHARS, TEXT_MAX_W};
use super::track::{GRASS_DIM, PLAYFIELD, SCALE};

/// Observation width (Gymnasium `STATE_W`).
pub const STATE_W: usize = 96;
/// Observation height (Gymnasium `STATE_H`).
pub const STATE_H: usize = 96;

/// A body's transform as Box2D stores it (`b2Transform`, f32): position and
/// rotation sine/cosine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// `transform.p.x`
    pub x: f32,
    /// `transform.p.y`
    pub y: f32,
    /// `transform.q.s`
    pub s: f32,
    /// `transform.q.c`
    pub c: f32,
}

/// The values the HUD shows (`_render_indicators`, and the reward text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hud {
    /// `|hull.linearVelocity|`, as Gymnasium computes it (f64 of the f32
    /// components).
    pub true_speed: f64,
    /// `wheels[i].omega`, in `Car.wheels` order.
    pub wheel_omega: [f64; 4],
    /// `wheels[0].joint.angle`.
    pub steer_angle: f64,
    /// `hull.angularVelocity`.
    pub angular_velocity: f64,
    /// `env.reward` when the frame is drawn (in `step`, before that step's
    /// -0.1 is subtracted).
    pub reward: f64,
}

/// Everything one frame depends on.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// `env.road_poly` in Gymnasium's order with the colours as they are now
    /// (tiles turn road grey when touched): vertices and float colours, to
    /// which the renderer applies Python's `int()`.
    pub polys: &'a [([[f64; 2]; 4], [f64; 3])],
    /// `env.bg_color` (truncated like `int()`).
    pub bg_color: [f64; 3],
    /// `env.grass_color` (truncated like `int()`).
    pub grass_color: [f64; 3],
    /// `hull.transform`.
    pub hull: Pose,
    /// `hull.angle` (the sweep angle).
    pub hull_angle: f32,
    /// `wheels[i].transform`, in `Car.wheels` order: front-left, front-right,
    /// rear-left, rear-right.
    pub wheels: [Pose; 4],
    /// `wheels[i].phase`.
    pub wheel_phase: [f64; 4],
    /// `env.t` (seconds; `reset`'s frame has 0.02).
    pub t: f64,
    /// The HUD's values.
    pub hud: Hud,
}

// ---- Gymnasium's constants (car_racing.py) ----
const WINDOW_W: i32 = 1000;
const WINDOW_H: i32 = 800;
const ZOOM: f64 = 2.7;

// ---- car_dynamics.py ----
/// `car_dynamics.SIZE`.
pub(crate) const SIZE: f64 = 0.02;
/// `WHEEL_R`, the wheel's half-length before `SIZE`.
pub(crate) const WHEEL_R: f64 = 27.0;
const WHEEL_W: f64 = 14.0;
/// `int(0.8 * 255)` of `hull.color = (0.8, 0.0, 0.0)`.
const HULL_COLOR: [u8; 3] = [204, 0, 0];
const WHEEL_COLOR: [u8; 3] = [0, 0, 0];
const WHEEL_WHITE: [u8; 3] = [77, 77, 77];

/// The hull's fixtures (`HULL_POLY1..4` times `SIZE`) as pybox2d's
/// `f.shape.vertices` returns them: f32, in the order `b2PolygonShape::Set`
/// leaves them (its convex hull, counter-clockwise).
pub const HULL_SHAPES: [&[[f32; 2]]; 4] = [
    &[[1.2, 2.2], [1.2, 2.6], [-1.2, 2.6], [-1.2, 2.2]],
    &[[0.4, 0.4], [0.3, 2.4], [-0.3, 2.4], [-0.4, 0.4]],
    &[
        [1.0, -0.8],
        [1.0, -0.2],
        [0.5, 0.4],
        [-0.5, 0.4],
        [-1.0, -0.2],
        [-1.0, -0.8],
        [-0.4, -1.8],
        [0.4, -1.8],
    ],
    &[[1.0, -2.4], [1.0, -1.8], [-1.0, -1.8], [-1.0, -2.4]],
];
/// A wheel's fixture (`WHEEL_POLY` times `SIZE`), as pybox2d returns it.
pub const WHEEL_SHAPE: [[f32; 2]; 4] = [[0.28, -0.54], [0.28, 0.54], [-0.28, 0.54], [-0.28, -0.54]];

// ---- The HUD (`_render_indicators`, with W, H = WINDOW_W, WINDOW_H) ----
/// `s = W / 40.0`
const IND_S: f64 = WINDOW_W as f64 / 40.0;
/// `h = H / 40.0`
const IND_H: f64 = WINDOW_H as f64 / 40.0;
/// First source row of the black bar, `H - 5 * h`.
const HUD_TOP: i32 = 700;
/// Output rows that only see the HUD: `HUD_TOP` is where smoothscale's
/// output row 84 starts (see the module doc).
const VIEW_ROWS: usize = 84;
/// `text_rect.center = (60, WINDOW_H - WINDOW_H * 2.5 / 40.0)`.
const TEXT_CENTER: (i32, i32) = (60, 750);

// ---- The sample grid ----
/// Samples per output pixel across (an output pixel spans 10.4 source
/// columns).
pub const SX: usize = 4;
/// Samples per output pixel down (8.33 source rows).
pub const SY: usize = 2;
// A band's column sums stay in `pack`'s 10-bit channels (SY <= 4), and a
// pixel's sums in `shrink_band`'s 12-bit blue (SX * SY <= 16).
const _: () = assert!(SY <= 4 && SX * SY <= 16);
/// What smoothscale's truncations take off the sum of a pixel's samples
/// (see `Renderer::shrink_band`): just over one sample's worth, the least
/// that keeps a flat `v` at `v - 2` (one or two more measured worse).
const VIEW_BIAS: u32 = (SX * SY) as u32 + 1;
const NX: usize = STATE_W * SX;
const NY: usize = VIEW_ROWS * SY;

// ---- smoothscale (SSE filter, 0x4000 = one source pixel) ----
/// `xspace = 0x4000 * srcwidth / dstwidth`
const XSPACE: i32 = 0x4000 * WINDOW_W / STATE_W as i32;
/// `xrecip = 0x40000000 / xspace`
const XRECIP: u32 = (0x4000_0000 / XSPACE) as u32;
const YSPACE: i32 = 0x4000 * WINDOW_H / STATE_H as i32;
const YRECIP: u32 = (0x4000_0000 / YSPACE) as u32;

/// A colour as a sample: three 10-bit channels, so up to 4 samples sum
/// without carries.
const fn pack(c: [u8; 3]) -> u32 {
    c[0] as u32 | (c[1] as u32) << 10 | (c[2] as u32) << 20
}

/// Python's `int()` of a colour component, as pygame receives it.
fn int_color(c: [f64; 3]) -> [u8; 3] {
    c.map(|v| (v.trunc() as i64).clamp(0, 255) as u8)
}

/// `pygame.math.Vector2.rotate_rad(angle)` as a (cos, sin) pair: the angle
/// reduced to [0, 2 pi), and exact 0/90/180/270 degrees within pygame's
/// epsilon 1e-6 (`_vector2_rotate_helper`, `src_c/math.c`).
fn rotation(angle: f64) -> (f64, f64) {
    const TWO_PI: f64 = 2.0 * std::f64::consts::PI;
    const EPS: f64 = 1e-6;
    let mut a = angle % TWO_PI;
    if a < 0.0 {
        a += TWO_PI;
    }
    if (a + EPS) % std::f64::consts::FRAC_PI_2 < 2.0 * EPS {
        match ((a + EPS) / std::f64::consts::FRAC_PI_2) as i32 {
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            3 => (0.0, -1.0),
            _ => (1.0, 0.0),
        }
    } else {
        (a.cos(), a.sin())
    }
}

/// World to (unflipped) surface coordinates, as `_render` sets them up.
#[derive(Debug, Clone, Copy)]
struct Camera {
    zoom: f64,
    cos: f64,
    sin: f64,
    tx: f64,
    ty: f64,
}

impl Camera {
    fn new(scene: &Scene) -> Self {
        let t = scene.t;
        // "Animating first second zoom."
        let zoom = 0.1 * SCALE * (1.0 - t).max(0.0) + ZOOM * SCALE * t.min(1.0);
        let (cos, sin) = rotation(-(scene.hull_angle as f64));
        let sx = -(scene.hull.x as f64) * zoom;
        let sy = -(scene.hull.y as f64) * zoom;
        let (rx, ry) = (cos * sx - sin * sy, sin * sx + cos * sy);
        Camera {
            zoom,
            cos,
            sin,
            tx: WINDOW_W as f64 / 2.0 + rx,
            ty: WINDOW_H as f64 / 4.0 + ry,
        }
    }

    /// `Vector2(p).rotate_rad(angle) * zoom + translation`.
    fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let rx = self.cos * x - self.sin * y;
        let ry = self.sin * x + self.cos * y;
        (rx * self.zoom + self.tx, ry * self.zoom + self.ty)
    }

    /// A polygon's vertices as gfxdraw takes them: `int()` then `Sint16`.
    fn gfx_vertices<const N: usize>(&self, pts: &[[f64; 2]; N]) -> ([i32; N], [i32; N]) {
        let (mut vx, mut vy) = ([0; N], [0; N]);
        for (i, p) in pts.iter().enumerate() {
            let (x, y) = self.apply(p[0], p[1]);
            vx[i] = x as i64 as i16 as i32;
            vy[i] = y as i64 as i16 as i32;
        }
        (vx, vy)
    }
}

/// Box2D's `b2Mul(T, v)` in f32.
fn b2_mul(t: &Pose, v: [f32; 2]) -> (f32, f32) {
    (
        (t.c * v[0] - t.s * v[1]) + t.x,
        (t.s * v[0] + t.c * v[1]) + t.y,
    )
}

/// The wheel's grey stripe in body coordinates (`Car.draw`), or `None` when
/// it is on the far side of the wheel.
fn stripe(phase: f64) -> Option<[[f32; 2]; 4]> {
    let (a1, a2) = (phase, phase + 1.2);
    let (s1, s2) = (a1.sin(), a2.sin());
    let (mut c1, mut c2) = (a1.cos(), a2.cos());
    if s1 > 0.0 && s2 > 0.0 {
        return None;
    }
    // np.sign
    let sign = |v: f64| {
        if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            v
        }
    };
    if s1 > 0.0 {
        c1 = sign(c1);
    }
    if s2 > 0.0 {
        c2 = sign(c2);
    }
    let w = (-WHEEL_W * SIZE) as f32;
    let e = (WHEEL_W * SIZE) as f32;
    let y1 = (WHEEL_R * c1 * SIZE) as f32;
    let y2 = (WHEEL_R * c2 * SIZE) as f32;
    Some([[w, y1], [e, y1], [e, y2], [w, y2]])
}

/// An axis-aligned HUD rectangle in final (flipped) source pixels,
/// inclusive bounds, as `pygame.draw.polygon` fills a 4-point rectangle.
#[derive(Debug, Clone, Copy, Default)]
struct Rect {
    x0: i32,
    x1: i32,
    y0: i32,
    y1: i32,
    color: [u8; 3],
}

impl Rect {
    /// The rectangle `pygame.draw.polygon` fills for corners `(xa, ya)`,
    /// `(xb, yb)` given as floats (`int()` truncates them).
    fn from_corners(xa: f64, ya: f64, xb: f64, yb: f64, color: [u8; 3]) -> Self {
        let (xa, xb, ya, yb) = (xa as i32, xb as i32, ya as i32, yb as i32);
        Rect {
            x0: xa.min(xb),
            x1: xa.max(xb),
            y0: ya.min(yb),
            y1: ya.max(yb),
            color,
        }
    }
}

/// The HUD's shapes in drawing order (`_render_indicators`).
fn hud_rects(hud: &Hud, out: &mut [Rect; 8]) -> usize {
    let (w, h) = (WINDOW_W as f64, WINDOW_H as f64);
    let (s, ih) = (IND_S, IND_H);
    out[0] = Rect::from_corners(0.0, h - 5.0 * ih, w, h, [0, 0, 0]);
    let mut n = 1;
    let vertical = |place: f64, val: f64, color| {
        Rect::from_corners(
            place * s,
            h - (ih + ih * val),
            (place + 1.0) * s,
            h - ih,
            color,
        )
    };
    let horiz = |place: f64, val: f64, color| {
        Rect::from_corners(
            place * s,
            h - 4.0 * ih,
            (place + val) * s,
            h - 2.0 * ih,
            color,
        )
    };
    // render_if_min: drawn when |value| > 1e-4.
    let mut push = |value: f64, r: Rect| {
        if value.abs() > 1e-4 {
            out[n] = r;
            n += 1;
        }
    };
    let v = hud.true_speed;
    push(v, vertical(5.0, 0.02 * v, [255, 255, 255]));
    let abs_colors = [[0, 0, 255], [0, 0, 255], [51, 0, 255], [51, 0, 255]];
    for (i, (&om, color)) in hud.wheel_omega.iter().zip(abs_colors).enumerate() {
        push(om, vertical(7.0 + i as f64, 0.01 * om, color));
    }
    let a = hud.steer_angle;
    push(a, horiz(20.0, -10.0 * a, [0, 255, 0]));
    let g = hud.angular_velocity;
    push(g, horiz(30.0, -0.8 * g, [255, 0, 0]));
    n
}

/// smoothscale's weight of source pixel `i` along one axis: `weight`
/// (of 0x4000) to output `out`, the rest (`0x4000 - weight`) to `out + 1`.
#[derive(Debug, Clone, Copy, Default)]
struct Tap {
    out: u16,
    weight: u16,
}

/// The taps of `filter_shrink_X_SSE` / `filter_shrink_Y_SSE` for `src`
/// pixels onto `dst`.
fn taps(src: i32, dst: i32) -> Vec<Tap> {
    let space = 0x4000 * src / dst;
    let mut counter = space;
    let mut out = 0u16;
    (0..src)
        .map(|_| {
            if counter > 0x4000 {
                counter -= 0x4000;
                Tap {
                    out,
                    weight: 0x4000,
                }
            } else {
                let tap = Tap {
                    out,
                    weight: counter as u16,
                };
                out += 1;
                counter += space - 0x4000;
                tap
            }
        })
        .collect()
}

/// `(p * 4 * w) >> 16`: smoothscale's weighted term (`pmulhuw` of `p << 2`).
fn term(p: u32, w: u32) -> u32 {
    (p * 4 * w) >> 16
}

/// SDL_gfx's span ends from a row's sorted 16.16 intersections: each pair
/// rounded inwards (`xa = ints[i] + 1`, `xb = ints[i + 1] - 1`, then
/// `(v >> 16) + ((v & 32768) >> 15)`), as `Sint16`.
fn gfx_round(v: i32) -> i32 {
    ((v >> 16) + ((v & 32768) >> 15)) as i16 as i32
}

/// Whether an integer quad is convex (no turn against the others, and not
/// flat): then every row in its height meets exactly two of its edges under
/// SDL_gfx's rule.
fn is_convex(vx: &[i32; 4], vy: &[i32; 4]) -> bool {
    let (mut pos, mut neg) = (false, false);
    for i in 0..4 {
        let (a, b, c) = (i, (i + 1) % 4, (i + 2) % 4);
        let cross = (vx[b] - vx[a]) as i64 * (vy[c] - vy[b]) as i64
            - (vy[b] - vy[a]) as i64 * (vx[c] - vx[b]) as i64;
        pos |= cross > 0;
        neg |= cross < 0;
    }
    pos != neg
}

/// `_render_road`'s grass squares, in its order.
fn grass_squares() -> impl Iterator<Item = [[f64; 2]; 4]> {
    (-20..20).step_by(2).flat_map(|x| {
        (-20..20).step_by(2).map(move |y| {
            let (gx, gy) = (GRASS_DIM * x as f64, GRASS_DIM * y as f64);
            [
                [gx + GRASS_DIM, gy],
                [gx, gy],
                [gx, gy + GRASS_DIM],
                [gx + GRASS_DIM, gy + GRASS_DIM],
            ]
        })
    })
}

/// The view's bounding box in world coordinates, with a few pixels to
/// spare (a polygon outside it cannot touch a sampled pixel).
#[derive(Debug, Clone, Copy)]
struct WorldBox {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl WorldBox {
    fn new(cam: &Camera) -> Self {
        let margin = 4.0;
        let (sx0, sx1) = (-margin, WINDOW_W as f64 + margin);
        // The view is unflipped surface rows 100..800.
        let (sy0, sy1) = (
            (WINDOW_H - HUD_TOP) as f64 - margin,
            WINDOW_H as f64 + margin,
        );
        let mut b = WorldBox {
            x0: f64::MAX,
            x1: f64::MIN,
            y0: f64::MAX,
            y1: f64::MIN,
        };
        for (sx, sy) in [(sx0, sy0), (sx1, sy0), (sx0, sy1), (sx1, sy1)] {
            let (u, v) = ((sx - cam.tx) / cam.zoom, (sy - cam.ty) / cam.zoom);
            let (x, y) = (cam.cos * u + cam.sin * v, -cam.sin * u + cam.cos * v);
            b.x0 = b.x0.min(x);
            b.x1 = b.x1.max(x);
            b.y0 = b.y0.min(y);
            b.y1 = b.y1.max(y);
        }
        b
    }

    /// Whether `poly` (world coordinates) is wholly to one side of the box.
    fn misses(&self, poly: &[[f64; 2]; 4]) -> bool {
        poly.iter().all(|p| p[0] < self.x0)
            || poly.iter().all(|p| p[0] > self.x1)
            || poly.iter().all(|p| p[1] < self.y0)
            || poly.iter().all(|p| p[1] > self.y1)
    }
}

/// A run of one HUD source row in drawing order: a colour or the text.
#[derive(Debug, Clone, Copy)]
enum Paint {
    Color([u8; 3]),
    Text,
}

/// A run of samples `j0..j1` of sample row `row` painted `color`.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    row: u16,
    j0: u16,
    j1: u16,
    color: u32,
}

/// Reusable buffers and tables; one per env. [`Renderer::render`] does not
/// allocate (unless a frame has more spans than any before it: the span
/// lists start with room for [`SPAN_ROOM`]).
#[derive(Debug, Clone)]
pub struct Renderer {
    /// Source row (flipped) of each sample row.
    sample_row: Vec<i32>,
    /// For source row r in 0..=HUD_TOP, the first sample row at or below it.
    row_first: Vec<u32>,
    /// For sample row phase q (`i % SY`) and source column x in
    /// 0..=WINDOW_W, the first sample column at or right of x
    /// (`q * (WINDOW_W + 1) + x`).
    col_first: Vec<u16>,
    /// A gfxdraw polygon's 16.16 edge intersections on each sample row, and
    /// their count.
    scan: Vec<[i32; 4]>,
    scan_n: Vec<u8>,
    /// Per sample row, the background quad's samples.
    bg_span: Vec<(u16, u16)>,
    /// The frame's spans in drawing order, then grouped by sample row
    /// (stable), with each row's start.
    spans: Vec<Span>,
    by_row: Vec<Span>,
    row_start: Vec<u32>,
    /// The `SY` sample rows of one output row, `NX` packed samples each.
    band: Vec<u32>,
    /// smoothscale's X taps (per source column) and Y taps (per source row).
    xtaps: Vec<Tap>,
    ytaps: Vec<Tap>,
    /// Per output column, its source pixels `[start, end)` in the X pass.
    xcols: Vec<(u16, u16)>,
    font: Font,
    /// The reward text's surface (`TEXT_H` x `TEXT_MAX_W`), its string and
    /// width.
    text: Vec<u8>,
    text_str: [u8; TEXT_MAX_CHARS],
    text_len: usize,
    text_w: usize,
    /// X-pass sums of each text row at the text's place (`TEXT_H` x 96),
    /// the text's output columns, and the text alone through smoothscale
    /// (12 HUD output rows x 96, grey).
    text_sums: Vec<u32>,
    text_x: i32,
    text_cols: (usize, usize),
    text_out: Vec<u8>,
    /// X-pass sums of one HUD row (3 planes of 96) and its X values.
    xacc: Vec<u32>,
    xrow: Vec<u32>,
    /// Y-pass sums of the HUD output rows (12 x 3 planes of 96).
    yacc: Vec<u32>,
}

/// Spans the lists have room for from the start (a frame has a few
/// thousand).
pub const SPAN_ROOM: usize = 1 << 14;

impl Default for Renderer {
    fn default() -> Self {
        Self::new()
    }
}

impl Renderer {
    /// Builds the sample grid, smoothscale's tables and the font.
    pub fn new() -> Self {
        let xs = XSPACE as f64 / 16384.0;
        let ys = YSPACE as f64 / 16384.0;
        // Sample q of output pixel k sits at the centre of the q-th of SX
        // (SY) equal parts of the pixel's source footprint.
        let at = |k: usize, q: usize, n: usize, step: f64| {
            ((k as f64 + (q as f64 + 0.5) / n as f64) * step) as i32
        };
        let sample_row: Vec<i32> = (0..NY).map(|i| at(i / SY, i % SY, SY, ys)).collect();
        let row_first = (0..=HUD_TOP)
            .map(|r| sample_row.partition_point(|&p| p < r) as u32)
            .collect();
        // The rows of an output pixel take turns across: sample s of row q
        // sits at (s * SY + q + 0.5) / (SX * SY) of the pixel, so the SX * SY
        // samples have as many distinct columns.
        let mut col_first = Vec::with_capacity(SY * (WINDOW_W as usize + 1));
        for q in 0..SY {
            let cols: Vec<i32> = (0..NX)
                .map(|j| at(j / SX, (j % SX) * SY + q, SX * SY, xs))
                .collect();
            col_first.extend((0..=WINDOW_W).map(|x| cols.partition_point(|&c| c < x) as u16));
        }
        let xtaps = taps(WINDOW_W, STATE_W as i32);
        let mut xcols = vec![(u16::MAX, 0u16); STATE_W];
        for (x, t) in xtaps.iter().enumerate() {
            let c = &mut xcols[t.out as usize];
            c.0 = c.0.min(x as u16);
            c.1 = x as u16 + 1;
        }
        Renderer {
            sample_row,
            row_first,
            col_first,
            scan: vec![[0; 4]; NY],
            scan_n: vec![0; NY],
            bg_span: vec![(0, 0); NY],
            spans: Vec::with_capacity(SPAN_ROOM),
            by_row: Vec::with_capacity(SPAN_ROOM),
            row_start: vec![0; NY + 1],
            band: vec![0; SY * NX],
            xtaps,
            ytaps: taps(WINDOW_H, STATE_H as i32),
            xcols,
            font: Font::parse(include_str!("../../../../assets/car_racing/glyphs.txt")),
            text: vec![0; TEXT_H * TEXT_MAX_W],
            text_str: [0; TEXT_MAX_CHARS],
            text_len: usize::MAX,
            text_w: 0,
            text_sums: vec![0; TEXT_H * STATE_W],
            text_x: 0,
            text_cols: (0, 0),
            text_out: vec![0; STATE_W * (STATE_H - VIEW_ROWS)],
            xacc: vec![0; 3 * STATE_W],
            xrow: vec![0; 3 * STATE_W],
            yacc: vec![0; 3 * STATE_W * (STATE_H - VIEW_ROWS)],
        }
    }

    /// Renders `scene` into `out`: 96*96*3 bytes, row-major HWC, row 0 at
    /// the top (Gymnasium's observation layout).
    pub fn render(&mut self, scene: &Scene, out: &mut [u8]) {
        assert_eq!(out.len(), STATE_W * STATE_H * 3, "observation size");
        let cam = Camera::new(scene);
        self.spans.clear();
        self.draw_road(scene, &cam);
        self.draw_car(scene, &cam);
        let mut rects = [Rect::default(); 8];
        let n = hud_rects(&scene.hud, &mut rects);
        // HUD bars taller than the black bar reach into the view.
        for r in &rects[1..n] {
            self.fill_rect(r);
        }
        self.group_spans();
        self.paint_view(pack(int_color(scene.bg_color)), out);
        self.draw_hud(&rects[..n], scene.hud.reward, out);
    }

    // ---- The view: spans ----

    /// Sample rows whose (unflipped) surface row is within `[ymin, ymax]`.
    fn sample_rows(&self, ymin: i32, ymax: i32) -> std::ops::Range<usize> {
        // Flipped rows 799 - ymax ..= 799 - ymin, within the view.
        let lo = (WINDOW_H - 1 - ymax).clamp(0, HUD_TOP);
        let hi = (WINDOW_H - ymin).clamp(0, HUD_TOP);
        self.row_first[lo as usize] as usize..self.row_first[hi as usize] as usize
    }

    /// The (unflipped) surface row of sample row `i`.
    fn surface_y(&self, i: usize) -> i32 {
        WINDOW_H - 1 - self.sample_row[i]
    }

    /// The samples of source pixels `x1..=x2` (either order, clipped to the
    /// surface like SDL_gfx `hlineColor` / pygame
    /// `drawhorzlineclipbounding`).
    fn samples_of(&self, i: usize, x1: i32, x2: i32) -> (u16, u16) {
        let (a, b) = (x1.min(x2).max(0), x2.max(x1).min(WINDOW_W - 1));
        if a > b {
            return (0, 0);
        }
        let lut = &self.col_first[(i % SY) * (WINDOW_W as usize + 1)..];
        (lut[a as usize], lut[b as usize + 1])
    }

    /// Paints source pixels `x1..=x2` of sample row `i` (a span for later).
    fn hline(&mut self, i: usize, x1: i32, x2: i32, color: u32) {
        let (j0, j1) = self.samples_of(i, x1, x2);
        if j0 < j1 {
            let row = i as u16;
            self.spans.push(Span { row, j0, j1, color });
        }
    }

    /// SDL_gfx `filledPolygonColorMT`'s edge intersections with the sample
    /// rows of a 4-vertex polygon; returns the rows. An edge `y1 < y2` meets
    /// rows `[y1, y2)`, and row `y2` too when that is the bottom row
    /// (`maxy`); the intersection is `((65536 * (y - y1)) / (y2 - y1)) * (x2
    /// - x1) + 65536 * x1` in C int. A convex polygon meets each row twice:
    /// those two are kept as the row's least and greatest in `scan`
    /// (`convex`); otherwise all of them, with their count in `scan_n`.
    fn gfx_scan(&mut self, vx: &[i32; 4], vy: &[i32; 4], convex: bool) -> std::ops::Range<usize> {
        let (miny, maxy) = (*vy.iter().min().unwrap(), *vy.iter().max().unwrap());
        let rows = self.sample_rows(miny, maxy);
        if rows.is_empty() {
            return rows;
        }
        if convex {
            self.scan[rows.clone()].fill([i32::MAX, i32::MIN, 0, 0]);
        } else {
            self.scan_n[rows.clone()].fill(0);
        }
        for e in 0..4 {
            let p = (e + 3) % 4;
            let (y1, y2, x1, x2) = match vy[p].cmp(&vy[e]) {
                std::cmp::Ordering::Less => (vy[p], vy[e], vx[p], vx[e]),
                std::cmp::Ordering::Greater => (vy[e], vy[p], vx[e], vx[p]),
                std::cmp::Ordering::Equal => continue,
            };
            let last = if y2 == maxy { y2 } else { y2 - 1 };
            // The quotient as a product: off by under 1e-10, while a ratio
            // that is not an integer is over 1 / (y2 - y1) > 2^-16 from one,
            // so with the nudge the truncation is C's exact division.
            let inv = 65536.0 / (y2 - y1) as f64;
            let (dx, base) = (x2.wrapping_sub(x1), x1.wrapping_mul(65536));
            for i in self.sample_rows(y1, last) {
                let y = self.surface_y(i);
                let q = ((y - y1) as f64 * inv + 1e-6) as i32;
                let v = q.wrapping_mul(dx).wrapping_add(base);
                let s = &mut self.scan[i];
                if convex {
                    (s[0], s[1]) = (s[0].min(v), s[1].max(v));
                } else {
                    let n = self.scan_n[i] as usize;
                    s[n] = v;
                    self.scan_n[i] = n as u8 + 1;
                }
            }
        }
        rows
    }

    /// Row `i`'s spans from `scan` (inclusive pixel ends, rounded inwards as
    /// SDL_gfx does); returns how many.
    fn gfx_spans(&self, i: usize, convex: bool, spans: &mut [(i32, i32); 2]) -> usize {
        let mut ints = self.scan[i];
        let ints = if convex {
            &mut ints[..2]
        } else {
            let ints = &mut ints[..self.scan_n[i] as usize];
            ints.sort_unstable();
            ints
        };
        for (s, pair) in spans.iter_mut().zip(ints.chunks_exact(2)) {
            *s = (
                gfx_round(pair[0].wrapping_add(1)),
                gfx_round(pair[1].wrapping_sub(1)),
            );
        }
        ints.len() / 2
    }

    /// `gfxdraw.filled_polygon` on the sample rows.
    fn fill_gfx(&mut self, vx: &[i32; 4], vy: &[i32; 4], color: u32) {
        let convex = is_convex(vx, vy);
        let mut spans = [(0, 0); 2];
        for i in self.gfx_scan(vx, vy, convex) {
            let n = self.gfx_spans(i, convex, &mut spans);
            for &(xa, xb) in &spans[..n] {
                self.hline(i, xa, xb, color);
            }
        }
    }

    /// `pygame.draw.polygon` (pygame `draw_fillpoly`) on the sample rows.
    fn fill_pg(&mut self, px: &[i32], py: &[i32], color: u32) {
        let n = px.len();
        let (miny, maxy) = (*py.iter().min().unwrap(), *py.iter().max().unwrap());
        let (minx, maxx) = (*px.iter().min().unwrap(), *px.iter().max().unwrap());
        for i in self.sample_rows(miny, maxy) {
            let y = self.surface_y(i);
            if miny == maxy {
                // "Special case: polygon only 1 pixel high."
                self.hline(i, minx, maxx, color);
                continue;
            }
            let mut xs = [0i32; 8];
            let mut k = 0;
            for e in 0..n {
                let p = if e == 0 { n - 1 } else { e - 1 };
                let (x1, y1, x2, y2) = match py[p].cmp(&py[e]) {
                    std::cmp::Ordering::Less => (px[p], py[p], px[e], py[e]),
                    std::cmp::Ordering::Greater => (px[e], py[e], px[p], py[p]),
                    std::cmp::Ordering::Equal => continue,
                };
                if (y >= y1 && y < y2) || (y == maxy && y2 == maxy) {
                    let x = (y - y1) as f64 * (x2 - x1) as f64 / (y2 - y1) as f64 + x1 as f64;
                    xs[k] = x as i32;
                    k += 1;
                }
            }
            let xs = &mut xs[..k];
            xs.sort_unstable();
            for pair in xs.chunks_exact(2) {
                self.hline(i, pair[0], pair[1], color);
            }
            // Horizontal edges strictly between miny and maxy.
            for e in 0..n {
                let p = if e == 0 { n - 1 } else { e - 1 };
                if py[e] == y && py[p] == y && miny < y && y < maxy {
                    self.hline(i, px[e], px[p], color);
                }
            }
        }
    }

    /// Background, grass and road (`_render_road`): the background quad's
    /// span per sample row (painted first, over the black surface), then
    /// the grass squares and road polygons that reach the view, in order.
    fn draw_road(&mut self, scene: &Scene, cam: &Camera) {
        let view = WorldBox::new(cam);
        let b = PLAYFIELD;
        let (vx, vy) = cam.gfx_vertices(&[[b, b], [b, -b], [-b, -b], [-b, b]]);
        self.bg_span.fill((0, 0));
        let mut spans = [(0, 0); 2];
        let mut extra = false;
        let convex = is_convex(&vx, &vy);
        for i in self.gfx_scan(&vx, &vy, convex) {
            match self.gfx_spans(i, convex, &mut spans) {
                0 => {}
                1 => self.bg_span[i] = self.samples_of(i, spans[0].0, spans[0].1),
                // Not convex (not for a square): as ordinary spans.
                _ => extra = true,
            }
        }
        if extra {
            self.bg_span.fill((0, 0));
            self.fill_gfx(&vx, &vy, pack(int_color(scene.bg_color)));
        }
        let grass = pack(int_color(scene.grass_color));
        for poly in grass_squares() {
            if !view.misses(&poly) {
                let (vx, vy) = cam.gfx_vertices(&poly);
                self.fill_gfx(&vx, &vy, grass);
            }
        }
        for (poly, color) in scene.polys {
            if !view.misses(poly) {
                let (vx, vy) = cam.gfx_vertices(poly);
                self.fill_gfx(&vx, &vy, pack(int_color(*color)));
            }
        }
    }

    /// `Car.draw` without particles: each wheel and its stripe, then the
    /// hull's fixtures.
    fn draw_car(&mut self, scene: &Scene, cam: &Camera) {
        for (w, &phase) in scene.wheels.iter().zip(&scene.wheel_phase) {
            self.draw_body_poly(w, &WHEEL_SHAPE, cam, pack(WHEEL_COLOR));
            if let Some(s) = stripe(phase) {
                self.draw_body_poly(w, &s, cam, pack(WHEEL_WHITE));
            }
        }
        for shape in HULL_SHAPES {
            self.draw_body_poly(&scene.hull, shape, cam, pack(HULL_COLOR));
        }
    }

    /// `pygame.draw.polygon` of `trans * v` for a body's local polygon.
    fn draw_body_poly(&mut self, pose: &Pose, local: &[[f32; 2]], cam: &Camera, color: u32) {
        let (mut px, mut py) = ([0i32; 8], [0i32; 8]);
        for (i, &v) in local.iter().enumerate() {
            let (wx, wy) = b2_mul(pose, v);
            let (x, y) = cam.apply(wx as f64, wy as f64);
            px[i] = x as i32;
            py[i] = y as i32;
        }
        let n = local.len();
        self.fill_pg(&px[..n], &py[..n], color);
    }

    /// The part of a HUD rectangle above the black bar (drawn after the
    /// flip, so in final rows).
    fn fill_rect(&mut self, r: &Rect) {
        if r.y0 >= HUD_TOP {
            return;
        }
        let lo = self.row_first[r.y0.clamp(0, HUD_TOP) as usize] as usize;
        let hi = self.row_first[(r.y1 + 1).clamp(0, HUD_TOP) as usize] as usize;
        for i in lo..hi {
            self.hline(i, r.x0, r.x1, pack(r.color));
        }
    }

    // ---- The view: painting and shrinking ----

    /// Groups the spans by sample row, keeping the drawing order (a
    /// counting sort).
    fn group_spans(&mut self) {
        self.row_start.fill(0);
        for s in &self.spans {
            self.row_start[s.row as usize + 1] += 1;
        }
        for i in 0..NY {
            self.row_start[i + 1] += self.row_start[i];
        }
        self.by_row.clear();
        self.by_row.resize(self.spans.len(), Span::default());
        let mut next = [0u32; NY];
        next.copy_from_slice(&self.row_start[..NY]);
        for s in &self.spans {
            let k = &mut next[s.row as usize];
            self.by_row[*k as usize] = *s;
            *k += 1;
        }
    }

    /// Paints each output row's `SY` sample rows (background, then the
    /// spans in order) and shrinks them into output row 0..84.
    fn paint_view(&mut self, bg: u32, out: &mut [u8]) {
        for o in 0..VIEW_ROWS {
            for q in 0..SY {
                let i = o * SY + q;
                let row = &mut self.band[q * NX..(q + 1) * NX];
                let (a, b) = (self.bg_span[i].0 as usize, self.bg_span[i].1 as usize);
                if a < b {
                    if a > 0 {
                        row[..a].fill(0);
                    }
                    row[a..b].fill(bg);
                    if b < NX {
                        row[b..].fill(0);
                    }
                } else {
                    row.fill(0);
                }
                let (s0, s1) = (self.row_start[i] as usize, self.row_start[i + 1] as usize);
                for s in &self.by_row[s0..s1] {
                    row[s.j0 as usize..s.j1 as usize].fill(s.color);
                }
            }
            self.shrink_band(&mut out[o * STATE_W * 3..(o + 1) * STATE_W * 3]);
        }
    }

    /// One output row from the band's samples. smoothscale shrinks X then
    /// Y, each pass truncating (a flat `v` gives `v - 1` after X and `v - 2`
    /// after Y; a pixel across an edge loses less, about 1.1-1.6). Modelled
    /// as `floor((sum of the SX * SY samples - VIEW_BIAS) / (SX * SY))`:
    /// exact on flat areas, and the bias that measured best.
    fn shrink_band(&self, dst: &mut [u8]) {
        const N: u32 = (SX * SY) as u32;
        // floor(t / N) for t < 2^12 * N, as a multiply and shift.
        let recip = (1u32 << 20).div_ceil(N);
        // Column sums of the SY rows, in the 10-bit fields (SY <= 4).
        let rows: [&[u32]; SY] = std::array::from_fn(|q| &self.band[q * NX..(q + 1) * NX]);
        let mut sum = [0u32; NX];
        for (j, s) in sum.iter_mut().enumerate() {
            *s = rows.iter().map(|r| r[j]).sum();
        }
        // Per pixel, red and blue 20 bits apart and green alone: sums of up
        // to 16 samples that do not carry. Four pixels at a time, summed
        // lane-wise (a pixel a lane), which vectorizes.
        let mut rb = [0u32; STATE_W];
        let mut g = [0u32; STATE_W];
        let quads = sum
            .chunks_exact(4 * SX)
            .zip(rb.chunks_exact_mut(4).zip(g.chunks_exact_mut(4)));
        for (cols, (rb, g)) in quads {
            for q in 0..SX {
                for p in 0..4 {
                    let s = cols[p * SX + q];
                    rb[p] += s & 0x3ff0_03ff;
                    g[p] += (s >> 10) & 0x3ff;
                }
            }
        }
        // floor(t / N - VIEW_BIAS / N), at least 0 (no min/max: SSE2 has
        // none for 32-bit lanes); at most 254.
        let f = |t: u32| {
            let x = t as i32 - VIEW_BIAS as i32;
            (((x & !(x >> 31)) as u32) * recip) >> 20
        };
        let mut px = [0u32; STATE_W];
        for ((p, &rb), &g) in px.iter_mut().zip(&rb).zip(&g) {
            *p = f(rb & 0xfffff) | f(g) << 8 | f(rb >> 20) << 16;
        }
        // Four bytes a pixel, the fourth overwritten by the next pixel.
        for (k, &p) in px[..STATE_W - 1].iter().enumerate() {
            dst[3 * k..3 * k + 4].copy_from_slice(&p.to_le_bytes());
        }
        dst[3 * STATE_W - 3..].copy_from_slice(&px[STATE_W - 1].to_le_bytes()[..3]);
    }

    // ---- The HUD, exactly ----

    /// The output columns smoothscale's X pass lets source pixels `x0..x1`
    /// reach, `[k0, k1)` (empty off the surface).
    fn columns_of(&self, x0: i32, x1: i32) -> (usize, usize) {
        let (a, b) = (x0.max(0), x1.min(WINDOW_W));
        if a >= b {
            return (0, 0);
        }
        let last = self.xtaps[b as usize - 1];
        let k1 = last.out as usize + usize::from(last.weight < 0x4000) + 1;
        (self.xtaps[a as usize].out as usize, k1.min(STATE_W))
    }

    /// Output rows 84..96: the black bar, the bars and the reward text
    /// through smoothscale's arithmetic, source row by source row. Rows
    /// alike are passed once; the text, when no bar shares its output
    /// columns, is added from its own cached block.
    fn draw_hud(&mut self, rects: &[Rect], reward: f64, out: &mut [u8]) {
        self.layout_text(reward);
        let (t0, t1) = self.text_cols;
        let alone = rects[1..].iter().all(|r| {
            let (k0, k1) = self.columns_of(r.x0, r.x1 + 1);
            k1 <= t0 || t1 <= k0
        });
        self.yacc.fill(0);
        self.hud_rows(rects, !alone);
        let rows = STATE_H - VIEW_ROWS;
        for o in 0..rows {
            let dst = &mut out[(VIEW_ROWS + o) * STATE_W * 3..][..STATE_W * 3];
            let acc = &self.yacc[o * 3 * STATE_W..(o + 1) * 3 * STATE_W];
            for (k, px) in dst.chunks_exact_mut(3).enumerate() {
                for (c, v) in px.iter_mut().enumerate() {
                    *v = ((acc[c * STATE_W + k] * YRECIP) >> 16).min(255) as u8;
                }
            }
        }
        if alone {
            // The text's columns are black but for it.
            for o in 0..rows {
                let dst = &mut out[(VIEW_ROWS + o) * STATE_W * 3..][..STATE_W * 3];
                for k in t0..t1 {
                    dst[k * 3..k * 3 + 3].fill(self.text_out[o * STATE_W + k]);
                }
            }
        }
    }

    /// The HUD's source rows 700..800 into the Y-pass sums, in runs of rows
    /// covered by the same shapes (the text's rows too if `with_text`).
    fn hud_rows(&mut self, rects: &[Rect], with_text: bool) {
        let ty = TEXT_CENTER.1 - (TEXT_H as i32 >> 1);
        let (tx, tw) = (self.text_x, self.text_w as i32);
        let key_of = |y: i32| {
            let mut key = 0u64;
            for (b, r) in rects.iter().enumerate() {
                if r.y0 <= y && y <= r.y1 && r.color != [0, 0, 0] {
                    key |= 1 << b;
                }
            }
            if with_text && tw > 0 && (ty..ty + TEXT_H as i32).contains(&y) {
                key |= ((y - ty) as u64 + 1) << 32;
            }
            key
        };
        let mut y = HUD_TOP;
        while y < WINDOW_H {
            let key = key_of(y);
            let mut end = y + 1;
            while end < WINDOW_H && key_of(end) == key {
                end += 1;
            }
            if key != 0 {
                let mut segs = [(0i32, 0i32, Paint::Color([0; 3])); 9];
                let mut n = 0;
                let (mut k0, mut k1) = (STATE_W, 0);
                for (b, r) in rects.iter().enumerate() {
                    if key & (1 << b) != 0 {
                        segs[n] = (r.x0, r.x1 + 1, Paint::Color(r.color));
                        n += 1;
                        let (a, b) = self.columns_of(r.x0, r.x1 + 1);
                        (k0, k1) = (k0.min(a), k1.max(b));
                    }
                }
                let text_row = (key >> 32).checked_sub(1).map(|r| r as usize);
                if text_row.is_some() {
                    segs[n] = (tx, tx + tw, Paint::Text);
                    n += 1;
                    (k0, k1) = (k0.min(self.text_cols.0), k1.max(self.text_cols.1));
                }
                if k0 < k1 {
                    self.hud_xrow(&segs[..n], text_row, k0, k1);
                    self.hud_yadd(y, end, k0, k1);
                }
            }
            y = end;
        }
    }

    /// Formats and lays out the reward text when it changes: its X-pass sums
    /// per row, its columns, and its own output block (the HUD rows with
    /// nothing but the text on black).
    fn layout_text(&mut self, reward: f64) {
        let mut s = [0u8; TEXT_MAX_CHARS];
        let len = format_reward(reward, &mut s);
        if len == self.text_len && s[..len] == self.text_str[..len] {
            return;
        }
        self.text_str = s;
        self.text_len = len;
        self.text_w = self.font.layout(&s[..len], &mut self.text);
        // text_rect.center = (60, 750): x = 60 - w // 2.
        self.text_x = TEXT_CENTER.0 - (self.text_w as i32 >> 1);
        self.text_cols = self.columns_of(self.text_x, self.text_x + self.text_w as i32);
        self.text_sums.fill(0);
        let ty = TEXT_CENTER.1 - (TEXT_H as i32 >> 1);
        let (t0, t1) = self.text_cols;
        let mut acc = [[0u32; STATE_W]; STATE_H - VIEW_ROWS];
        let mut xs = [0u32; STATE_W];
        for row in 0..TEXT_H {
            let mut sums = [0u32; STATE_W];
            self.text_row_sums(row, &mut sums);
            self.text_sums[row * STATE_W..(row + 1) * STATE_W].copy_from_slice(&sums);
            let y = ty + row as i32;
            if !(HUD_TOP..WINDOW_H).contains(&y) {
                continue;
            }
            for (x, &s) in xs[t0..t1].iter_mut().zip(&sums[t0..t1]) {
                *x = ((s * XRECIP) >> 16).min(255);
            }
            let t = self.ytaps[y as usize];
            let o = t.out as usize - VIEW_ROWS;
            let (cur, next) = acc.split_at_mut(o + 1);
            let next = next.first_mut().map(|n| &mut n[t0..t1]);
            y_terms(&mut cur[o][t0..t1], next, &xs[t0..t1], t.weight as u32);
        }
        for (dst, a) in self.text_out.chunks_exact_mut(STATE_W).zip(&acc) {
            for (d, &a) in dst.iter_mut().zip(a) {
                *d = ((a * YRECIP) >> 16).min(255) as u8;
            }
        }
    }

    /// The X-pass sums of text row `row` alone (black around it), in the
    /// text's columns: per column its whole pixels' sum, and the partial
    /// pixel at each end weighted.
    fn text_row_sums(&self, row: usize, sums: &mut [u32; STATE_W]) {
        let line = &self.text[row * TEXT_MAX_W..][..self.text_w];
        let (tx, tw) = (self.text_x, self.text_w as i32);
        let px = |x: usize| {
            let i = x as i32 - tx;
            if (0..tw).contains(&i) {
                line[i as usize] as u32
            } else {
                0
            }
        };
        let (t0, t1) = self.text_cols;
        for (k, sum) in sums.iter_mut().enumerate().take(t1).skip(t0) {
            let (s, e) = (self.xcols[k].0 as usize, self.xcols[k].1 as usize);
            if k > 0 {
                *sum += term(px(s - 1), 0x4000 - self.xtaps[s - 1].weight as u32);
            }
            // The whole pixels s..e-1 that are the text's.
            let (a, b) = ((s as i32).max(tx), (e as i32 - 1).min(tx + tw));
            if a < b {
                let whole = &line[(a - tx) as usize..(b - tx) as usize];
                *sum += whole.iter().map(|&v| v as u32).sum::<u32>();
            }
            *sum += term(px(e - 1), self.xtaps[e - 1].weight as u32);
        }
    }

    /// One HUD source row, given its segments `[x0, x1)` in drawing order
    /// (the text, if any, last), through the X pass into `xrow` for output
    /// columns `k0..k1` (the only ones the segments reach).
    fn hud_xrow(
        &mut self,
        segs: &[(i32, i32, Paint)],
        text_row: Option<usize>,
        k0: usize,
        k1: usize,
    ) {
        for plane in self.xacc.chunks_exact_mut(STATE_W) {
            match text_row {
                Some(row) => plane[k0..k1]
                    .copy_from_slice(&self.text_sums[row * STATE_W + k0..row * STATE_W + k1]),
                None => plane[k0..k1].fill(0),
            }
        }
        // Elementary intervals between segment ends, each painted by the
        // last segment covering it.
        let mut cuts = [0i32; 18];
        let mut nc = 0;
        for &(a, b, _) in segs {
            cuts[nc] = a.clamp(0, WINDOW_W);
            cuts[nc + 1] = b.clamp(0, WINDOW_W);
            nc += 2;
        }
        let cuts = &mut cuts[..nc];
        cuts.sort_unstable();
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if a >= b {
                continue;
            }
            // The text's pixels are in text_sums already.
            let top = segs.iter().rev().find(|s| s.0 <= a && b <= s.1);
            if let Some(&(_, _, Paint::Color(c))) = top {
                if c != [0, 0, 0] {
                    self.xadd_run(a as usize, b as usize, c);
                }
            }
        }
        for (xs, acc) in self
            .xrow
            .chunks_exact_mut(STATE_W)
            .zip(self.xacc.chunks_exact(STATE_W))
        {
            for (x, &a) in xs[k0..k1].iter_mut().zip(&acc[k0..k1]) {
                *x = ((a * XRECIP) >> 16).min(255);
            }
        }
    }

    /// Adds source pixels `a..b` of colour `c` to the X-pass sums: the whole
    /// pixels of each output column at once, the shared partial pixel at a
    /// column's end split as smoothscale splits it.
    fn xadd_run(&mut self, a: usize, b: usize, c: [u8; 3]) {
        let (k0, k1) = (self.xtaps[a].out as usize, self.xtaps[b - 1].out as usize);
        for k in k0..=k1 {
            let (s, e) = self.xcols[k];
            let (lo, hi) = (a.max(s as usize), b.min(e as usize));
            let last = e as usize - 1;
            let w = self.xtaps[last].weight as u32;
            let partial = w < 0x4000 && (lo..hi).contains(&last);
            let whole = (hi - lo - usize::from(partial)) as u32;
            for (ch, &p) in c.iter().enumerate() {
                let p = p as u32;
                let plane = &mut self.xacc[ch * STATE_W..(ch + 1) * STATE_W];
                plane[k] += whole * p;
                if partial {
                    plane[k] += term(p, w);
                    if k + 1 < STATE_W {
                        plane[k + 1] += term(p, 0x4000 - w);
                    }
                }
            }
        }
    }

    /// Adds HUD source rows `y0..y1` (alike; their X values in `xrow`) to
    /// the Y-pass sums, columns `k0..k1`: whole rows counted, the rows an
    /// output row shares with the next split as smoothscale splits them.
    fn hud_yadd(&mut self, y0: i32, y1: i32, k0: usize, k1: usize) {
        let plane = 3 * STATE_W;
        let mut whole = [0u32; STATE_H - VIEW_ROWS];
        for y in y0..y1 {
            let t = self.ytaps[y as usize];
            let (o, w) = (t.out as usize - VIEW_ROWS, t.weight as u32);
            if w == 0x4000 {
                whole[o] += 1;
                continue;
            }
            let (cur, next) = self.yacc.split_at_mut((o + 1) * plane);
            let cur = &mut cur[o * plane..];
            for (c, xs) in self.xrow.chunks_exact(STATE_W).enumerate() {
                let cols = c * STATE_W + k0..c * STATE_W + k1;
                let next = next.get_mut(cols.clone());
                y_terms(&mut cur[cols.clone()], next, &xs[k0..k1], w);
            }
        }
        for (o, &n) in whole.iter().enumerate().filter(|(_, &n)| n > 0) {
            for (c, xs) in self.xrow.chunks_exact(STATE_W).enumerate() {
                let dst = &mut self.yacc[o * plane + c * STATE_W..][..STATE_W];
                for (d, &x) in dst[k0..k1].iter_mut().zip(&xs[k0..k1]) {
                    *d += n * x;
                }
            }
        }
    }
}

/// Adds a source row's X values `xs` to the Y-pass sums of its output row
/// (`cur`) and, when the row is split with the next output row (`w` below
/// 0x4000), of that one (`next`, `None` past the last).
fn y_terms(cur: &mut [u32], next: Option<&mut [u32]>, xs: &[u32], w: u32) {
    for (d, &x) in cur.iter_mut().zip(xs) {
        *d += term(x, w);
    }
    if let (Some(next), true) = (next, w < 0x4000) {
        for (d, &x) in next.iter_mut().zip(xs) {
            *d += term(x, 0x4000 - w);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothscale_taps_cover_the_output() {
        for (src, dst) in [(WINDOW_W, STATE_W as i32), (WINDOW_H, STATE_H as i32)] {
            let t = taps(src, dst);
            assert_eq!(t.last().unwrap().out as i32, dst - 1);
            // Every output gets xspace / 0x4000 source pixels' weight, but
            // the last, whose remainder falls off the end.
            let mut w = vec![0u32; dst as usize + 1];
            for tap in &t {
                w[tap.out as usize] += tap.weight as u32;
                w[tap.out as usize + 1] += 0x4000 - tap.weight as u32;
            }
            let space = (0x4000 * src / dst) as u32;
            assert!(w[..dst as usize - 1].iter().all(|&x| x == space), "{src}");
        }
    }

    /// The convex path (least and greatest intersection per row) gives
    /// SDL_gfx's spans, as sorting all intersections does.
    #[test]
    fn convex_scan_matches_the_general_one() {
        let mut r = Renderer::new();
        let mut seed = 12345u64;
        let mut next = |m: i32| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % m as u64) as i32
        };
        let mut convex = 0;
        for _ in 0..20_000 {
            let (cx, cy, size) = (next(1200) - 100, next(900), 1 + next(300));
            let vx = [0; 4].map(|_| cx + next(2 * size) - size);
            let vy = [0; 4].map(|_| cy + next(2 * size) - size);
            if !is_convex(&vx, &vy) {
                continue;
            }
            convex += 1;
            let rows = r.gfx_scan(&vx, &vy, true);
            let fast: Vec<_> = rows.clone().map(|i| r.scan[i]).collect();
            assert_eq!(r.gfx_scan(&vx, &vy, false), rows);
            for (i, f) in rows.zip(fast) {
                let mut all = r.scan[i][..r.scan_n[i] as usize].to_vec();
                all.sort_unstable();
                assert_eq!(all, f[..2], "{vx:?} {vy:?} row {i}");
            }
        }
        assert!(convex > 1000);
    }

    #[test]
    fn pygame_rotation_special_cases() {
        assert_eq!(rotation(0.0), (1.0, 0.0));
        assert_eq!(rotation(-std::f64::consts::FRAC_PI_2), (0.0, -1.0));
        assert_eq!(rotation(std::f64::consts::PI + 1e-7), (-1.0, 0.0));
        let (c, s) = rotation(-0.5);
        assert_eq!(
            (c, s),
            (
                (2.0 * std::f64::consts::PI - 0.5).cos(),
                (2.0 * std::f64::consts::PI - 0.5).sin()
            )
        );
    }
}
