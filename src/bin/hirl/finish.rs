//! What `hirl reproduce` ends with once its runs are done: the summary of
//! the experiment's results folder ([`hirl::report::summary`]), then its
//! figures and RESULTS.md. With results in `<root>/results/<experiment>/`
//! they go to `<root>/figures/<experiment>/` and
//! `<root>/experiments/<experiment>/RESULTS.md`, the layout `figures` and
//! `hirl slurm`'s figures job use (`scratch/` for `--quick`). Where that
//! RESULTS.md would sit beside the experiment's spec (the committed
//! `experiments/<experiment>/`, from `results/`) it prints the `figures`
//! command instead: rewriting committed files stays a step of its own.

use hirl::report::{ReportError, Results};
use std::path::{Path, PathBuf};

/// The figures and RESULTS.md roots for results root `out`.
fn roots(out: &Path) -> (PathBuf, PathBuf) {
    let root = out.parent().unwrap_or(Path::new(""));
    (root.join("figures"), root.join("experiments"))
}

/// The `figures` command that writes the report of results root `out`.
pub fn figures_command(out: &Path) -> String {
    let (figures, experiments) = roots(out);
    let mut c = "cargo run --release --bin figures".to_string();
    let args: Vec<String> = [
        ("--results", out, "results"),
        ("--figures", &figures, "figures"),
        ("--experiments", &experiments, "experiments"),
    ]
    .iter()
    .filter(|(_, p, default)| *p != Path::new(default))
    .map(|(flag, p, _)| format!("{flag} {}", p.display()))
    .collect();
    if !args.is_empty() {
        c.push_str(" -- ");
        c.push_str(&args.join(" "));
    }
    c
}

/// Prints the summary of `<out>/<experiment>/` (its spec read from `specs`,
/// else `experiments/`) and writes or names its figures and RESULTS.md.
pub fn finish(out: &Path, experiment: &str, specs: &Path, quick: bool) -> Result<(), ReportError> {
    let mut results = Results::read(
        &out.join(experiment),
        experiment,
        &[specs, Path::new("experiments")],
    )?;
    if results.runs.is_empty() {
        return Ok(());
    }
    print!("{}", results.summary());
    let (figures, experiments) = roots(out);
    let (fig_dir, md_dir) = (figures.join(experiment), experiments.join(experiment));
    if md_dir.join("spec.toml").exists() {
        println!("figures and RESULTS.md: {}", figures_command(out));
        return Ok(());
    }
    results.facts.written_by = Some(format!(
        "hirl reproduce {experiment}{}",
        if quick { " --quick" } else { "" }
    ));
    let report = results.write(&fig_dir, &md_dir)?;
    println!(
        "figures: {} ({} files); RESULTS.md: {}",
        fig_dir.display(),
        report.figures.len(),
        report.results_md.display()
    );
    Ok(())
}
