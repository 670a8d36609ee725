//! Regenerates every figure and results table from the CSVs under `results/`.
fn main() {
    println!("no results yet: figures are generated once experiments have written results/");
}
