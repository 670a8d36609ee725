//! Checkpoints: one [`Persist::persist`] method per stateful type serves both
//! saving and loading, so the two can never drift apart.
//!
//! An [`Archive`] is either saving (it appends records) or loading (it reads
//! them back in the same order). Every record carries its name and type, so a
//! checkpoint from another configuration fails with a named
//! [`CheckpointError`] instead of loading garbage. Values round-trip bit for
//! bit (floats are stored as their bits), which is what makes a resumed run
//! write the same CSV as an uninterrupted one.
//!
//! ```
//! use hirl_core::checkpoint::{Archive, Persist, CheckpointError};
//!
//! #[derive(Default, PartialEq, Debug)]
//! struct Counter { n: u64, history: Vec<f32> }
//!
//! impl Persist for Counter {
//!     fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
//!         ar.val("n", &mut self.n)?;
//!         ar.vec("history", &mut self.history)
//!     }
//! }
//!
//! let mut a = Counter { n: 3, history: vec![0.5, -1.0] };
//! let bytes = Archive::save(&mut a).unwrap();
//! let mut b = Counter::default();
//! Archive::load(&mut b, &bytes).unwrap();
//! assert_eq!(a, b);
//! ```
//!
//! File layout: magic `b"HIRLCKP2"`, the CRC-32C of everything after it
//! (`u32`, little-endian), then records `u8` type tag, `u16` name length,
//! name, payload (scalars: little-endian bits; vectors: `u64` length, then
//! elements). Sections are `begin`/`end` records around nested values. The
//! checksum is verified before any record is read, so a damaged file
//! restores nothing.

use rand_chacha::ChaCha8Rng;
use std::path::Path;

const MAGIC: &[u8; 8] = b"HIRLCKP2";
/// The magic of the format before checksums, refused by name.
const MAGIC_V1: &[u8; 8] = b"HIRLCKP1";
/// Bytes before the first record: the magic and the checksum.
const HEADER: usize = MAGIC.len() + 4;

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("checkpoint file {path}: {message}")]
    Io { path: String, message: String },
    /// The bytes are not a checkpoint of this version.
    #[error("not a hirl checkpoint (bad magic or truncated)")]
    Format,
    /// A checkpoint of the format before checksums.
    #[error("written in hirl's checkpoint format 1 (no checksum); this build reads format 2 only")]
    OldFormat,
    /// The content does not match its checksum: the file is damaged.
    #[error("damaged: its CRC-32C is {found:08x}, the checkpoint recorded {stored:08x}")]
    Checksum { stored: u32, found: u32 },
    /// An error reading the file `path`.
    #[error("checkpoint file {path}: {error}")]
    InFile {
        path: String,
        error: Box<CheckpointError>,
    },
    /// The checkpoint has another record here than the object expects:
    /// it was written by a different configuration or version.
    #[error("checkpoint mismatch at `{at}`: expected {expected}, found {found}")]
    Mismatch {
        at: String,
        expected: String,
        found: String,
    },
    /// Loading consumed less than the whole checkpoint.
    #[error("checkpoint has {0} bytes left over after loading")]
    TrailingBytes(usize),
    /// The object cannot be checkpointed (named).
    #[error("{0} cannot be checkpointed")]
    Unsupported(String),
    /// A component rejected the loaded state.
    #[error("restoring `{at}`: {message}")]
    Invalid { at: String, message: String },
}

impl CheckpointError {
    /// An `Invalid` error at `at`.
    pub fn invalid(at: &str, message: impl std::fmt::Display) -> Self {
        Self::Invalid {
            at: at.to_string(),
            message: message.to_string(),
        }
    }
}

/// The result of checkpoint operations.
pub type Result<T> = std::result::Result<T, CheckpointError>;

/// A value type stored as fixed-size little-endian bits.
pub trait Pod: Copy {
    /// Type tag and name in error messages.
    const TAG: u8;
    const NAME: &'static str;
    /// Byte size.
    const SIZE: usize;
    /// Appends the bits.
    fn put(self, out: &mut Vec<u8>);
    /// Reads the bits (`b.len() == SIZE`).
    fn get(b: &[u8]) -> Self;
}

macro_rules! pod {
    ($t:ty, $tag:expr) => {
        impl Pod for $t {
            const TAG: u8 = $tag;
            const NAME: &'static str = stringify!($t);
            const SIZE: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(b: &[u8]) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(b);
                <$t>::from_le_bytes(a)
            }
        }
    };
}

