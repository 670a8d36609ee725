//! NumPy's `Generator.standard_normal` (float64): the 256-level ziggurat of
//! `numpy/random/src/distributions/distributions.c::random_standard_normal`,
//! driven by [`Pcg64`], so that Gymnasium's
//! `np_random.standard_normal(n)` draws are reproduced exactly.
//!
//! The tables are NumPy's own (`assets/numpy/ziggurat_normal.txt`, see the
//! README there); the tail uses `log1p`, the wedges `exp`, as NumPy does.

use super::seeding::Pcg64;
use std::sync::OnceLock;

/// `ziggurat_nor_r`: the right edge of the base strip.
const NOR_R: f64 = 3.654_152_885_361_009;
/// `ziggurat_nor_inv_r = 1 / r`.
const NOR_INV_R: f64 = 0.273_661_237_329_758_3;

const TABLE_TEXT: &str = include_str!("../../../assets/numpy/ziggurat_normal.txt");

struct Tables {
    ki: [u64; 256],
    wi: [f64; 256],
    fi: [f64; 256],
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = Tables {
            ki: [0; 256],
            wi: [0.0; 256],
            fi: [0.0; 256],
        };
        let rows = TABLE_TEXT
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
        let mut n = 0;
        for (i, line) in rows.enumerate() {
            let w: Vec<u64> = line
                .split_whitespace()
                .map(|h| u64::from_str_radix(h, 16).expect("ziggurat table: hex word"))
                .collect();
            assert!(w.len() == 3 && i < 256, "ziggurat table: bad row {i}");
            t.ki[i] = w[0];
            t.wi[i] = f64::from_bits(w[1]);
            t.fi[i] = f64::from_bits(w[2]);
            n += 1;
        }
        assert_eq!(n, 256, "ziggurat table: {n} rows, expected 256");
        t
    })
}

/// One `Generator.standard_normal()` draw.
pub fn standard_normal(rng: &mut Pcg64) -> f64 {
    let t = tables();
    loop {
        let mut r = rng.next_u64();
        let idx = (r & 0xff) as usize;
        r >>= 8;
        let negative = r & 1 == 1;
        let rabs = (r >> 1) & 0x000f_ffff_ffff_ffff;
        let mut x = rabs as f64 * t.wi[idx];
        if negative {
            x = -x;
        }
        if rabs < t.ki[idx] {
            return x;
        }
        if idx == 0 {
            loop {
                let xx = -NOR_INV_R * (-rng.next_f64()).ln_1p();
                let yy = -(-rng.next_f64()).ln_1p();
                if yy + yy > xx * xx {
                    return if (rabs >> 8) & 1 == 1 {
                        -(NOR_R + xx)
                    } else {
                        NOR_R + xx
                    };
                }
            }
        } else if (t.fi[idx - 1] - t.fi[idx]) * rng.next_f64() + t.fi[idx] < (-0.5 * x * x).exp() {
            return x;
        }
    }
}
