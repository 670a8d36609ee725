//! The MuJoCo C library (3.17.0, from the PyPI wheel installed by
//! `scripts/setup-mujoco.sh`), loaded at run time with `libloading`, and a
//! small safe wrapper over one `mjModel` + `mjData` ([`Sim`]).
//!
//! The library is looked up as `$HIRL_MUJOCO_DIR/lib/libmujoco.so.3.17.0`, else
//! `<crate>/.mujoco/lib/libmujoco.so.3.17.0`; the default build never links it.
//! Struct fields are read at the offsets of [`layout`], which hold for 3.17.0
//! only: loading refuses any library whose `mj_version()` differs.
//!
//! What [`Sim`] mirrors of the Python binding Gymnasium uses:
//! `MjModel.from_xml_path` (here `mj_parseXMLString` + `mj_compile` of the
//! embedded XML), `MjData(model)` (`mj_makeData`), `mj_resetData`,
//! `mj_forward`, `mj_step` and `mj_rnePostConstraint`.

pub mod layout;

use crate::env::EnvError;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr::NonNull;
use std::sync::{Arc, OnceLock};

type ModelFn = unsafe extern "C" fn(*const c_void, *mut c_void);

/// The entry points used, resolved once.
struct Api {
    parse_xml_string:
        unsafe extern "C" fn(*const c_char, *const c_void, *mut c_char, c_int) -> *mut c_void,
    compile: unsafe extern "C" fn(*mut c_void, *const c_void) -> *mut c_void,
    delete_spec: unsafe extern "C" fn(*mut c_void),
    make_data: unsafe extern "C" fn(*const c_void) -> *mut c_void,
    copy_data: unsafe extern "C" fn(*mut c_void, *const c_void, *const c_void) -> *mut c_void,
    delete_data: unsafe extern "C" fn(*mut c_void),
    delete_model: unsafe extern "C" fn(*mut c_void),
    reset_data: ModelFn,
    forward: ModelFn,
    step: ModelFn,
    rne_post_constraint: ModelFn,
    name2id: unsafe extern "C" fn(*const c_void, c_int, *const c_char) -> c_int,
    /// Keeps the symbols above valid.
    _lib: libloading::Library,
}

/// `mjOBJ_BODY`.
pub const OBJ_BODY: c_int = 1;
/// `mjOBJ_SITE`.
pub const OBJ_SITE: c_int = 6;

/// Where the library is looked for (see the module doc).
#[must_use]
pub fn library_path() -> PathBuf {
    let dir = std::env::var_os("HIRL_MUJOCO_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".mujoco"),
        PathBuf::from,
    );
    dir.join("lib")
        .join(format!("libmujoco.so.{}", layout::VERSION_STRING))
}

fn load() -> Result<Api, String> {
    let path = library_path();
    if !path.exists() {
        return Err(format!("{} not found", path.display()));
    }
    // SAFETY: loading MuJoCo runs no initialisers with preconditions; every
    // symbol below is declared with the C signature of the 3.17.0 headers.
    unsafe {
        let lib = libloading::Library::new(&path)
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        macro_rules! sym {
            ($name:literal) => {
                *lib.get(concat!($name, "\0").as_bytes())
                    .map_err(|e| format!("{}: symbol {}: {e}", path.display(), $name))?
            };
        }
        let version: unsafe extern "C" fn() -> c_int = sym!("mj_version");
        let v = version();
        if v != layout::VERSION {
            return Err(format!(
                "{} is MuJoCo version {v}, this build reads the {} layout",
                path.display(),
                layout::VERSION
            ));
        }
        // MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the
        // working directory; route warnings to stderr instead
        let hook: *mut Option<unsafe extern "C" fn(*const c_char)> = *lib
            .get(b"mju_user_warning\0")
            .map_err(|e| format!("{}: symbol mju_user_warning: {e}", path.display()))?;
        hook.write(Some(warning_to_stderr));
        Ok(Api {
            parse_xml_string: sym!("mj_parseXMLString"),
            compile: sym!("mj_compile"),
            delete_spec: sym!("mj_deleteSpec"),
            make_data: sym!("mj_makeData"),
            copy_data: sym!("mj_copyData"),
            delete_data: sym!("mj_deleteData"),
            delete_model: sym!("mj_deleteModel"),
            reset_data: sym!("mj_resetData"),
            forward: sym!("mj_forward"),
            step: sym!("mj_step"),
            rne_post_constraint: sym!("mj_rnePostConstraint"),
            name2id: sym!("mj_name2id"),
            _lib: lib,
        })
    }
}

