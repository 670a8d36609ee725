//! `hirl list`: the environments (with whether their simulator is set up
//! here), the experiments, the algorithms and their hyperparameters, in
//! lines of at most [`WIDTH`] columns where they can be broken.

use hirl::agent;
use hirl::config::{show_value, ConfigError};
use hirl::env;
use hirl::run::experiment;
use std::path::Path;

/// Where the hyperparameter lists and comments are wrapped.
const WIDTH: usize = 100;

/// `items` joined by `sep` in lines of at most [`WIDTH`] columns, the
/// first starting with `first`, the others with `indent` (an item longer
/// than a line gets one of its own).
fn wrap(items: &[String], first: &str, indent: &str, sep: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = first.to_string();
    let mut empty = true;
    for item in items {
        if !empty && line.len() + sep.len() + item.len() > WIDTH {
            lines.push(std::mem::replace(&mut line, indent.to_string()));
            empty = true;
        }
        if !empty {
            line.push_str(sep);
        }
        line.push_str(item);
        empty = false;
    }
    if !empty {
        lines.push(line);
    }
    lines
}

/// `head` followed by `text` broken at spaces into lines of at most
/// [`WIDTH`] columns, the continuation lines starting with `indent`.
fn wrap_text(head: &str, text: &str, indent: &str) -> String {
    let words: Vec<String> = text.split_whitespace().map(str::to_string).collect();
    wrap(&words, head, indent, " ").join("\n")
}

/// An env's spec line (fields two spaces apart) wrapped under its id.
fn print_env(line: &str) {
    let fields: Vec<String> = line.split("  ").map(str::to_string).collect();
    for l in wrap(&fields, "  ", "      ", "  ") {
        println!("{l}");
    }
}

/// One algorithm's keys with defaults and where each comes from, then its
/// task presets.
fn algorithm(name: &str) -> Result<(), ConfigError> {
    let a = agent::algorithm(name)?;
    println!("{} ({} actions): {}", a.name, a.actions.as_str(), a.summary);
    for (k, v) in &a.defaults() {
        let head = format!("  {k} = {}    # ", show_value(v));
        let why = agent::provenance::describe(a.name, k);
        println!("{}", wrap_text(&head, &why, "      # "));
    }
    for preset in agent::env_presets::ENV_PRESETS {
        if !a.uses_env_preset(preset) {
            continue;
        }
        let values = a.env_presets(preset.envs[0]);
        if values.is_empty() {
            continue;
        }
        println!("On {} ({}):", preset.envs.join(", "), preset.source);
        for (k, v, src) in values {
            let head = format!("  {k} = {}    # ", show_value(&v));
            println!("{}", wrap_text(&head, src, "      # "));
        }
    }
    Ok(())
}

/// `set up`, or `needs <script>`: whether registered env `id` runs here.
fn setup_status(id: &str) -> String {
    match env::missing_setup(id) {
        Some(script) => format!("needs {script}"),
        None => "set up".into(),
    }
}

/// Everything, or one algorithm's hyperparameters.
pub fn list(algo: Option<&str>, experiments: &Path) -> Result<(), ConfigError> {
    if let Some(name) = algo {
        return algorithm(name);
    }
    println!(
        "Environments (--env ID; also gym:<id> for any id registered in the bridge's Gymnasium):"
    );
    for r in env::registrations() {
        match r.make {
            env::Maker::Rust(_) => match env::spec(r.id) {
                Ok(spec) => print_env(&spec.to_string()),
                Err(_) => print_env(&format!(
                    "{}  [{}; {}]",
                    r.id,
                    r.physics.describe(),
                    setup_status(r.id)
                )),
            },
            env::Maker::Bridge => print_env(&format!(
                "{}  max_episode_steps {}  [{}; {}]",
                r.id,
                r.max_episode_steps
                    .map_or("simulator's own".into(), |n| n.to_string()),
                r.physics.describe(),
                setup_status(r.id)
            )),
        }
    }
    println!(
        "\nExperiments (hirl reproduce NAME [--quick], or a path to a spec.toml), from {}:",
        experiments.display()
    );
    for name in &experiment::list(experiments) {
        let desc = experiment::load(experiments, name)
            .map(|s| s.description)
            .unwrap_or_else(|e| format!("(spec error: {e})"));
        println!(
            "{}",
            wrap_text(&format!("  {name:<20} "), &desc, &" ".repeat(23))
        );
    }
    let algos = agent::algorithms();
    println!("\nAlgorithms (hirl list --algo NAME for all hyperparameters):");
    for a in algos {
        let vs = a
            .baseline()
            .map(|b| format!(" (HI; baseline {b})"))
            .unwrap_or_default();
        let text = format!("{} actions; {}{vs}", a.actions.as_str(), a.summary);
        println!(
            "{}",
            wrap_text(&format!("  {:<12} ", a.name), &text, &" ".repeat(15))
        );
    }
    for a in algos {
        println!("\n[{}]", a.name);
        let keys: Vec<String> = a
            .defaults()
            .iter()
            .map(|(k, v)| format!("{k}={}", show_value(v)))
            .collect();
        for line in wrap(&keys, "  ", "  ", "  ") {
            println!("{line}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{wrap, wrap_text, WIDTH};

    #[test]
    fn wrapped_lines_fit_and_keep_every_item() {
        let items: Vec<String> = (0..200).map(|i| format!("key_{i}=value_{i}")).collect();
        let lines = wrap(&items, "  ", "  ", "  ");
        assert!(lines.len() > 10);
        assert!(lines
            .iter()
            .all(|l| l.len() <= WIDTH && l.starts_with("  ")));
        let back: Vec<&str> = lines.iter().flat_map(|l| l.split_whitespace()).collect();
        assert_eq!(back, items.iter().map(String::as_str).collect::<Vec<_>>());
        let long = ["x".repeat(150)];
        assert_eq!(wrap(&long, "  ", "  ", " "), vec![format!("  {}", long[0])]);
        let text = "word ".repeat(60);
        let wrapped = wrap_text("  gamma = 0.99    # ", &text, "      # ");
        assert!(wrapped.starts_with("  gamma = 0.99    # word"));
        assert!(wrapped.lines().all(|l| l.len() <= WIDTH), "{wrapped}");
        assert!(wrapped
            .lines()
            .skip(1)
            .all(|l| l.starts_with("      # word")));
        assert_eq!(
            wrapped.split_whitespace().filter(|w| *w == "word").count(),
            60
        );
    }
}
