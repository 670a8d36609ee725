//! Addressable runs and Slurm scripts: `hirl reproduce --plan [--json]`
//! numbers the runs stably (an environment left out keeps the others'
//! indices), `--run-index` and `--shard I/N` do exactly their runs (shards
//! together write what one reproduce writes), the results manifest refuses
//! another spec unless `--allow-mixed`, and `hirl slurm` writes scripts that
//! parse and carry the array, the signal, the requeue and the dependency.

mod common;
mod interrupt;

use common::bin::hirl;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ok(args: &[&str]) -> String {
    let out = hirl(args);
    assert_ok(&out);
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts `out` succeeded, showing its output if not.
fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hirl-slurm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 2 envs x 2 runs x 2 seeds; `dqn-warm` starts from `dqn`'s networks.
const TINY: &str = r#"
description = "tiny"
seeds = [1, 2]
eval_episodes = 2
[[env]]
id = "CartPole-v1"
full = { default = 1200 }
quick = { default = 600 }
eval_every = { full = 600, quick = 300 }
[[env]]
id = "Acrobot-v1"
full = { default = 1200 }
quick = { default = 600 }
eval_every = { full = 600, quick = 300 }
[[run]]
algo = "dqn"
set = { learning_starts = 100 }
[[run]]
label = "dqn-warm"
algo = "dqn"
init_from = "dqn"
set = { learning_starts = 100 }
"#;

struct Case {
    dir: PathBuf,
    specs: String,
}

impl Case {
    fn new(name: &str, spec: &str) -> Self {
        let dir = temp(name);
        std::fs::create_dir_all(dir.join("specs/tiny")).unwrap();
        std::fs::write(dir.join("specs/tiny/spec.toml"), spec).unwrap();
        let specs = dir.join("specs").display().to_string();
        Self { dir, specs }
    }

    fn out(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }

    /// `hirl reproduce tiny --quick` into `out` with `extra` flags.
    fn reproduce(&self, out: &str, extra: &[&str]) -> Output {
        let o = self.out(out);
        let mut args = vec![
            "reproduce",
            "tiny",
            "--quick",
            "--experiments",
            &self.specs,
            "--out",
            &o,
            "--quiet",
        ];
        args.extend_from_slice(extra);
        hirl(&args)
    }

    fn csvs(&self, out: &str) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.dir.join(out).join("tiny"))
            .unwrap()
            .flatten()
            .filter_map(|e| e.file_name().to_str().map(str::to_string))
            .filter(|n| n.ends_with(".csv"))
            .collect();
        names.sort();
        names
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn json_plan(case: &Case, extra: &[&str]) -> Vec<String> {
    let out = case.reproduce("res", &[&["--plan", "--json"], extra].concat());
    assert_ok(&out);
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn plan_numbers_runs_stably() {
    let case = Case::new("plan", TINY);
    let all = json_plan(&case, &[]);
    assert_eq!(all.len(), 8);
    for (i, line) in all.iter().enumerate() {
        assert!(
            line.starts_with('{') && line.contains(&format!("\"index\":{i},")),
            "{line}"
        );
    }
    assert!(all[5].contains("\"env\":\"Acrobot-v1\"") && all[5].contains("\"seed\":2"));
    assert!(all[6].contains("\"label\":\"dqn-warm\"") && all[6].contains("\"after\":[\"dqn\"]"));
    assert_eq!(
        all,
        json_plan(&case, &[]),
        "the same spec gives the same plan"
    );
    // Leaving CartPole out keeps Acrobot's indices.
    assert_eq!(
        json_plan(&case, &["--envs", "Acrobot-v1"]),
        all[4..].to_vec()
    );
    // --runs keeps those labels' runs, with their indices.
    assert_eq!(
        json_plan(&case, &["--runs", "dqn-warm"]),
        vec![
            all[2].clone(),
            all[3].clone(),
            all[6].clone(),
            all[7].clone()
        ]
    );
    let bad = case.reproduce("res", &["--plan", "--runs", "dqn,ppo"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr)
            .contains("unknown run label of this experiment `ppo`; known: dqn, dqn-warm"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    assert_eq!(
        json_plan(&case, &["--shard", "1/4"]),
        vec![all[1].clone(), all[5].clone()]
    );
    let table = case.reproduce("res", &["--plan"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.starts_with("index"), "{text}");
    assert!(text.contains("8 runs, 4800 env steps"), "{text}");
    assert!(!case.dir.join("res").exists(), "--plan writes nothing");
}

#[test]
fn run_index_and_shards_do_exactly_their_runs() {
    let case = Case::new("index", TINY);
    let out = case.reproduce("one", &["--run-index", "1"]);
    assert_ok(&out);
    assert_eq!(case.csvs("one"), ["CartPole-v1__dqn__2.csv"]);
    // A warm-started run whose source is not complete fails, named.
    let out = case.reproduce("one", &["--run-index", "2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("must complete first"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = case.reproduce("one", &["--run-index", "8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("run-index"));
    let out = case.reproduce("one", &["--shard", "2/2"]);
    assert_eq!(out.status.code(), Some(2));
    // Two shards (each holds its warm starts' sources: seeds alternate)
    // write exactly what one reproduce writes.
    for shard in ["0/2", "1/2"] {
        let out = case.reproduce("shards", &["--shard", shard]);
        assert_ok(&out);
    }
    let out = case.reproduce("whole", &[]);
    assert_ok(&out);
    assert_eq!(case.csvs("shards"), case.csvs("whole"));
    assert_eq!(case.csvs("whole").len(), 8);
    for name in case.csvs("whole") {
        assert_eq!(
            interrupt::untimed_csv(&case.dir.join("shards/tiny").join(&name)),
            interrupt::untimed_csv(&case.dir.join("whole/tiny").join(&name)),
            "{name}"
        );
    }
}

#[test]
fn manifest_refuses_another_spec_unless_mixed() {
    let case = Case::new("manifest", TINY);
    let out = case.reproduce("res", &["--run-index", "0"]);
    assert_ok(&out);
    let manifest = case.dir.join("res/tiny/manifest.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let version = ok(&["--version"]);
    let commit = version
        .split("(commit ")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .unwrap();
    assert!(text.contains(&format!("commit = \"{commit}\"")), "{text}");
    assert!(text.contains("spec_hash = \"fnv1a64:") && text.contains("budgets = \"quick\""));
    // Another budget is another spec.
    std::fs::write(
        case.dir.join("specs/tiny/spec.toml"),
        TINY.replace("quick = { default = 600 }", "quick = { default = 900 }"),
    )
    .unwrap();
    let out = case.reproduce("res", &["--run-index", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("manifest.toml") && err.contains("--allow-mixed"),
        "{err}"
    );
    assert_eq!(case.csvs("res"), ["CartPole-v1__dqn__1.csv"], "nothing ran");
    let out = case.reproduce("res", &["--run-index", "1", "--allow-mixed"]);
    assert_ok(&out);
    assert!(std::fs::read_to_string(&manifest)
        .unwrap()
        .contains("mixed_with"));
    // Full budgets into the quick folder are refused too.
    let o = case.out("res");
    let out = hirl(&[
        "reproduce",
        "tiny",
        "--experiments",
        &case.specs,
        "--out",
        &o,
        "--run-index",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

fn bash_parses(path: &Path) {
    let st = Command::new("bash").arg("-n").arg(path).status().unwrap();
    assert!(st.success(), "bash -n {}", path.display());
}

#[test]
fn slurm_writes_array_requeue_and_dependency() {
    let case = Case::new("scripts", TINY);
    let o = case.out("res");
    let args = [
        "slurm",
        "tiny",
        "--quick",
        "--experiments",
        &case.specs,
        "--out",
        &o,
        "--partition",
        "mypart",
        "--time",
        "02:00:00",
        "--max-parallel",
        "3",
    ];
    let stdout = ok(&args);
    let dir = case.dir.join("res/tiny/slurm");
    assert!(
        stdout.contains(&dir.join("submit.sh").display().to_string()),
        "{stdout}"
    );
    let runs = std::fs::read_to_string(dir.join("runs.sbatch")).unwrap();
    let hirl_bin = std::fs::canonicalize(env!("CARGO_BIN_EXE_hirl")).unwrap();
    for needle in [
        "#SBATCH --array=0-1,4-5%3\n".to_string(),
        "#SBATCH --partition=mypart\n".into(),
        "#SBATCH --time=02:00:00\n".into(),
        "#SBATCH --signal=B:USR1@300\n".into(),
        "#SBATCH --requeue\n".into(),
        "#SBATCH --open-mode=append\n".into(),
        format!("#SBATCH --output={}/logs/%A_%a.out\n", dir.display()),
        format!("HIRL='{}'", hirl_bin.display()),
        "--run-index \"$SLURM_ARRAY_TASK_ID\"".into(),
        "--envs CartPole-v1,Acrobot-v1".into(),
        "trap 'kill -USR1 \"$pid\" 2>/dev/null' USR1".into(),
        "if [ \"$status\" -eq 75 ]; then".into(),
        "scontrol requeue \"$TASK\"".into(),
        "spec_hash".replace("spec_hash", "fnv1a64:"),
    ] {
        assert!(runs.contains(&needle), "no `{needle}` in:\n{runs}");
    }
    let submit = std::fs::read_to_string(dir.join("submit.sh")).unwrap();
    assert!(
        submit.contains("--array=2-3,6-7%3 --dependency=afterok:$runs runs.sbatch"),
        "{submit}"
    );
    assert!(
        submit.contains("--dependency=afterok:$after figures.sbatch"),
        "{submit}"
    );
    let figures = std::fs::read_to_string(dir.join("figures.sbatch")).unwrap();
    assert!(figures.contains("--results"), "{figures}");
    for f in ["runs.sbatch", "figures.sbatch", "submit.sh"] {
        bash_parses(&dir.join(f));
    }
    assert!(dir.join("logs").is_dir());
    assert!(case.dir.join("res/tiny/manifest.toml").is_file());
    // A signal that does not fit in the time limit is refused.
    let out = hirl(&[
        "slurm",
        "tiny",
        "--quick",
        "--experiments",
        &case.specs,
        "--out",
        &o,
        "--time",
        "00:05:00",
        "--signal-before",
        "300",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("signal-before"));
}

/// The paper's continuous table (the spec in `experiments/`) as a job array
/// a user submits unchanged with a partition of their own.
#[test]
fn slurm_scripts_for_table1_continuous() {
    let dir = temp("table1");
    let o = dir.join("results").display().to_string();
    ok(&[
        "slurm",
        "table1-continuous",
        "--out",
        &o,
        "--partition",
        "cpu",
        "--time",
        "1-00:00:00",
    ]);
    let runs =
        std::fs::read_to_string(dir.join("results/table1-continuous/slurm/runs.sbatch")).unwrap();
    assert!(runs.contains("#SBATCH --array=0-"), "{runs}");
    assert!(runs.contains("#SBATCH --partition=cpu\n#SBATCH --cpus-per-task=1\n#SBATCH --mem=4G\n"));
    assert!(runs.contains("reproduce table1-continuous --out"));
    bash_parses(&dir.join("results/table1-continuous/slurm/runs.sbatch"));
    let _ = std::fs::remove_dir_all(dir);
}