pod!(u8, 1);
pod!(u16, 11);
pod!(u32, 2);
pod!(u64, 3);
pod!(u128, 4);
pod!(i32, 5);
pod!(i64, 6);
pod!(f32, 7);
pod!(f64, 8);

impl Pod for usize {
    const TAG: u8 = 9;
    const NAME: &'static str = "usize";
    const SIZE: usize = 8;
    fn put(self, out: &mut Vec<u8>) {
        (self as u64).put(out);
    }
    fn get(b: &[u8]) -> Self {
        u64::get(b) as usize
    }
}

impl Pod for bool {
    const TAG: u8 = 10;
    const NAME: &'static str = "bool";
    const SIZE: usize = 1;
    fn put(self, out: &mut Vec<u8>) {
        out.push(u8::from(self));
    }
    fn get(b: &[u8]) -> Self {
        b[0] != 0
    }
}

/// Tags of non-scalar records.
const VEC: u8 = 0x40;
const BYTES: u8 = 0x60;
const BEGIN: u8 = 0x70;
const END: u8 = 0x71;
const SOME: u8 = 0x72;
const NONE: u8 = 0x73;

/// Anything that can be saved into and restored from an [`Archive`].
pub trait Persist {
    /// Saves or loads every field that evolves during training, in a fixed order.
    fn persist(&mut self, ar: &mut Archive) -> Result<()>;
}

/// A checkpoint being written or read (see the module docs).
#[derive(Debug)]
pub struct Archive {
    loading: bool,
    buf: Vec<u8>,
    pos: usize,
    path: Vec<String>,
}

impl Archive {
    /// Saves `value` and returns the bytes.
    pub fn save<P: Persist + ?Sized>(value: &mut P) -> Result<Vec<u8>> {
        let mut buf = Vec::with_capacity(HEADER);
        buf.extend_from_slice(MAGIC);
        buf.extend_from_slice(&[0; 4]);
        let mut ar = Archive {
            loading: false,
            buf,
            pos: 0,
            path: Vec::new(),
        };
        value.persist(&mut ar)?;
        let crc = crc32c::crc32c(&ar.buf[HEADER..]);
        ar.buf[MAGIC.len()..HEADER].copy_from_slice(&crc.to_le_bytes());
        Ok(ar.buf)
    }

    /// Loads `value` from bytes written by [`Archive::save`] of the same type
    /// and configuration; every byte must be consumed.
    pub fn load<P: Persist + ?Sized>(value: &mut P, bytes: &[u8]) -> Result<()> {
        Self::load_owned(value, bytes.to_vec())
    }

    /// [`Archive::load`] taking the bytes (no copy of a large checkpoint).
    fn load_owned<P: Persist + ?Sized>(value: &mut P, bytes: Vec<u8>) -> Result<()> {
        if bytes.starts_with(MAGIC_V1) {
            return Err(CheckpointError::OldFormat);
        }
        if bytes.len() < HEADER || &bytes[..MAGIC.len()] != MAGIC {
            return Err(CheckpointError::Format);
        }
        let stored = u32::get(&bytes[MAGIC.len()..HEADER]);
        let found = crc32c::crc32c(&bytes[HEADER..]);
        if stored != found {
            return Err(CheckpointError::Checksum { stored, found });
        }
        let mut ar = Archive {
            loading: true,
            buf: bytes,
            pos: HEADER,
            path: Vec::new(),
        };
        value.persist(&mut ar)?;
        let left = ar.buf.len() - ar.pos;
        if left != 0 {
            return Err(CheckpointError::TrailingBytes(left));
        }
        Ok(())
    }

    /// Saves `value` to `path` atomically ([`write_atomic`]).
    pub fn save_file<P: Persist + ?Sized>(value: &mut P, path: &Path) -> Result<()> {
        let bytes = Self::save(value)?;
        let io = |e: std::io::Error| CheckpointError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        write_atomic(path, &bytes).map_err(io)
    }

