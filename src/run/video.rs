//! Videos of evaluation episodes: where the frames come from
//! ([`frame_source`]) and the animated GIF they go into ([`GifRecorder`],
//! the `gif` crate, pure Rust).
//!
//! Frames are Gymnasium's `render_mode="rgb_array"` pictures: from the env
//! itself where it draws them (CarRacing-box2d and
//! CarRacingContinuous-box2d: the 96x96 frame they observe), from the
//! Gymnasium bridge for bridged envs (`gym:<id>` and the paper's Box2D and
//! Atari ids), and for native envs that draw nothing but exist in Gymnasium
//! under the same id (classic control, MuJoCo v5: the same equations bit
//! for bit) from Gymnasium's env through the bridge, where the evaluation
//! then runs. Anything else is an error that says what is missing.

use super::eval::{EvalError, Watch};
use crate::config::ConfigError;
use crate::env::{self, Env, EnvError, EnvOptions, Frame, Maker, Physics};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Frames per second written in the GIF (its delays are in 1/100 s).
pub const GIF_FPS: u16 = 25;

/// Where an evaluation with a video runs.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSource {
    /// The env id to evaluate on (the request's, or `gym:<id>`).
    pub env: String,
    /// Its options (`render_mode="rgb_array"` added for the bridge).
    pub options: EnvOptions,
    /// A note for the user when the frames come from another simulator.
    pub note: Option<String>,
}

fn with_render_mode(kwargs: Option<&serde_json::Value>) -> Result<serde_json::Value, ConfigError> {
    let mut map = match kwargs {
        None | Some(serde_json::Value::Null) => serde_json::Map::new(),
        Some(serde_json::Value::Object(m)) => m.clone(),
        Some(other) => {
            return Err(ConfigError::Env(format!(
                "env kwargs must be a JSON object, not {other}"
            )))
        }
    };
    map.insert("render_mode".into(), "rgb_array".into());
    Ok(serde_json::Value::Object(map))
}

/// Where frames of `id` come from (see the module doc).
pub fn frame_source(
    id: &str,
    kwargs: Option<&serde_json::Value>,
) -> Result<FrameSource, ConfigError> {
    let registration = env::registration(id).ok();
    let bridged =
        id.starts_with("gym:") || registration.is_some_and(|r| matches!(r.make, Maker::Bridge));
    let bridge = |env: String, note| {
        Ok(FrameSource {
            env,
            options: EnvOptions {
                kwargs: Some(with_render_mode(kwargs)?),
                evaluation: true,
            },
            note,
        })
    };
    if bridged {
        if registration.is_some_and(|r| r.physics == Physics::Gymnasium("metadrive")) {
            return Err(ConfigError::Env(format!(
                "{id}: MetaDrive draws no rgb_array frames through the bridge; no video"
            )));
        }
        return bridge(id.to_string(), None);
    }
    let Some(r) = registration else {
        return Err(ConfigError::Env(format!("{id}: unknown environment")));
    };
    if draws_frames(id).map_err(|e| ConfigError::Env(e.to_string()))? {
        return Ok(FrameSource {
            env: id.to_string(),
            options: EnvOptions::default().evaluation(true),
            note: None,
        });
    }
    match r.physics {
        Physics::Native | Physics::Mujoco => bridge(
            format!("gym:{id}"),
            Some(format!(
                "{id} draws no frames here: the episodes run on Gymnasium's {id} through \
                 the bridge (the same equations, {}), which draws them",
                r.physics.describe()
            )),
        ),
        other => Err(ConfigError::Env(format!(
            "{id} draws no frames ({}) and Gymnasium has no env of that id to draw them; \
             no video",
            other.describe()
        ))),
    }
}

/// Whether the native env `id` renders (made and reset once to ask).
fn draws_frames(id: &str) -> Result<bool, EnvError> {
    let mut e = env::make(id)?;
    e.reset(Some(0))?;
    match e.render_rgb() {
        Ok(_) => Ok(true),
        Err(EnvError::Unsupported { .. }) => Ok(false),
        Err(other) => Err(other),
    }
}

/// The video file of a run: `<dir>/<env>__<algo>__<seed>.gif` (the CSV's
/// naming).
#[must_use]
pub fn video_path(dir: &Path, env: &str, algo: &str, seed: u64) -> PathBuf {
    dir.join(format!(
        "{}__{algo}__{seed}.gif",
        super::csv_log::env_in_file_name(env)
    ))
}

/// An animated GIF of one episode's frames, written as they come (to
/// `<path>.tmp`, renamed to `path` by [`GifRecorder::finish`]).
pub struct GifRecorder {
    path: PathBuf,
    episode: usize,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    size: (usize, usize),
    frames: usize,
}

impl GifRecorder {
    /// Records episode `episode` (0-based) of an evaluation into `path`.
    #[must_use]
    pub fn new(path: &Path, episode: usize) -> Self {
        Self {
            path: path.to_path_buf(),
            episode,
            encoder: None,
            size: (0, 0),
            frames: 0,
        }
    }

    fn tmp(&self) -> PathBuf {
        let mut s = self.path.as_os_str().to_owned();
        s.push(".tmp");
        PathBuf::from(s)
    }

