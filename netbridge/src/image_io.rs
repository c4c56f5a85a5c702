//! Image files: PNG (8 or 16 bits; grey, grey and alpha, RGB, RGBA) and JPEG read into a
//! [`meshcore::raster::Image`] with values in `[0, 1]` and the file's channels; PNG or JPEG
//! written from one (values clamped to `[0, 1]`, 8 bits; [`write_image`] picks by extension).
//!
//! ```
//! use meshcore::raster::Image;
//! let path = std::env::temp_dir().join(format!("netbridge-doc-{}.png", std::process::id()));
//! let img = Image::from_data(2, 1, 3, vec![1.0, 0.0, 0.0, 0.0, 0.5, 1.0]).unwrap();
//! netbridge::image_io::write_png(&path, &img).unwrap();
//! let back = netbridge::image_io::read_image(&path).unwrap();
//! assert_eq!((back.width, back.height, back.channels), (2, 1, 3));
//! assert!((back.pixel(0, 1)[1] - 0.5).abs() < 1.0 / 255.0);
//! std::fs::remove_file(&path).unwrap();
//! ```

use image::{ExtendedColorType, ImageFormat, ImageReader, Limits};
use meshcore::raster::Image;
use std::path::Path;

/// The largest image read: width and height at most this many pixels.
pub const MAX_SIDE: u32 = 16384;

/// Why an image file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The file is not a PNG or JPEG this reader decodes, or is damaged, or too large.
    #[error("{path}: {message}")]
    Decode {
        /// The file.
        path: String,
        /// What the decoder said.
        message: String,
    },
    /// The image cannot be written as a PNG.
    #[error("{path}: {message}")]
    Encode {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

/// Reads a PNG or JPEG file (the format found from its first bytes).
pub fn read_image(path: &Path) -> Result<Image, ImageError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ImageError::Io {
        path: name.clone(),
        source,
    })?;
    decode_image(&bytes, &name)
}

/// Decodes PNG or JPEG bytes (the format found from their first bytes); `name` names them in
/// errors.
pub fn decode_image(bytes: &[u8], name: &str) -> Result<Image, ImageError> {
    let decode = |message: String| ImageError::Decode {
        path: name.to_string(),
        message,
    };
    let mut reader = ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|source| ImageError::Io {
            path: name.to_string(),
            source,
        })?;
    match reader.format() {
        Some(ImageFormat::Png | ImageFormat::Jpeg) => {}
        _ => return Err(decode("not a PNG or JPEG file".into())),
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(4 << 30);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| decode(e.to_string()))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let channels = usize::from(img.color().channel_count());
    let data: Vec<f32> = match channels {
        1 => img.to_luma32f().into_raw(),
        2 => img.to_luma_alpha32f().into_raw(),
        3 => img.to_rgb32f().into_raw(),
        _ => img.to_rgba32f().into_raw(),
    };
    Image::from_data(w, h, channels.min(4), data).map_err(|e| decode(e.to_string()))
}

/// The two encoders [`write_image`] chooses from.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Png,
    Jpeg,
}

/// Writes `image` (1 to 4 channels: grey, grey and alpha, RGB, RGBA) as an 8-bit PNG.
pub fn write_png(path: &Path, image: &Image) -> Result<(), ImageError> {
    write_as(path, image, Format::Png)
}

/// Writes `image` as a JPEG (quality 95) when `path` ends in `.jpg` / `.jpeg`, else as a PNG. A
/// JPEG has no alpha: grey and alpha becomes grey, RGBA becomes RGB.
pub fn write_image(path: &Path, image: &Image) -> Result<(), ImageError> {
    let jpeg = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"));
    write_as(path, image, if jpeg { Format::Jpeg } else { Format::Png })
}