    /// Loads `value` from a file written by [`Archive::save_file`]; every
    /// error but an I/O one comes as [`CheckpointError::InFile`] naming it.
    pub fn load_file<P: Persist + ?Sized>(value: &mut P, path: &Path) -> Result<()> {
        let bytes = std::fs::read(path).map_err(|e| CheckpointError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::load_owned(value, bytes).map_err(|error| CheckpointError::InFile {
            path: path.display().to_string(),
            error: Box::new(error),
        })
    }

    /// True when restoring, false when saving.
    pub fn is_loading(&self) -> bool {
        self.loading
    }

    fn at(&self, name: &str) -> String {
        let mut p = self.path.join("/");
        if !p.is_empty() {
            p.push('/');
        }
        p.push_str(name);
        p
    }

    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.buf.len() - self.pos < n {
            return Err(CheckpointError::Format);
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Writes or checks a record header.
    fn header(&mut self, tag: u8, what: &str, name: &str) -> Result<()> {
        if !self.loading {
            self.buf.push(tag);
            self.buf
                .extend_from_slice(&(name.len() as u16).to_le_bytes());
            self.buf.extend_from_slice(name.as_bytes());
            return Ok(());
        }
        let found_tag = self.take(1)?[0];
        let len = u16::get(self.take(2)?) as usize;
        let found_name = String::from_utf8_lossy(self.take(len)?).into_owned();
        if found_tag != tag || found_name != name {
            return Err(CheckpointError::Mismatch {
                at: self.at(name),
                expected: format!("{what} `{name}`"),
                found: format!("record `{found_name}` (tag {found_tag})"),
            });
        }
        Ok(())
    }

    /// One scalar.
    pub fn val<T: Pod>(&mut self, name: &str, v: &mut T) -> Result<()> {
        self.header(T::TAG, T::NAME, name)?;
        if self.loading {
            *v = T::get(self.take(T::SIZE)?);
        } else {
            v.put(&mut self.buf);
        }
        Ok(())
    }

    /// An optional scalar.
    pub fn opt_val<T: Pod + Default>(&mut self, name: &str, v: &mut Option<T>) -> Result<()> {
        let mut has = v.is_some();
        let mut x = v.unwrap_or_default();
        self.val(name, &mut has)?;
        self.val(name, &mut x)?;
        *v = has.then_some(x);
        Ok(())
    }

    /// A vector of any length (loading replaces the contents).
    pub fn vec<T: Pod>(&mut self, name: &str, v: &mut Vec<T>) -> Result<()> {
        self.header(VEC | T::TAG, "vector", name)?;
        if self.loading {
            let n = u64::get(self.take(8)?) as usize;
            let bytes = self.take(n.checked_mul(T::SIZE).ok_or(CheckpointError::Format)?)?;
            *v = bytes.chunks_exact(T::SIZE).map(T::get).collect();
        } else {
            (v.len() as u64).put(&mut self.buf);
            self.buf.reserve(v.len() * T::SIZE);
            for &x in v.iter() {
                x.put(&mut self.buf);
            }
        }
        Ok(())
    }

    /// A slice whose length is fixed by the configuration: loading checks it.
    pub fn slice<T: Pod>(&mut self, name: &str, v: &mut [T]) -> Result<()> {
        self.header(VEC | T::TAG, "vector", name)?;
        if self.loading {
            let n = u64::get(self.take(8)?) as usize;
            if n != v.len() {
                return Err(CheckpointError::Mismatch {
                    at: self.at(name),
                    expected: format!("{} values", v.len()),
                    found: format!("{n}"),
                });
            }
            let bytes = self.take(n * T::SIZE)?;
            for (x, c) in v.iter_mut().zip(bytes.chunks_exact(T::SIZE)) {
                *x = T::get(c);
            }
        } else {
            (v.len() as u64).put(&mut self.buf);
            for &x in v.iter() {
                x.put(&mut self.buf);
            }
        }
        Ok(())
    }

    /// The first `n` elements of a preallocated buffer (e.g. the filled part
    /// of a replay buffer); loading requires exactly `n` stored values.
    pub fn prefix<T: Pod>(&mut self, name: &str, v: &mut [T], n: usize) -> Result<()> {
        if n > v.len() {
            return Err(CheckpointError::invalid(
                &self.at(name),
                format!("{n} values do not fit a buffer of {}", v.len()),
            ));
        }
        self.slice(name, &mut v[..n])
    }

    /// Raw bytes (e.g. a network in `nn::io`'s format).
    pub fn bytes(&mut self, name: &str, v: &mut Vec<u8>) -> Result<()> {
        self.header(BYTES, "bytes", name)?;
        if self.loading {
            let n = u64::get(self.take(8)?) as usize;
            *v = self.take(n)?.to_vec();
        } else {
            (v.len() as u64).put(&mut self.buf);
            self.buf.extend_from_slice(v);
        }
        Ok(())
    }

    /// A nested value in a named section.
    pub fn section<P: Persist + ?Sized>(&mut self, name: &str, p: &mut P) -> Result<()> {
        self.header(BEGIN, "section", name)?;
        self.path.push(name.to_string());
        p.persist(self)?;
        self.path.pop();
        self.header(END, "end of section", name)
    }

    /// An optional value: saved as present or absent; when loading, a present
    /// value is restored into `Some` (made with `make` if it was `None`).
    pub fn option<P: Persist>(
        &mut self,
        name: &str,
        v: &mut Option<P>,
        make: impl FnOnce() -> Result<P>,
    ) -> Result<()> {
        if self.loading {
            let tag = *self.buf.get(self.pos).ok_or(CheckpointError::Format)?;
            if tag == NONE {
                self.header(NONE, "absent", name)?;
                *v = None;
                return Ok(());
            }
            self.header(SOME, "present", name)?;
            if v.is_none() {
                *v = Some(make()?);
            }
        } else if v.is_none() {
            return self.header(NONE, "absent", name);
        } else {
            self.header(SOME, "present", name)?;
        }
        match v.as_mut() {
            Some(p) => self.section(name, p),
            None => Err(CheckpointError::Format),
        }
    }

    /// An optional part whose presence the configuration fixes (an HI layer):
    /// loading a checkpoint that has it into an object without it, or the
    /// reverse, is a mismatch.
    pub fn part<P: Persist>(&mut self, name: &str, v: &mut Option<P>) -> Result<()> {
        let mut present = v.is_some();
        self.val(name, &mut present)?;
        if present != v.is_some() {
            return Err(CheckpointError::Mismatch {
                at: self.at(name),
                expected: if v.is_some() { "present" } else { "absent" }.into(),
                found: if present { "present" } else { "absent" }.into(),
            });
        }
        match v.as_mut() {
            Some(p) => self.section(name, p),
            None => Ok(()),
        }
    }

    /// A vector of persisted values whose length the configuration fixes.
    pub fn each<P: Persist>(&mut self, name: &str, items: &mut [P]) -> Result<()> {
        let mut n = items.len();
        self.val(name, &mut n)?;
        if n != items.len() {
            return Err(CheckpointError::Mismatch {
                at: self.at(name),
                expected: format!("{} items", items.len()),
                found: format!("{n}"),
            });
        }
        for (i, it) in items.iter_mut().enumerate() {
            self.section(&i.to_string(), it)?;
        }
        Ok(())
    }

    /// A value that must equal what the checkpoint holds (a configuration
    /// fingerprint: env id, algorithm, seed...).
    pub fn expect(&mut self, name: &str, value: &str) -> Result<()> {
        let mut b = value.as_bytes().to_vec();
        self.bytes(name, &mut b)?;
        if self.loading && b != value.as_bytes() {
            return Err(CheckpointError::Mismatch {
                at: self.at(name),
                expected: value.to_string(),
                found: String::from_utf8_lossy(&b).into_owned(),
            });
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` through `<path>.tmp` and a rename, so `path`
/// holds either its old content or all of `bytes`; the temporary file is
/// removed if writing it fails (e.g. a full disk).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

impl Persist for ChaCha8Rng {
    fn persist(&mut self, ar: &mut Archive) -> Result<()> {
        let mut seed = self.get_seed().to_vec();
        let mut stream = self.get_stream();
        let mut pos = self.get_word_pos();
        ar.vec("seed", &mut seed)?;
        ar.val("stream", &mut stream)?;
        ar.val("word_pos", &mut pos)?;
        if ar.is_loading() {
            let seed: [u8; 32] = seed
                .try_into()
                .map_err(|_| CheckpointError::invalid("seed", "not 32 bytes"))?;
            *self = rand::SeedableRng::from_seed(seed);
            self.set_stream(stream);
            self.set_word_pos(pos);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[derive(Debug, Default, PartialEq)]
    struct Inner {
        x: f64,
        flags: Vec<bool>,
    }
    impl Persist for Inner {
        fn persist(&mut self, ar: &mut Archive) -> Result<()> {
            ar.val("x", &mut self.x)?;
            ar.vec("flags", &mut self.flags)
        }
    }

    #[derive(Debug, Default, PartialEq)]
    struct Outer {
        n: usize,
        w: [f32; 3],
        inner: Option<Inner>,
        items: Vec<Inner>,
    }
    impl Persist for Outer {
        fn persist(&mut self, ar: &mut Archive) -> Result<()> {
            ar.val("n", &mut self.n)?;
            ar.slice("w", &mut self.w)?;
            ar.option("inner", &mut self.inner, || Ok(Inner::default()))?;
            ar.each("items", &mut self.items)
        }
    }

    fn sample() -> Outer {
        Outer {
            n: 7,
            w: [f32::NAN, -0.0, 1e-30],
            inner: Some(Inner {
                x: std::f64::consts::PI,
                flags: vec![true, false],
            }),
            items: vec![Inner::default(), Inner::default()],
        }
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let mut a = sample();
        let bytes = Archive::save(&mut a).unwrap();
        let mut b = Outer {
            items: vec![Inner::default(), Inner::default()],
            ..Outer::default()
        };
        Archive::load(&mut b, &bytes).unwrap();
        assert_eq!(a.n, b.n);
        assert_eq!(a.inner, b.inner);
        for (x, y) in a.w.iter().zip(&b.w) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(Archive::save(&mut b).unwrap(), bytes);
    }

    #[test]
    fn mismatches_are_named() {
        let bytes = Archive::save(&mut sample()).unwrap();
        let mut wrong_len = Outer::default(); // `items` holds 0, checkpoint 2
        let e = Archive::load(&mut wrong_len, &bytes).unwrap_err();
        assert!(e.to_string().contains("items"), "{e}");
        assert!(matches!(
            Archive::load(&mut sample(), &bytes[..bytes.len() - 3]),
            Err(CheckpointError::Checksum { .. })
        ));
        assert!(matches!(
            Archive::load(&mut sample(), &bytes[..5]),
            Err(CheckpointError::Format)
        ));
        assert!(matches!(
            Archive::load(&mut sample(), b"NOTACKPT"),
            Err(CheckpointError::Format)
        ));
        let mut extra = bytes.clone();
        extra.push(0);
        assert!(matches!(
            Archive::load(&mut sample(), &extra),
            Err(CheckpointError::Checksum { .. })
        ));
    }

    #[test]
    fn every_flipped_byte_is_refused_before_restoring() {
        let bytes = Archive::save(&mut sample()).unwrap();
        for i in MAGIC.len()..bytes.len() {
            let mut bad = bytes.clone();
            bad[i] ^= 0x10;
            let mut into = Outer::default();
            let e = Archive::load(&mut into, &bad).unwrap_err();
            assert!(
                matches!(e, CheckpointError::Checksum { .. }),
                "byte {i}: {e}"
            );
            assert_eq!(
                into,
                Outer::default(),
                "byte {i}: restored before the check"
            );
        }
    }

    #[test]
    fn format_1_is_refused_by_name_and_files_are_named() {
        let mut old = Archive::save(&mut sample()).unwrap();
        old[..8].copy_from_slice(MAGIC_V1);
        let e = Archive::load(&mut sample(), &old).unwrap_err();
        assert!(matches!(e, CheckpointError::OldFormat), "{e}");
        let path = std::env::temp_dir().join(format!("hirl-ckpt-{}.ckpt", std::process::id()));
        std::fs::write(&path, &old).unwrap();
        let e = Archive::load_file(&mut sample(), &path).unwrap_err();
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        assert!(e.to_string().contains("format 1"), "{e}");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_failed_atomic_write_leaves_no_temporary_file() {
        // The rename onto a non-empty folder fails after the write.
        let dir = std::env::temp_dir().join(format!("hirl-atomic-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("inside")).unwrap();
        assert!(write_atomic(&dir, b"bytes").is_err());
        let mut tmp = dir.as_os_str().to_owned();
        tmp.push(".tmp");
        assert!(!Path::new(&tmp).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn chacha_resumes_its_stream() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let _: [u64; 3] = [rng.gen(), rng.gen(), rng.gen()];
        let _: u32 = rng.gen();
        let bytes = Archive::save(&mut rng).unwrap();
        let mut other = ChaCha8Rng::seed_from_u64(99);
        Archive::load(&mut other, &bytes).unwrap();
        let a: Vec<u64> = (0..10).map(|_| rng.gen()).collect();
        let b: Vec<u64> = (0..10).map(|_| other.gen()).collect();
        assert_eq!(a, b);
    }
}
