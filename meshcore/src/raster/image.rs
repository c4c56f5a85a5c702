//! Images and feature maps: `height x width x channels` values, row-major, rows top to bottom,
//! sampled bilinearly with pixel `(row, col)` centred at `(col + 0.5, row + 0.5)`.

use super::RasterError;

/// An image or feature map of `f32` values (colours usually in `[0, 1]`).
///
/// ```
/// use meshcore::raster::Image;
/// let mut img = Image::new(2, 1, 1);
/// img.pixel_mut(0, 1)[0] = 1.0;
/// // Half-way between the two pixel centres.
/// assert_eq!(img.bilinear(1.0, 0.5), vec![0.5]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Values per pixel.
    pub channels: usize,
    /// `height * width * channels` values.
    pub data: Vec<f32>,
}

impl Image {
    /// An image of zeros.
    pub fn new(width: usize, height: usize, channels: usize) -> Self {
        Image {
            width,
            height,
            channels,
            data: vec![0.0; width * height * channels],
        }
    }

    /// An image from its values, checked: the sizes must match, every value must be finite.
    pub fn from_data(
        width: usize,
        height: usize,
        channels: usize,
        data: Vec<f32>,
    ) -> Result<Self, RasterError> {
        let image = Image {
            width,
            height,
            channels,
            data,
        };
        image.check()?;
        if let Some(i) = image.data.iter().position(|x| !x.is_finite()) {
            let p = i / channels;
            return Err(RasterError::Image(format!(
                "pixel (row {}, col {}) has a non-finite value",
                p / width,
                p % width
            )));
        }
        Ok(image)
    }

    /// Checks that the sizes are non-zero and describe the values (the fields are public).
    pub(crate) fn check(&self) -> Result<(), RasterError> {
        let n = self
            .width
            .checked_mul(self.height)
            .and_then(|n| n.checked_mul(self.channels));
        if n != Some(self.data.len()) || n == Some(0) {
            return Err(RasterError::Image(format!(
                "{} x {} x {} does not describe {} values",
                self.width,
                self.height,
                self.channels,
                self.data.len()
            )));
        }
        Ok(())
    }

    /// The values of pixel `(row, col)`.
    pub fn pixel(&self, row: usize, col: usize) -> &[f32] {
        let i = (row * self.width + col) * self.channels;
        &self.data[i..i + self.channels]
    }

    /// The values of pixel `(row, col)`, mutable.
    pub fn pixel_mut(&mut self, row: usize, col: usize) -> &mut [f32] {
        let i = (row * self.width + col) * self.channels;
        &mut self.data[i..i + self.channels]
    }

    /// The bilinear interpolation at the image point `(x, y)` (pixels, centres at `+0.5`),
    /// clamped to the border pixels outside.
    pub fn bilinear(&self, x: f64, y: f64) -> Vec<f32> {
        let mut out = vec![0.0; self.channels];
        self.bilinear_into(x, y, &mut out);
        out
    }

    /// [`Image::bilinear`] into `out` (`channels` values).
    #[inline]
    pub fn bilinear_into(&self, x: f64, y: f64, out: &mut [f32]) {
        let (c0, c1, tx) = axis(x, self.width);
        let (r0, r1, ty) = axis(y, self.height);
        let (tx, ty) = (tx as f32, ty as f32);
        let w = [
            (1.0 - tx) * (1.0 - ty),
            tx * (1.0 - ty),
            (1.0 - tx) * ty,
            tx * ty,
        ];
        let ch = self.channels;
        let row = |r: usize| &self.data[r * self.width * ch..(r + 1) * self.width * ch];
        let (top, bottom) = (row(r0), row(r1));
        let p = [
            &top[c0 * ch..c0 * ch + ch],
            &top[c1 * ch..c1 * ch + ch],
            &bottom[c0 * ch..c0 * ch + ch],
            &bottom[c1 * ch..c1 * ch + ch],
        ];
        for (k, o) in out.iter_mut().enumerate().take(ch) {
            *o = w[0] * p[0][k] + w[1] * p[1][k] + w[2] * p[2][k] + w[3] * p[3][k];
        }
    }
}

/// The two pixel indices around coordinate `x` of an axis `n` pixels long and the weight of the
/// second, clamped at the ends.
fn axis(x: f64, n: usize) -> (usize, usize, f64) {
    let s = x - 0.5;
    if s.is_nan() || s <= 0.0 {
        return (0, 0, 0.0);
    }
    let last = (n - 1) as f64;
    if s >= last {
        return (n - 1, n - 1, 0.0);
    }
    let i = s as usize;
    (i, i + 1, s - i as f64)
}
