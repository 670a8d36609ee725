//! [`Frame`]: one RGB picture of an environment ([`super::Env::render_rgb`]),
//! what a video is made of.

use super::EnvError;

/// An RGB image, row-major, 3 bytes a pixel (Gymnasium's `rgb_array`:
/// shape `(height, width, 3)`, uint8).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `height * width * 3` bytes.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A frame of `width` x `height` from its bytes; errors unless there are
    /// `width * height * 3` of them.
    pub fn new(width: usize, height: usize, rgb: Vec<u8>) -> Result<Self, EnvError> {
        if width == 0 || height == 0 || rgb.len() != width * height * 3 {
            return Err(EnvError::BufferLength {
                what: "frame",
                got: rgb.len(),
                expected: width * height * 3,
            });
        }
        Ok(Self { width, height, rgb })
    }
}
