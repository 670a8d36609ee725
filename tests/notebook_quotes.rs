//! Every statistic a notebook quotes is one its generated tables or CSVs
//! give: each `x [lo, hi]` (an estimate with its interval) in
//! `experiments/<name>/README.md` must be a triple of that folder's
//! RESULTS.md, and each `m ± s` a pair of RESULTS.md, an evaluation's
//! (`eval_return_mean`, `eval_return_std`) in `results/<name>/` or a cell of
//! the paper's tables (`report::paper_values`), each to the precision the
//! notebook prints. A rerun that changes a table then fails
//! here until the prose is updated, instead of leaving a stale sentence.
//! The top-level README's quotes are checked against every experiment's.

use std::path::Path;

/// A number as printed: its value and its decimals.
#[derive(Debug, Clone, Copy)]
struct Printed {
    value: f64,
    decimals: usize,
}

impl Printed {
    /// Whether `x`, rounded to this number's decimals, prints as it.
    fn matches(&self, x: f64) -> bool {
        (x - self.value).abs() <= 0.5 * 10f64.powi(-(self.decimals as i32)) + 1e-9
    }
}

/// Parses a number at the start of `s` (`-`, digits, `,` separators, one
/// `.`); returns it and the bytes it took.
fn number_at(s: &str) -> Option<(Printed, usize)> {
    let b = s.as_bytes();
    let mut i = 0;
    if b.first() == Some(&b'-') {
        i = 1;
    }
    let start_digits = i;
    let mut decimals = None;
    while i < b.len() {
        match b[i] {
            b'0'..=b'9' => {
                if let Some(d) = decimals.as_mut() {
                    *d += 1;
                }
            }
            b',' if decimals.is_none() && i + 1 < b.len() && b[i + 1].is_ascii_digit() => {}
            b'.' if decimals.is_none() && i + 1 < b.len() && b[i + 1].is_ascii_digit() => {
                decimals = Some(0)
            }
            _ => break,
        }
        i += 1;
    }
    if i == start_digits || !b[start_digits].is_ascii_digit() {
        return None;
    }
    let text: String = s[..i].chars().filter(|c| *c != ',').collect();
    let value = text.parse::<f64>().ok()?;
    Some((
        Printed {
            value,
            decimals: decimals.unwrap_or(0),
        },
        i,
    ))
}

/// The starts of the numbers of `text` (a `-` or digit not inside a word).
fn number_starts(text: &str) -> impl Iterator<Item = usize> + '_ {
    let b = text.as_bytes();
    (0..b.len()).filter(move |&i| {
        let c = b[i];
        let starts =
            c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let prev_ok = i == 0
            || !(b[i - 1].is_ascii_alphanumeric() || matches!(b[i - 1], b'.' | b',' | b'-' | b'_'));
        starts && prev_ok
    })
}

/// Every `x [lo, hi]` of `text`, with its line.
fn triples(text: &str) -> Vec<(usize, [Printed; 3], String)> {
    let mut out = Vec::new();
    for i in number_starts(text) {
        let Some((x, n)) = number_at(&text[i..]) else {
            continue;
        };
        let rest = &text[i + n..];
        let Some(rest) = rest.strip_prefix(" [") else {
            continue;
        };
        let Some((lo, n2)) = number_at(rest) else {
            continue;
        };
        let Some(rest2) = rest[n2..].strip_prefix(", ") else {
            continue;
        };
        let Some((hi, n3)) = number_at(rest2) else {
            continue;
        };
        if !rest2[n3..].starts_with(']') {
            continue;
        }
        let len = n + 2 + n2 + 2 + n3 + 1;
        let line = text[..i].matches('\n').count() + 1;
        out.push((line, [x, lo, hi], text[i..i + len].to_string()));
    }
    out
}

/// Every `m ± s` of `text`, with its line.
fn pairs(text: &str) -> Vec<(usize, [Printed; 2], String)> {
    let mut out = Vec::new();
    for i in number_starts(text) {
        let Some((m, n)) = number_at(&text[i..]) else {
            continue;
        };
        let Some(rest) = text[i + n..].strip_prefix(" ± ") else {
            continue;
        };
        let Some((sd, n2)) = number_at(rest) else {
            continue;
        };
        let line = text[..i].matches('\n').count() + 1;
        let len = n + " ± ".len() + n2;
        out.push((line, [m, sd], text[i..i + len].to_string()));
    }
    out
}

fn values(p: &[Printed]) -> Vec<f64> {
    p.iter().map(|x| x.value).collect()
}

