//! An RGBA image in memory and its PNG encoding.

use std::io::Write;
use std::path::Path;

use crate::error::{RenderError, Result};

/// PNG compression level. Frame sequences take `Fastest`; a single image
/// (the joint plot, the workspace) takes the default, `Fast`.
///
/// Measured (`docs/benchmarks-history.md`, 2026-12-20, one core of a 2.0 GHz
/// Intel Xeon): a rendered 640 × 480 frame took 0.71 ms and 63.8 KB at
/// `Fastest` against 1.87 ms and 60.4 KB at `Fast`; a 1920 × 1080 frame
/// 6.0 ms and 261 KB against 18.1 ms and 248 KB. On a flat chart `Fastest`
/// files are about twice as large (393 against 190 KB for the joint plot).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PngCompression {
    /// Fastest encoding: every row's Sub filter (each byte less the one a
    /// pixel to its left), then DEFLATE's fastest mode (`fdeflate`). The
    /// pixels are the same at every level; only the size and the time differ.
    Fastest,
    /// Fast encoding: the filter chosen row by row (the png crate's
    /// adaptive filter), then DEFLATE's fastest mode.
    #[default]
    Fast,
    /// The png crate's default level.
    Balanced,
    /// Smallest files, slowest.
    High,
}

impl PngCompression {
    fn apply<W: Write>(self, enc: &mut png::Encoder<'_, W>) {
        match self {
            PngCompression::Fastest => {
                // `set_compression` also sets the filter, so the filter comes after it.
                enc.set_compression(png::Compression::Fast);
                enc.set_filter(png::Filter::Sub);
            }
            PngCompression::Fast => enc.set_compression(png::Compression::Fast),
            PngCompression::Balanced => enc.set_compression(png::Compression::Balanced),
            PngCompression::High => enc.set_compression(png::Compression::High),
        }
    }
}

/// An 8-bit sRGB RGBA image, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The RGBA bytes of pixel (`x`, `y`).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Blends `color` over pixel (`x`, `y`) with coverage `alpha` (0–255); outside pixels are skipped.
    pub(crate) fn blend(&mut self, x: i64, y: i64, color: [u8; 3], alpha: u8) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = ((y as u64 * u64::from(self.width) + x as u64) * 4) as usize;
        let a = u32::from(alpha);
        for (dst, c) in self.rgba[i..i + 3].iter_mut().zip(color) {
            *dst = ((u32::from(c) * a + u32::from(*dst) * (255 - a) + 127) / 255) as u8;
        }
    }

    /// Fills a rectangle with `color` at coverage `alpha`.
    pub(crate) fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, color: [u8; 3], alpha: u8) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.blend(xx, yy, color, alpha);
            }
        }
    }

    /// Encodes the image as PNG into `w`.
    ///
    /// # Errors
    /// [`RenderError::Encode`] when the encoder fails (for example on a write error).
    pub fn write_png(&self, w: impl Write, compression: PngCompression) -> Result<()> {
        let enc_err = |e: png::EncodingError| RenderError::Encode {
            what: "PNG",
            message: e.to_string(),
        };
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        compression.apply(&mut enc);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = enc.write_header().map_err(enc_err)?;
        writer.write_image_data(&self.rgba).map_err(enc_err)?;
        writer.finish().map_err(enc_err)
    }

    /// Writes the image as a PNG file at `path` (replacing a file there). A
    /// write that fails removes what it wrote; committing several outputs
    /// together (write aside, then rename) is the caller's job.
    ///
    /// # Errors
    /// [`RenderError::Io`] or [`RenderError::Encode`].
    pub fn save_png(&self, path: impl AsRef<Path>, compression: PngCompression) -> Result<()> {
        let path = path.as_ref();
        let result = std::fs::File::create(path)
            .map_err(|e| RenderError::io(path, e))
            .and_then(|f| {
                let mut w = std::io::BufWriter::new(f);
                self.write_png(&mut w, compression)?;
                std::io::Write::flush(&mut w).map_err(|e| RenderError::io(path, e))
            });
        if result.is_err() {
            let _ = std::fs::remove_file(path);
        }
        result
    }

    /// Reads a PNG file into an RGBA image (for golden-image tests and tools).
    ///
    /// # Errors
    /// [`RenderError::Io`] or [`RenderError::Encode`] for unreadable or non-RGBA-convertible files.
    pub fn load_png(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|e| RenderError::io(path, e))?;
        Self::read_png(std::io::BufReader::new(file), &path.display())
    }

    /// Decodes a PNG stream into an RGBA image; `name` labels its errors.
    fn read_png(
        stream: impl std::io::BufRead + std::io::Seek,
        name: &dyn std::fmt::Display,
    ) -> Result<Image> {
        let dec_err = |e: png::DecodingError| RenderError::Encode {
            what: "PNG",
            message: format!("{name}: {e}"),
        };
        let mut dec = png::Decoder::new(stream);
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
        let mut reader = dec.read_info().map_err(dec_err)?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| RenderError::Encode {
                what: "PNG",
                message: "image too large".into(),
            })?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(dec_err)?;
        buf.truncate(info.buffer_size());
        if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
            return Err(RenderError::Encode {
                what: "PNG",
                message: format!("{name}: not 8-bit RGBA after expansion"),
            });
        }
        Ok(Image {
            width: info.width,
            height: info.height,
            rgba: buf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_compression_level_gives_back_the_same_pixels() {
        // Flat areas, a gradient, noise and partial alpha (a fixed LCG).
        let (width, height) = (97u32, 61u32);
        let mut state = 0x853C_49E6_748F_EA9Bu64;
        let mut rgba = Vec::new();
        for y in 0..height {
            for x in 0..width {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let noise = (state >> 40) as u8;
                rgba.extend(match (x / 25, y / 20) {
                    (0, _) => [40, 90, 200, 255],
                    (1, _) => [(x * 2) as u8, (y * 4) as u8, 128, 255],
                    (2, _) => [noise, noise.rotate_left(3), noise ^ 0x5A, 255],
                    _ => [noise, 200, 7, noise | 1],
                });
            }
        }
        let img = Image {
            width,
            height,
            rgba,
        };
        let mut encoded = Vec::new();
        for level in [
            PngCompression::Fastest,
            PngCompression::Fast,
            PngCompression::Balanced,
            PngCompression::High,
        ] {
            let mut bytes = Vec::new();
            img.write_png(&mut bytes, level).unwrap();
            let label = format!("{level:?}");
            let decoded = Image::read_png(std::io::Cursor::new(&bytes), &label).unwrap();
            assert_eq!(decoded, img, "{level:?}");
            encoded.push(bytes);
        }
        // The Sub filter on every row is not what the adaptive filter picks for this image.
        assert_ne!(encoded[0], encoded[1]);
    }
}
