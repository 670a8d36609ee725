//! Byte offsets of the `mjModel` / `mjData` fields this crate reads, for
//! MuJoCo **3.17.0** (`mjVERSION_HEADER 3017000`, x86_64 Linux).
//!
//! Written from `offsetof` on the 3.17.0 headers (`scripts/mujoco_layout.c`);
//! `tests/mujoco_layout.rs` compiles that program against the installed
//! headers and fails if any value here differs. The library is only used when
//! `mj_version()` reports [`VERSION`], so a different library is never read
//! with these offsets.

/// `mj_version()` / `mjVERSION_HEADER` these offsets belong to.
pub const VERSION: i32 = 3_017_000;
/// `mj_versionString()` of that version.
pub const VERSION_STRING: &str = "3.17.0";

/// `sizeof(mjModel)`.
pub const SIZEOF_MODEL: usize = 5680;
/// `sizeof(mjData)`.
pub const SIZEOF_DATA: usize = 162_104;

/// `mjModel` fields (`mjtSize` = `int64_t` counts, `mjtNum*` arrays).
pub mod model {
    /// `nq` (`mjtSize`).
    pub const NQ: usize = 0;
    /// `nv` (`mjtSize`).
    pub const NV: usize = 8;
    /// `nu` (`mjtSize`).
    pub const NU: usize = 16;
    /// `na` (`mjtSize`).
    pub const NA: usize = 40;
    /// `nbody` (`mjtSize`).
    pub const NBODY: usize = 48;
    /// `nsite` (`mjtSize`).
    pub const NSITE: usize = 144;
    /// `ntendon` (`mjtSize`).
    pub const NTENDON: usize = 480;
    /// `opt.timestep` (`mjtNum`).
    pub const OPT_TIMESTEP: usize = 792;
    /// `qpos0` (`mjtNum*`, nq).
    pub const QPOS0: usize = 1792;
    /// `body_mass` (`mjtNum*`, nbody).
    pub const BODY_MASS: usize = 1944;
    /// `actuator_ctrlrange` (`mjtNum*`, nu x 2).
    pub const ACTUATOR_CTRLRANGE: usize = 4992;
}

/// `mjData` fields (`mjtNum` scalars, `mjtNum*` arrays).
pub mod data {
    /// `time` (`mjtNum`).
    pub const TIME: usize = 160_648;
    /// `qpos` (nq).
    pub const QPOS: usize = 160_688;
    /// `qvel` (nv).
    pub const QVEL: usize = 160_696;
    /// `act` (na).
    pub const ACT: usize = 160_704;
    /// `ctrl` (nu).
    pub const CTRL: usize = 160_736;
    /// `xpos` (nbody x 3).
    pub const XPOS: usize = 160_840;
    /// `xipos` (nbody x 3).
    pub const XIPOS: usize = 160_864;
    /// `site_xpos` (nsite x 3).
    pub const SITE_XPOS: usize = 160_912;
    /// `cinert` (nbody x 10).
    pub const CINERT: usize = 160_976;
    /// `cvel` (nbody x 6).
    pub const CVEL: usize = 161_280;
    /// `cfrc_ext` (nbody x 6).
    pub const CFRC_EXT: usize = 161_464;
    /// `qfrc_actuator` (nv).
    pub const QFRC_ACTUATOR: usize = 161_408;
    /// `qfrc_constraint` (nv).
    pub const QFRC_CONSTRAINT: usize = 161_432;
    /// `ten_length` (ntendon).
    pub const TEN_LENGTH: usize = 161_112;
    /// `ten_velocity` (ntendon).
    pub const TEN_VELOCITY: usize = 161_264;
}

/// Every offset by its C name (`"mjModel.nq"`, `"mjData.qpos"`, ...), as
/// `scripts/mujoco_layout.c` prints them; the layout test compares the two.
pub const TABLE: &[(&str, usize)] = &[
    ("sizeof.mjModel", SIZEOF_MODEL),
    ("sizeof.mjData", SIZEOF_DATA),
    ("mjModel.nq", model::NQ),
    ("mjModel.nv", model::NV),
    ("mjModel.nu", model::NU),
    ("mjModel.na", model::NA),
    ("mjModel.nbody", model::NBODY),
    ("mjModel.nsite", model::NSITE),
    ("mjModel.ntendon", model::NTENDON),
    ("mjModel.opt.timestep", model::OPT_TIMESTEP),
    ("mjModel.qpos0", model::QPOS0),
    ("mjModel.body_mass", model::BODY_MASS),
    ("mjModel.actuator_ctrlrange", model::ACTUATOR_CTRLRANGE),
    ("mjData.time", data::TIME),
    ("mjData.qpos", data::QPOS),
    ("mjData.qvel", data::QVEL),
    ("mjData.act", data::ACT),
    ("mjData.ctrl", data::CTRL),
    ("mjData.xpos", data::XPOS),
    ("mjData.xipos", data::XIPOS),
    ("mjData.site_xpos", data::SITE_XPOS),
    ("mjData.cinert", data::CINERT),
    ("mjData.cvel", data::CVEL),
    ("mjData.cfrc_ext", data::CFRC_EXT),
    ("mjData.qfrc_actuator", data::QFRC_ACTUATOR),
    ("mjData.qfrc_constraint", data::QFRC_CONSTRAINT),
    ("mjData.ten_length", data::TEN_LENGTH),
    ("mjData.ten_velocity", data::TEN_VELOCITY),
];