fn write_as(path: &Path, image: &Image, format: Format) -> Result<(), ImageError> {
    let name = path.display().to_string();
    let encode_err = |message: String| ImageError::Encode {
        path: name.clone(),
        message,
    };
    // The colour type written and the channels of each pixel kept.
    let (color, keep) = match (format, image.channels) {
        (Format::Png, 1) => (ExtendedColorType::L8, 1),
        (Format::Png, 2) => (ExtendedColorType::La8, 2),
        (Format::Png, 3) => (ExtendedColorType::Rgb8, 3),
        (Format::Png, 4) => (ExtendedColorType::Rgba8, 4),
        (Format::Jpeg, 1 | 2) => (ExtendedColorType::L8, 1),
        (Format::Jpeg, 3 | 4) => (ExtendedColorType::Rgb8, 3),
        (Format::Png, n) => return Err(encode_err(format!("{n} channels: a PNG holds 1 to 4"))),
        (Format::Jpeg, n) => return Err(encode_err(format!("{n} channels: a JPEG holds 1 or 3"))),
    };
    let max_side = if format == Format::Jpeg {
        65535
    } else {
        u32::MAX
    };
    let (w, h) = match (u32::try_from(image.width), u32::try_from(image.height)) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 && w <= max_side && h <= max_side => (w, h),
        _ => {
            return Err(encode_err(format!(
                "{} x {} pixels",
                image.width, image.height
            )))
        }
    };
    let bytes: Vec<u8> = if keep == image.channels {
        image.data.iter().map(|&x| to_byte(x)).collect()
    } else {
        image
            .data
            .chunks(image.channels)
            .flat_map(|p| p[..keep].iter().map(|&x| to_byte(x)))
            .collect()
    };
    let file = std::fs::File::create(path).map_err(|source| ImageError::Io {
        path: name.clone(),
        source,
    })?;
    let mut out = std::io::BufWriter::new(file);
    let written = match format {
        Format::Png => image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new_with_quality(
                &mut out,
                image::codecs::png::CompressionType::Fast,
                image::codecs::png::FilterType::Adaptive,
            ),
            &bytes,
            w,
            h,
            color,
        ),
        Format::Jpeg => image::ImageEncoder::write_image(
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95),
            &bytes,
            w,
            h,
            color,
        ),
    };
    written.map_err(|e| encode_err(e.to_string()))?;
    std::io::Write::flush(&mut out).map_err(|source| ImageError::Io { path: name, source })
}

/// A mask as a one-channel PNG: 255 where `on`, 0 elsewhere.
pub fn write_mask_png(
    path: &Path,
    width: usize,
    height: usize,
    on: &[bool],
) -> Result<(), ImageError> {
    let data = on.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
    let img = Image {
        width,
        height,
        channels: 1,
        data,
    };
    write_png(path, &img)
}

/// `x` in `[0, 1]` as a byte, rounded; NaN as 0.
fn to_byte(x: f32) -> u8 {
    if x.is_nan() {
        return 0;
    }
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("netbridge-image-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn png_round_trips_every_channel_count_and_jpeg_reads() {
        for ch in 1..=4 {
            let data: Vec<f32> = (0..5 * 3 * ch).map(|i| (i % 256) as f32 / 255.0).collect();
            let img = Image::from_data(5, 3, ch, data).unwrap();
            let p = tmp(&format!("c{ch}.png"));
            write_png(&p, &img).unwrap();
            let back = read_image(&p).unwrap();
            assert_eq!(back, img, "{ch} channels");
        }
        // A JPEG written by write_image: a flat colour decodes to about itself (alpha dropped).
        let p = tmp("flat.jpg");
        let rgba: Vec<f32> = [200.0 / 255.0, 100.0 / 255.0, 50.0 / 255.0, 0.5].repeat(16 * 16);
        write_image(&p, &Image::from_data(16, 16, 4, rgba).unwrap()).unwrap();
        assert!(std::fs::read(&p).unwrap().starts_with(&[0xFF, 0xD8]));
        let back = read_image(&p).unwrap();
        assert_eq!((back.width, back.height, back.channels), (16, 16, 3));
        for (k, want) in [200.0, 100.0, 50.0].iter().enumerate() {
            assert!((back.pixel(7, 9)[k] * 255.0 - want).abs() < 3.0);
        }
    }

    #[test]
    fn damaged_and_foreign_files_are_errors_naming_the_file() {
        let p = tmp("not.png");
        std::fs::write(&p, b"GIF89a and then nothing").unwrap();
        let e = read_image(&p).unwrap_err().to_string();
        assert!(e.contains("not.png") && e.contains("PNG or JPEG"), "{e}");
        let img = Image::from_data(4, 4, 3, vec![0.5; 48]).unwrap();
        let good = tmp("good.png");
        write_png(&good, &img).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let cut = tmp("cut.png");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(read_image(&cut), Err(ImageError::Decode { .. })));
        assert!(matches!(
            read_image(&tmp("missing.png")),
            Err(ImageError::Io { .. })
        ));
        let five = Image {
            width: 1,
            height: 1,
            channels: 5,
            data: vec![0.0; 5],
        };
        assert!(matches!(
            write_png(&tmp("x.png"), &five),
            Err(ImageError::Encode { .. })
        ));
    }
}