/// Warnings about the embedded Gymnasium models that nobody running hirl
/// can act on: HalfCheetah's XML sets `settotalmass`, which MuJoCo 3.17.0
/// still applies but calls deprecated; the XML stays Gymnasium's, byte
/// for byte, so that the dynamics stay theirs.
const KNOWN_WARNINGS: &[&str] = &["compiler attribute 'settotalmass' is deprecated"];

/// `mju_user_warning` handler: each distinct message once, on stderr
/// (never stdout, which holds a command's output), [`KNOWN_WARNINGS`] not.
unsafe extern "C" fn warning_to_stderr(msg: *const c_char) {
    static SEEN: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    if msg.is_null() {
        return;
    }
    // SAFETY: MuJoCo passes a NUL-terminated message.
    let text = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    if KNOWN_WARNINGS.iter().any(|w| text.starts_with(w)) {
        return;
    }
    if let Ok(mut seen) = SEEN.lock() {
        if !seen.contains(&text) {
            eprintln!("MuJoCo warning: {text}");
            seen.push(text);
        }
    }
}

fn api() -> Result<&'static Api, EnvError> {
    static API: OnceLock<Result<Api, String>> = OnceLock::new();
    API.get_or_init(load)
        .as_ref()
        .map_err(|reason| EnvError::MujocoUnavailable {
            reason: reason.clone(),
        })
}

/// Whether the MuJoCo library can be loaded (`Err` says why not).
pub fn available() -> Result<(), EnvError> {
    api().map(|_| ())
}

/// A compiled `mjModel` (immutable once built).
pub struct Model {
    ptr: NonNull<c_void>,
    api: &'static Api,
}

// SAFETY: an mjModel is plain memory that this crate never mutates after
// compilation; MuJoCo reads it from any thread.
unsafe impl Send for Model {}
// SAFETY: as above, shared read-only access only.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_compile and is deleted once.
        unsafe { (self.api.delete_model)(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mjModel(nq={}, nv={}, nu={})",
            self.nq(),
            self.nv(),
            self.nu()
        )
    }
}

impl Model {
    /// Compiles an MJCF document (`env` names the task in errors).
    pub fn from_xml(env: &str, xml: &str) -> Result<Arc<Self>, EnvError> {
        let api = api()?;
        let bad = |reason: String| EnvError::MujocoModel {
            env: env.to_string(),
            reason,
        };
        let text = CString::new(xml).map_err(|e| bad(e.to_string()))?;
        let mut err = vec![0 as c_char; 1000];
        // SAFETY: valid NUL-terminated XML, a null VFS and an error buffer of
        // the size passed; the spec is deleted after compiling.
        let ptr = unsafe {
            let spec = (api.parse_xml_string)(
                text.as_ptr(),
                std::ptr::null(),
                err.as_mut_ptr(),
                err.len() as c_int,
            );
            if spec.is_null() {
                let msg = CStr::from_ptr(err.as_ptr()).to_string_lossy().into_owned();
                return Err(bad(msg));
            }
            let m = (api.compile)(spec, std::ptr::null());
            (api.delete_spec)(spec);
            m
        };
        let ptr = NonNull::new(ptr).ok_or_else(|| bad("mj_compile failed".into()))?;
        Ok(Arc::new(Self { ptr, api }))
    }

    fn size(&self, offset: usize) -> usize {
        // SAFETY: `offset` is an mjtSize field of mjModel 3.17.0 (layout test).
        let v = unsafe {
            self.ptr
                .as_ptr()
                .cast::<u8>()
                .add(offset)
                .cast::<i64>()
                .read()
        };
        usize::try_from(v).unwrap_or(0)
    }

    fn array(&self, offset: usize, len: usize) -> &[f64] {
        // SAFETY: `offset` is an mjtNum* field of mjModel 3.17.0 pointing at
        // `len` values that live as long as the model.
        unsafe {
            let p = self
                .ptr
                .as_ptr()
                .cast::<u8>()
                .add(offset)
                .cast::<*const f64>()
                .read();
            if len == 0 || p.is_null() {
                &[]
            } else {
                std::slice::from_raw_parts(p, len)
            }
        }
    }