/// (eval_return_mean, eval_return_std) of every row of every CSV in `dir`.
fn evaluations(dir: &Path) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let path = e.path();
        if path.extension().and_then(|x| x.to_str()) != Some("csv") {
            continue;
        }
        let table = hirl::report::load::read_table(&path).unwrap();
        let (Some(m), Some(s)) = (
            table.column("eval_return_mean"),
            table.column("eval_return_std"),
        ) else {
            continue;
        };
        for (_, f) in &table.rows {
            if let (Ok(a), Ok(b)) = (f[m].parse::<f64>(), f[s].parse::<f64>()) {
                out.push([a, b]);
            }
        }
    }
    out
}

/// The quotes of `notebook` that neither `results_md` nor `evals` gives.
fn stale(notebook: &str, results_md: &str, evals: &[[f64; 2]]) -> Vec<String> {
    let known3: Vec<Vec<f64>> = triples(results_md).iter().map(|t| values(&t.1)).collect();
    let known2: Vec<Vec<f64>> = pairs(results_md)
        .iter()
        .map(|t| values(&t.1))
        .chain(evals.iter().map(|e| e.to_vec()))
        .chain(
            hirl::report::paper_values::PAPER_CELLS
                .iter()
                .map(|c| vec![c.mean, c.std]),
        )
        .collect();
    let mut out = Vec::new();
    for (line, q, text) in triples(notebook) {
        if !known3
            .iter()
            .any(|k| q.iter().zip(k).all(|(p, v)| p.matches(*v)))
        {
            out.push(format!("line {line}: `{text}`"));
        }
    }
    for (line, q, text) in pairs(notebook) {
        if !known2
            .iter()
            .any(|k| q.iter().zip(k).all(|(p, v)| p.matches(*v)))
        {
            out.push(format!("line {line}: `{text}`"));
        }
    }
    out
}

#[test]
fn parsing_finds_intervals_and_spreads_at_their_precision() {
    let t = triples("HI-SAC's AUC is higher (23.1 [16.3, 31.0]) and 1,234.5 [-1,000.25, 2,000.0].");
    assert_eq!(t.len(), 2);
    assert_eq!(t[0].2, "23.1 [16.3, 31.0]");
    assert_eq!(t[1].1[1].value, -1000.25);
    assert_eq!(t[1].1[1].decimals, 2);
    let p = pairs("returns -161.83 ± 13.83 and v1 ± 2 and x-3 ± 1");
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].1[0].matches(-161.834) && !p[0].1[0].matches(-161.84));
}

#[test]
fn a_changed_table_makes_its_old_quote_stale() {
    let results = "| final | -2.53 [-15.88, 10.80] | -161.83 ± 13.83 |";
    assert!(stale("difference -2.5 [-15.9, 10.8]; -161.8 ± 13.8", results, &[]).is_empty());
    let old = stale("difference -2.6 [-15.9, 10.8] and -160 ± 11", results, &[]);
    assert_eq!(old.len(), 2, "{old:?}");
    // An evaluation's own mean ± episode std counts when a CSV has it, and
    // so does a paper cell.
    assert!(stale("57.9 ± 7.2", results, &[[57.945, 7.177]]).is_empty());
    assert!(stale("Swimmer 132.89 ± 1.99", results, &[]).is_empty());
    assert_eq!(stale("Swimmer 132.89 ± 1.98", results, &[]).len(), 1);
}

#[test]
fn every_notebook_quote_is_in_its_results() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut problems = Vec::new();
    let mut checked = 0;
    for e in std::fs::read_dir(root.join("experiments"))
        .unwrap()
        .flatten()
    {
        let dir = e.path();
        let (nb, res) = (dir.join("README.md"), dir.join("RESULTS.md"));
        let (Ok(nb_text), Ok(res_text)) =
            (std::fs::read_to_string(&nb), std::fs::read_to_string(&res))
        else {
            continue;
        };
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let evals = evaluations(&root.join("results").join(&name));
        checked += triples(&nb_text).len() + pairs(&nb_text).len();
        for p in stale(&nb_text, &res_text, &evals) {
            problems.push(format!("experiments/{name}/README.md {p}"));
        }
    }
    // The README's summaries quote the experiments' tables.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let all_results: String = std::fs::read_dir(root.join("experiments"))
        .unwrap()
        .flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("RESULTS.md")).ok())
        .collect::<Vec<_>>()
        .join("\n");
    let all_evals: Vec<[f64; 2]> = std::fs::read_dir(root.join("results"))
        .unwrap()
        .flatten()
        .flat_map(|e| evaluations(&e.path()))
        .collect();
    checked += triples(&readme).len();
    for p in stale(&readme, &all_results, &all_evals) {
        problems.push(format!("README.md {p}"));
    }
    assert!(
        checked > 100,
        "only {checked} quotes found: has the notebook format changed?"
    );
    assert!(
        problems.is_empty(),
        "quotes that no RESULTS.md row or CSV evaluation gives (update the notebook, or regenerate RESULTS.md with `cargo run --release --bin figures`):\n{}",
        problems.join("\n")
    );
}
