//! The shape of a batch row that holds an image: channels, height, width
//! and the order in which they are stored.
//!
//! Every network input and activation in this crate is a `(batch, features)`
//! matrix; an image layer reads each row as an image of this shape. Layers
//! write channels-last ([`ImageLayout::Hwc`]), because a convolution as one
//! matrix product yields `(positions, channels)`; the first layer also reads
//! channels-first rows ([`ImageLayout::Chw`], Gymnasium's stacked Atari
//! frames), so no transpose of the observation is needed.

use super::{NnError, Result};

/// Order of an image's values in a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageLayout {
    /// `(height, width, channels)`, channels fastest (an RGB frame as
    /// Gymnasium gives it; every image layer's output).
    Hwc,
    /// `(channels, height, width)`, columns fastest (PyTorch's order;
    /// Gymnasium's `FrameStackObservation` of grey Atari frames).
    Chw,
}

/// Channels, height and width of an image and its layout in a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageShape {
    /// Number of channels.
    pub channels: usize,
    /// Height in pixels.
    pub height: usize,
    /// Width in pixels.
    pub width: usize,
    /// Order of the values.
    pub layout: ImageLayout,
}

impl ImageShape {
    /// A shape with every dimension at least 1.
    pub fn new(channels: usize, height: usize, width: usize, layout: ImageLayout) -> Result<Self> {
        for (name, v) in [
            ("image channels", channels),
            ("image height", height),
            ("image width", width),
        ] {
            if v == 0 {
                return Err(NnError::param(name, v, ">= 1"));
            }
        }
        Ok(Self {
            channels,
            height,
            width,
            layout,
        })
    }

    /// The image an environment's observation shape describes, if it is
    /// one: a 3-D shape whose last dimension has at most 4 entries is
    /// `(height, width, channels)` (Gymnasium's RGB frames, e.g. CarRacing's
    /// `[96, 96, 3]`), else one whose first dimension has at most 4 is
    /// `(channels, height, width)` (stacked grey frames, `[4, 84, 84]`).
    /// Any other shape (vectors, 3-D arrays with no small end) is `None`.
    pub fn from_observation_shape(shape: &[usize]) -> Option<Self> {
        match *shape {
            [h, w, c] if (1..=4).contains(&c) => Self::new(c, h, w, ImageLayout::Hwc).ok(),
            [c, h, w] if (1..=4).contains(&c) => Self::new(c, h, w, ImageLayout::Chw).ok(),
            _ => None,
        }
    }

    /// Number of values of one image.
    pub fn len(&self) -> usize {
        self.channels * self.height * self.width
    }

    /// Never true: every dimension is at least 1.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(channel, row, column)` strides of the layout.
    pub fn strides(&self) -> (usize, usize, usize) {
        match self.layout {
            ImageLayout::Hwc => (1, self.width * self.channels, self.channels),
            ImageLayout::Chw => (self.height * self.width, self.width, 1),
        }
    }

    /// Offset of value `(c, y, x)` in a row.
    pub fn index(&self, c: usize, y: usize, x: usize) -> usize {
        let (cs, ys, xs) = self.strides();
        c * cs + y * ys + x * xs
    }
}