    /// `nq`.
    #[must_use]
    pub fn nq(&self) -> usize {
        self.size(layout::model::NQ)
    }
    /// `nv`.
    #[must_use]
    pub fn nv(&self) -> usize {
        self.size(layout::model::NV)
    }
    /// `nu`.
    #[must_use]
    pub fn nu(&self) -> usize {
        self.size(layout::model::NU)
    }
    /// `na`.
    #[must_use]
    pub fn na(&self) -> usize {
        self.size(layout::model::NA)
    }
    /// `nbody` (body 0 is the world).
    #[must_use]
    pub fn nbody(&self) -> usize {
        self.size(layout::model::NBODY)
    }
    /// `nsite`.
    #[must_use]
    pub fn nsite(&self) -> usize {
        self.size(layout::model::NSITE)
    }
    /// `ntendon`.
    #[must_use]
    pub fn ntendon(&self) -> usize {
        self.size(layout::model::NTENDON)
    }
    /// `opt.timestep`.
    #[must_use]
    pub fn timestep(&self) -> f64 {
        // SAFETY: an mjtNum field of mjModel 3.17.0 (layout test).
        unsafe {
            self.ptr
                .as_ptr()
                .cast::<u8>()
                .add(layout::model::OPT_TIMESTEP)
                .cast::<f64>()
                .read()
        }
    }
    /// `qpos0`.
    #[must_use]
    pub fn qpos0(&self) -> &[f64] {
        self.array(layout::model::QPOS0, self.nq())
    }
    /// `body_mass`.
    #[must_use]
    pub fn body_mass(&self) -> &[f64] {
        self.array(layout::model::BODY_MASS, self.nbody())
    }
    /// `actuator_ctrlrange` (nu x 2, row-major).
    #[must_use]
    pub fn actuator_ctrlrange(&self) -> &[f64] {
        self.array(layout::model::ACTUATOR_CTRLRANGE, 2 * self.nu())
    }

    /// `mj_name2id(m, type, name)`, `None` when absent.
    #[must_use]
    pub fn name2id(&self, obj: c_int, name: &str) -> Option<usize> {
        let c = CString::new(name).ok()?;
        // SAFETY: a live model and a NUL-terminated name.
        let id = unsafe { (self.api.name2id)(self.ptr.as_ptr(), obj, c.as_ptr()) };
        usize::try_from(id).ok()
    }
}

/// One simulation: a shared [`Model`] and its own `mjData`.
pub struct Sim {
    model: Arc<Model>,
    data: NonNull<c_void>,
}

// SAFETY: the mjData is owned by this value alone and MuJoCo keeps no
// thread-local state for it; moving it between threads is sound.
unsafe impl Send for Sim {}

impl Drop for Sim {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_makeData / mj_copyData, deleted once.
        unsafe { (self.model.api.delete_data)(self.data.as_ptr()) }
    }
}

impl Clone for Sim {
    fn clone(&self) -> Self {
        // SAFETY: a null destination makes mj_copyData allocate a copy of
        // live data of the same model.
        let p = unsafe {
            (self.model.api.copy_data)(
                std::ptr::null_mut(),
                self.model.ptr.as_ptr(),
                self.data.as_ptr(),
            )
        };
        Self {
            model: Arc::clone(&self.model),
            data: NonNull::new(p).expect("mj_copyData: out of memory"),
        }
    }
}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Sim({:?}, time={})", self.model, self.time())
    }
}

