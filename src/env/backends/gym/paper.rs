//! The paper's Python-simulated environments as bridge presets, and a
//! metadata table the registry can list without starting Python.
//!
//! - Box2D as Gymnasium 1.4.0 runs it: `LunarLander-v3`,
//!   `LunarLanderContinuous-v3` (= `LunarLander-v3` with `continuous=True`),
//!   `BipedalWalker-v3`, `CarRacing-v3` with `continuous=False` (5 actions,
//!   96x96x3 uint8 observations, as XuanCe forces it).
//! - MetaDrive 0.4.3, one id per map of the paper's table,
//!   `MetaDrive-<map>`, with the authors' `metadrive.yaml` settings (written
//!   for XTSC; the other maps share it, no config exists for them).
//!   `MetaDrive-SrOYCtryS` runs map `"SrOYCTRyS"` (the table's spelling has
//!   a 't', which is no MetaDrive block type; the appendix spelling is used).
//! - ALE v5 games, `ALE/<Game>-v5`, with XuanCe 1.4.4's PPO Atari
//!   preprocessing done in the worker (`worker.py::AtariCopy`): training
//!   variant by default, [`GymConfig::evaluation`] for whole games and raw
//!   rewards.

use serde_json::{json, Value};

use super::{GymConfig, WorkerKind};
use crate::env::EnvError;

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperEnv {
    /// The id the registry exposes.
    pub id: &'static str,
    /// Time limit in env steps (`None`: the simulator's own limit only, see `notes`).
    pub max_episode_steps: Option<usize>,
    /// Gymnasium's `reward_threshold` (`None` where Gymnasium has none).
    pub reward_threshold: Option<f64>,
    /// `"gymnasium-box2d"`, `"metadrive"` or `"ale"`.
    pub family: &'static str,
    /// Where the time limit comes from and what the preset changes.
    pub notes: &'static str,
}

const BOX2D: &str = "gymnasium-box2d";
const MD: &str = "metadrive";
const ALE: &str = "ale";
const MD_NOTE: &str = "MetaDrive horizon 3000 (truncated at 3000 agent steps); \
     authors' metadrive.yaml: 5x5 discrete actions, traffic 0.5, 10 scenarios, accident 0.1";
const ALE_NOTE: &str = "ALE max_num_frames_per_episode 108000 (27000 agent steps at frameskip 4); \
     XuanCe PPO preprocessing, training variant (episodic life, sign-clipped rewards)";

/// The paper's MetaDrive maps: (id suffix from the paper's table, map string run).
pub const METADRIVE_MAPS: [(&str, &str); 7] = [
    ("rXTSC", "rXTSC"),
    ("TOrSX", "TOrSX"),
    ("XTOC", "XTOC"),
    ("XTSC", "XTSC"),
    ("CYrXT", "CYrXT"),
    ("COrXSrT", "COrXSrT"),
    ("SrOYCtryS", "SrOYCTRyS"),
];

/// The paper's Atari games.
pub const ATARI_GAMES: [&str; 8] = [
    "AirRaid",
    "Alien",
    "Amidar",
    "Asteroids",
    "Breakout",
    "Centipede",
    "FishingDerby",
    "Zaxxon",
];

macro_rules! md {
    ($id:literal) => {
        PaperEnv {
            id: concat!("MetaDrive-", $id),
            max_episode_steps: Some(3000),
            reward_threshold: None,
            family: MD,
            notes: MD_NOTE,
        }
    };
}

macro_rules! ale {
    ($g:literal) => {
        PaperEnv {
            id: concat!("ALE/", $g, "-v5"),
            max_episode_steps: None,
            reward_threshold: None,
            family: ALE,
            notes: ALE_NOTE,
        }
    };
}

const TABLE: [PaperEnv; 19] = [
    PaperEnv {
        id: "LunarLander-v3",
        max_episode_steps: Some(1000),
        reward_threshold: Some(200.0),
        family: BOX2D,
        notes: "Gymnasium TimeLimit 1000",
    },
    PaperEnv {
        id: "LunarLanderContinuous-v3",
        max_episode_steps: Some(1000),
        reward_threshold: Some(200.0),
        family: BOX2D,
        notes: "LunarLander-v3 with continuous=True; Gymnasium TimeLimit 1000",
    },
    PaperEnv {
        id: "BipedalWalker-v3",
        max_episode_steps: Some(1600),
        reward_threshold: Some(300.0),
        family: BOX2D,
        notes: "Gymnasium TimeLimit 1600",
    },
    PaperEnv {
        id: "CarRacing-v3",
        max_episode_steps: Some(1000),
        reward_threshold: Some(900.0),
        family: BOX2D,
        notes: "continuous=False (5 actions), 96x96x3 uint8 observations; Gymnasium TimeLimit 1000",
    },
    md!("rXTSC"),
    md!("TOrSX"),
    md!("XTOC"),
    md!("XTSC"),
    md!("CYrXT"),
    md!("COrXSrT"),
    md!("SrOYCtryS"),
    ale!("AirRaid"),
    ale!("Alien"),
    ale!("Amidar"),
    ale!("Asteroids"),
    ale!("Breakout"),
    ale!("Centipede"),
    ale!("FishingDerby"),
    ale!("Zaxxon"),
];

/// The metadata of every paper preset (no Python needed).
#[must_use]
pub fn paper_envs() -> &'static [PaperEnv] {
    &TABLE
}

/// The authors' MetaDrive config (XuanCe's `metadrive.yaml` for XTSC, as the
/// paper states it) for `map`.
#[must_use]
pub fn metadrive_config(map: &str) -> Value {
    json!({
        "map": map,
        "discrete_action": true,
        "discrete_steering_dim": 5,
        "discrete_throttle_dim": 5,
        "traffic_density": 0.5,
        "num_scenarios": 10,
        "start_seed": 0,
        "accident_prob": 0.1,
        "horizon": 3000,
        "use_render": false,
        "log_level": 40,
    })
}

/// The bridge config of a paper id (see the module doc); an id outside
/// [`paper_envs`] is [`EnvError::UnknownId`].
pub fn paper_config(id: &str) -> Result<GymConfig, EnvError> {
    let unknown = || EnvError::UnknownId {
        id: id.to_string(),
        known: TABLE.iter().map(|e| e.id).collect::<Vec<_>>().join(", "),
    };
    let row = TABLE.iter().find(|e| e.id == id).ok_or_else(unknown)?;
    let cfg = match row.family {
        BOX2D => match id {
            "LunarLanderContinuous-v3" => {
                GymConfig::new("LunarLander-v3", None)?.kwarg("continuous", Value::Bool(true))
            }
            "CarRacing-v3" => GymConfig::new("CarRacing-v3", None)?
                .kwarg("continuous", Value::Bool(false))
                .spread_over_cores(),
            other => GymConfig::new(other, None)?,
        },
        MD => {
            let suffix = id.trim_start_matches("MetaDrive-");
            let map = METADRIVE_MAPS
                .iter()
                .find(|(s, _)| *s == suffix)
                .map(|(_, m)| *m)
                .ok_or_else(unknown)?;
            GymConfig::new(id, None)?
                .kind(WorkerKind::MetaDrive)
                .option("config", metadrive_config(map))
        }
        _ => GymConfig::new(id, None)?
            .kind(WorkerKind::Atari { train: true })
            .spread_over_cores(),
    };
    Ok(cfg.name_as(id))
}
