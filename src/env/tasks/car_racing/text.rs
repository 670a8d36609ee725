//! The reward text of CarRacing's HUD: `f"{reward:04.0f}"` and its layout in
//! pygame's default font (freesansbold.ttf, size 42, antialiased) from the
//! glyph masks and kerning of `assets/car_racing/glyphs.txt`, as SDL_ttf
//! 2.20 places them (see `assets/car_racing/README.md`).

/// `font.render(...)` surface height (`TTF_FontHeight` of size 42).
pub(super) const TEXT_H: usize = 42;
/// At most this many characters of the reward text are drawn.
pub(super) const TEXT_MAX_CHARS: usize = 12;
pub(super) const TEXT_MAX_W: usize = TEXT_MAX_CHARS * 28;

/// `f"{v:04.0f}"` into `buf`; returns the length.
pub(super) fn format_reward(v: f64, buf: &mut [u8; TEXT_MAX_CHARS]) -> usize {
    let neg = v.is_sign_negative() && !v.is_nan();
    // Python rounds the exact binary value half to even.
    let r = v.abs().round_ties_even();
    let mut digits = [0u8; 24];
    let mut nd = 0;
    if r.is_finite() && r < 1e19 {
        let mut u = r as u64;
        loop {
            digits[nd] = b'0' + (u % 10) as u8;
            nd += 1;
            u /= 10;
            if u == 0 {
                break;
            }
        }
    } else {
        digits[0] = b'0';
        nd = 1;
    }
    let sign = usize::from(neg);
    let width = (sign + nd).clamp(4, TEXT_MAX_CHARS);
    let mut len = 0;
    if neg {
        buf[0] = b'-';
        len = 1;
    }
    for _ in sign + nd..width {
        buf[len] = b'0';
        len += 1;
    }
    for i in (0..nd).rev() {
        if len < width {
            buf[len] = digits[i];
            len += 1;
        }
    }
    len
}

/// One glyph of `assets/car_racing/glyphs.txt`.
#[derive(Debug, Clone, Default)]
struct Glyph {
    /// Pen advance, 26.6 fixed point.
    advance: i32,
    width: usize,
    top: usize,
    rows: usize,
    /// `rows * width` coverage values.
    mask: Vec<u8>,
}

/// The reward text's font: glyphs for '-' and '0'..'9', pair kerning.
#[derive(Debug, Clone)]
pub(super) struct Font {
    glyphs: [Glyph; 11],
    /// `kern[a][b]`, 26.6.
    kern: [[i32; 11]; 11],
}

fn glyph_index(c: u8) -> Option<usize> {
    match c {
        b'-' => Some(10),
        b'0'..=b'9' => Some((c - b'0') as usize),
        _ => None,
    }
}

impl Font {
    pub(super) fn parse(text: &str) -> Self {
        let mut font = Font {
            glyphs: Default::default(),
            kern: [[0; 11]; 11],
        };
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let index = |s: &str| glyph_index(s.as_bytes()[0]).expect("glyph char");
        let num = |s: Option<&str>| -> i64 { s.expect("field").parse().expect("number") };
        while let Some(line) = lines.next() {
            let mut f = line.split_whitespace();
            match f.next() {
                Some("glyph") => {
                    let c = index(f.next().expect("char"));
                    let advance = num(f.next()) as i32;
                    let width = num(f.next()) as usize;
                    let top = num(f.next()) as usize;
                    let rows = num(f.next()) as usize;
                    let mut mask = Vec::with_capacity(rows * width);
                    for _ in 0..rows {
                        let row = lines.next().expect("glyph row").as_bytes();
                        assert_eq!(row.len(), 2 * width, "glyph row width");
                        for pair in row.chunks(2) {
                            let hex = std::str::from_utf8(pair).expect("hex");
                            mask.push(u8::from_str_radix(hex, 16).expect("hex"));
                        }
                    }
                    assert!(top + rows <= TEXT_H, "glyph rows");
                    font.glyphs[c] = Glyph {
                        advance,
                        width,
                        top,
                        rows,
                        mask,
                    };
                }
                Some("kern") => {
                    let a = index(f.next().expect("char"));
                    let b = index(f.next().expect("char"));
                    font.kern[a][b] = num(f.next()) as i32;
                }
                _ => {}
            }
        }
        assert!(font.glyphs.iter().all(|g| g.width > 0), "all 11 glyphs");
        font
    }

    /// Lays `text` out as SDL_ttf does (pen positions in 26.6 from advances
    /// and kerning, glyphs OR-ed at the whole pixel), into `buf`
    /// (`TEXT_H` rows of `TEXT_MAX_W`); returns the surface width.
    pub(super) fn layout(&self, text: &[u8], buf: &mut [u8]) -> usize {
        buf.fill(0);
        let mut pen = 0i32;
        let mut width = 0usize;
        let chars = text.iter().filter_map(|&c| glyph_index(c));
        let mut next = chars.clone().skip(1);
        for c in chars {
            let g = &self.glyphs[c];
            let x0 = (pen >> 6).max(0) as usize;
            let n = next.next();
            pen += g.advance + n.map_or(0, |n| self.kern[c][n]);
            if x0 + g.width > TEXT_MAX_W {
                break;
            }
            for r in 0..g.rows {
                let dst = &mut buf[(g.top + r) * TEXT_MAX_W + x0..][..g.width];
                for (d, &m) in dst.iter_mut().zip(&g.mask[r * g.width..][..g.width]) {
                    *d |= m;
                }
            }
            width = width.max(x0 + g.width);
        }
        width.max((pen.max(0) >> 6) as usize).min(TEXT_MAX_W)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: f64) -> String {
        let mut buf = [0u8; TEXT_MAX_CHARS];
        let n = format_reward(v, &mut buf);
        String::from_utf8(buf[..n].to_vec()).unwrap()
    }

    #[test]
    fn reward_text_is_pythons_04_0f() {
        // f"{v:04.0f}": zero-padded after the sign, half to even, "-" on -0.
        for (v, s) in [
            (0.0, "0000"),
            (-0.1, "-000"),
            (-0.0, "-000"),
            (-2.7, "-003"),
            (12.4, "0012"),
            (455.5, "0456"),
            (2.5, "0002"),
            (3.5, "0004"),
            (-99.96, "-100"),
            (1000.0, "1000"),
            (12345.6, "12346"),
        ] {
            assert_eq!(text(v), s, "{v}");
        }
    }
}