macro_rules! data_arrays {
    ($($(#[$doc:meta])* $name:ident, $name_mut:ident, $off:ident, |$m:ident| $len:expr;)*) => {
        $(
            $(#[$doc])*
            #[must_use]
            pub fn $name(&self) -> &[f64] {
                let $m = &*self.model;
                self.array(layout::data::$off, $len)
            }
            $(#[$doc])*
            pub fn $name_mut(&mut self) -> &mut [f64] {
                let len = {
                    let $m = &*self.model;
                    $len
                };
                self.array_mut(layout::data::$off, len)
            }
        )*
    };
}

impl Sim {
    /// `MjData(model)`.
    pub fn new(model: Arc<Model>) -> Result<Self, EnvError> {
        // SAFETY: a live model.
        let p = unsafe { (model.api.make_data)(model.ptr.as_ptr()) };
        let data = NonNull::new(p).ok_or_else(|| EnvError::MujocoUnavailable {
            reason: "mj_makeData failed".into(),
        })?;
        Ok(Self { model, data })
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    fn array(&self, offset: usize, len: usize) -> &[f64] {
        // SAFETY: `offset` is an mjtNum* field of mjData 3.17.0 (layout test)
        // pointing at `len` values inside the data's arena, valid while the
        // data lives; shared borrow of self.
        unsafe {
            let p = self
                .data
                .as_ptr()
                .cast::<u8>()
                .add(offset)
                .cast::<*const f64>()
                .read();
            if len == 0 || p.is_null() {
                &[]
            } else {
                std::slice::from_raw_parts(p, len)
            }
        }
    }

    fn array_mut(&mut self, offset: usize, len: usize) -> &mut [f64] {
        // SAFETY: as `array`, with exclusive borrow of self; the mjData
        // arrays do not overlap.
        unsafe {
            let p = self
                .data
                .as_ptr()
                .cast::<u8>()
                .add(offset)
                .cast::<*mut f64>()
                .read();
            if len == 0 || p.is_null() {
                &mut []
            } else {
                std::slice::from_raw_parts_mut(p, len)
            }
        }
    }

    data_arrays! {
        /// `qpos`.
        qpos, qpos_mut, QPOS, |m| m.nq();
        /// `qvel`.
        qvel, qvel_mut, QVEL, |m| m.nv();
        /// `act`.
        act, act_mut, ACT, |m| m.na();
        /// `ctrl`.
        ctrl, ctrl_mut, CTRL, |m| m.nu();
        /// `xpos` (nbody x 3).
        xpos, xpos_mut, XPOS, |m| 3 * m.nbody();
        /// `xipos` (nbody x 3).
        xipos, xipos_mut, XIPOS, |m| 3 * m.nbody();
        /// `site_xpos` (nsite x 3).
        site_xpos, site_xpos_mut, SITE_XPOS, |m| 3 * m.nsite();
        /// `cinert` (nbody x 10).
        cinert, cinert_mut, CINERT, |m| 10 * m.nbody();
        /// `cvel` (nbody x 6).
        cvel, cvel_mut, CVEL, |m| 6 * m.nbody();
        /// `cfrc_ext` (nbody x 6).
        cfrc_ext, cfrc_ext_mut, CFRC_EXT, |m| 6 * m.nbody();
        /// `qfrc_actuator` (nv).
        qfrc_actuator, qfrc_actuator_mut, QFRC_ACTUATOR, |m| m.nv();
        /// `qfrc_constraint` (nv).
        qfrc_constraint, qfrc_constraint_mut, QFRC_CONSTRAINT, |m| m.nv();
        /// `ten_length` (ntendon).
        ten_length, ten_length_mut, TEN_LENGTH, |m| m.ntendon();
        /// `ten_velocity` (ntendon).
        ten_velocity, ten_velocity_mut, TEN_VELOCITY, |m| m.ntendon();
    }

    /// `time`.
    #[must_use]
    pub fn time(&self) -> f64 {
        // SAFETY: an mjtNum field of mjData 3.17.0 (layout test).
        unsafe {
            self.data
                .as_ptr()
                .cast::<u8>()
                .add(layout::data::TIME)
                .cast::<f64>()
                .read()
        }
    }

    /// Position of body `id` (`data.xpos[id]`).
    #[must_use]
    pub fn body_xpos(&self, id: usize) -> [f64; 3] {
        let x = &self.xpos()[3 * id..3 * id + 3];
        [x[0], x[1], x[2]]
    }

    /// `mj_resetData`.
    pub fn reset_data(&mut self) {
        // SAFETY: live model and data of that model.
        unsafe { (self.model.api.reset_data)(self.model.ptr.as_ptr(), self.data.as_ptr()) }
    }

    /// `mj_forward`.
    pub fn forward(&mut self) {
        // SAFETY: as above.
        unsafe { (self.model.api.forward)(self.model.ptr.as_ptr(), self.data.as_ptr()) }
    }

    /// `mj_step`.
    pub fn step(&mut self) {
        // SAFETY: as above.
        unsafe { (self.model.api.step)(self.model.ptr.as_ptr(), self.data.as_ptr()) }
    }

    /// `mj_rnePostConstraint` (fills `cacc`, `cfrc_int`, `cfrc_ext`).
    pub fn rne_post_constraint(&mut self) {
        // SAFETY: as above.
        unsafe {
            (self.model.api.rne_post_constraint)(self.model.ptr.as_ptr(), self.data.as_ptr());
        }
    }
}
