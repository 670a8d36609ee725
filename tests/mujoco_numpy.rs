//! The NumPy arithmetic the v5 rewards use (`hirl::env::tasks::mujoco::numpy`)
//! against NumPy 2.4.6 itself: `np.sum(np.square(a))` of float32 arrays,
//! `np.sum` of float64 arrays (pairwise summation) and `np.linalg.norm` of 2-
//! and 3-vectors, bit for bit (`tests/data/numpy_sums.txt`, written by
//! `scripts/gen-numpy-vectors.py`).

use hirl::env::tasks::mujoco::numpy::{norm, pairwise_sum, sum_sq_f32};

fn words(s: &str) -> impl Iterator<Item = u64> + '_ {
    s.split_whitespace()
        .map(|h| u64::from_str_radix(h, 16).expect("hex"))
}

#[test]
fn sums_and_norms_match_numpy_bit_for_bit() {
    let text = include_str!("data/numpy_sums.txt");
    let mut counts = [0usize; 3];
    for (no, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.starts_with('#'))
    {
        let (lhs, want) = line.split_once(" = ").expect("' = '");
        let mut it = lhs.splitn(3, ' ');
        let kind = it.next().expect("kind");
        let n: usize = it.next().expect("n").parse().expect("n");
        let vals: Vec<u64> = words(it.next().unwrap_or("")).collect();
        assert_eq!(vals.len(), n, "line {}", no + 1);
        let want = u64::from_str_radix(want.trim(), 16).expect("hex");
        match kind {
            "f32sq" => {
                let a: Vec<f32> = vals.iter().map(|w| f32::from_bits(*w as u32)).collect();
                assert_eq!(u64::from(sum_sq_f32(&a).to_bits()), want, "line {}", no + 1);
                counts[0] += 1;
            }
            "f64" => {
                let a: Vec<f64> = vals.iter().map(|w| f64::from_bits(*w)).collect();
                assert_eq!(pairwise_sum(&a).to_bits(), want, "line {}", no + 1);
                counts[1] += 1;
            }
            "norm" => {
                let a: Vec<f64> = vals.iter().map(|w| f64::from_bits(*w)).collect();
                assert_eq!(norm(&a).to_bits(), want, "line {}", no + 1);
                counts[2] += 1;
            }
            other => panic!("line {}: unknown kind {other}", no + 1),
        }
    }
    assert_eq!(counts, [120, 120, 400]);
}