    fn err(&self, e: impl std::fmt::Display) -> EvalError {
        EvalError::Watch(format!("video {}: {e}", self.path.display()))
    }

    /// Appends one frame (every frame must have the first one's size).
    pub fn push(&mut self, frame: &Frame) -> Result<(), EvalError> {
        let (w, h) = (frame.width, frame.height);
        let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
            return Err(self.err(format!("a {w}x{h} frame is larger than a GIF can hold")));
        };
        if self.encoder.is_none() {
            if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| self.err(e))?;
            }
            let file = File::create(self.tmp()).map_err(|e| self.err(e))?;
            let mut enc =
                gif::Encoder::new(BufWriter::new(file), w16, h16, &[]).map_err(|e| self.err(e))?;
            enc.set_repeat(gif::Repeat::Infinite)
                .map_err(|e| self.err(e))?;
            self.encoder = Some(enc);
            self.size = (w, h);
        }
        if self.size != (w, h) {
            return Err(self.err(format!(
                "frame {} is {w}x{h}, the first was {}x{}",
                self.frames + 1,
                self.size.0,
                self.size.1
            )));
        }
        let mut gif_frame = match palette(&frame.rgb) {
            Some((colours, indices)) => {
                gif::Frame::from_palette_pixels(w16, h16, indices, colours, None)
            }
            // More than 256 colours: NeuQuant's palette (color_quant).
            None => gif::Frame::from_rgb_speed(w16, h16, &frame.rgb, 10),
        };
        gif_frame.delay = 100 / GIF_FPS;
        let written = match self.encoder.as_mut() {
            Some(enc) => enc.write_frame(&gif_frame).map_err(|e| e.to_string()),
            None => Err("closed".to_string()),
        };
        written.map_err(|e| self.err(e))?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    #[must_use]
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Completes the file; returns its path (`None`: no frame came).
    pub fn finish(mut self) -> Result<Option<PathBuf>, EvalError> {
        let Some(enc) = self.encoder.take() else {
            return Ok(None);
        };
        let w = enc.into_inner().map_err(|e| self.err(e))?;
        w.into_inner()
            .map_err(|e| self.err(e.error().to_string()))?
            .sync_all()
            .map_err(|e| self.err(e))?;
        std::fs::rename(self.tmp(), &self.path).map_err(|e| self.err(e))?;
        Ok(Some(self.path.clone()))
    }
}

impl Watch for GifRecorder {
    fn after(&mut self, episode: usize, _t: u64, env: &mut dyn Env) -> Result<(), EvalError> {
        if episode == self.episode {
            let frame = env.render_rgb()?;
            self.push(&frame)?;
        }
        Ok(())
    }
}

/// The exact palette of an RGB image with at most 256 colours, and its
/// pixels as indices (`None` for more colours).
fn palette(rgb: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let mut index = std::collections::HashMap::<[u8; 3], u8>::new();
    let mut colours = Vec::new();
    let mut pixels = Vec::with_capacity(rgb.len() / 3);
    for p in rgb.chunks_exact(3) {
        let c = [p[0], p[1], p[2]];
        let i = match index.get(&c) {
            Some(&i) => i,
            None => {
                let i = u8::try_from(index.len()).ok()?;
                index.insert(c, i);
                colours.extend_from_slice(&c);
                i
            }
        };
        pixels.push(i);
    }
    Some((colours, pixels))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: usize, h: usize, f: impl Fn(usize) -> [u8; 3]) -> Frame {
        let rgb = (0..w * h).flat_map(&f).collect();
        Frame::new(w, h, rgb).unwrap()
    }

    fn decode(path: &Path) -> Vec<(u16, u16, Vec<u8>)> {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(File::open(path).unwrap()).unwrap();
        let mut out = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            out.push((f.width, f.height, f.buffer.to_vec()));
        }
        out
    }

    #[test]
    fn few_colours_round_trip_exactly_and_many_are_quantised() {
        let dir = std::env::temp_dir().join(format!("hirl-gif-{}", std::process::id()));
        let path = dir.join("v.gif");
        let mut rec = GifRecorder::new(&path, 0);
        let few = frame(7, 5, |i| [(i % 3) as u8 * 100, 20, (i % 2) as u8 * 255]);
        let many = frame(20, 20, |i| [i as u8, (i * 7) as u8, (i / 2) as u8]);
        assert!(palette(&many.rgb).is_none(), "400 colours need quantising");
        rec.push(&few).unwrap();
        let other = frame(8, 5, |_| [0, 0, 0]);
        assert!(
            rec.push(&other).is_err(),
            "a frame of another size is refused"
        );
        rec.push(&few).unwrap();
        assert_eq!(rec.frames(), 2);
        assert_eq!(rec.finish().unwrap().as_deref(), Some(path.as_path()));
        let frames = decode(&path);
        assert_eq!(frames.len(), 2);
        for (w, h, rgba) in &frames {
            assert_eq!((*w, *h), (7, 5));
            let rgb: Vec<u8> = rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            assert_eq!(rgb, few.rgb, "an exact palette keeps every pixel");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
