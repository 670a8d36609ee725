//! NumPy's `standard_normal` ziggurat (`hirl::env::core::ziggurat`) against draws
//! made by NumPy 2.4.6 (`tests/data/numpy_standard_normal.txt`:
//! `np.random.default_rng(seed).standard_normal(4000)` for seeds 0, 1 and
//! 12345 as f64 bit patterns, written by `scripts/gen-numpy-vectors.py`).

use hirl::env::{standard_normal, Pcg64};

#[test]
fn standard_normal_matches_numpy_bit_for_bit() {
    let text = include_str!("data/numpy_standard_normal.txt");
    let mut rng: Option<Pcg64> = None;
    let (mut n, mut seed) = (0, 0);
    for (line_no, line) in text.lines().enumerate() {
        if line.starts_with('#') {
            continue;
        }
        if let Some(s) = line.strip_prefix("seed ") {
            seed = s.parse().expect("seed");
            rng = Some(Pcg64::from_seed(seed));
            continue;
        }
        let want = f64::from_bits(u64::from_str_radix(line, 16).expect("hex"));
        let got = standard_normal(rng.as_mut().expect("seed line first"));
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "seed {seed}, line {}: got {got:e}, want {want:e}",
            line_no + 1
        );
        n += 1;
    }
    assert_eq!(n, 12_000);
}
