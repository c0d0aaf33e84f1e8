//! Text drawn onto the read-back image with the bundled DejaVu Sans Mono (fontdue).

use std::collections::HashMap;
use std::sync::{OnceLock, RwLock};

use crate::image::Image;

/// DejaVu Sans Mono, shipped under the Bitstream Vera licence (`assets/DejaVu-LICENSE.txt`).
pub(crate) const FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");

struct Glyph {
    metrics: fontdue::Metrics,
    coverage: Vec<u8>,
}

/// A rasterising font with a glyph cache shared between threads.
pub(crate) struct Text {
    font: fontdue::Font,
    cache: RwLock<HashMap<(char, u32), Glyph>>,
}

/// A font size in pixels for text on a `width`-pixel image: about 48 characters of mono text per line width.
pub(crate) fn size_for_width(width: u32) -> f32 {
    (width as f32 / 48.0).clamp(10.0, 32.0).round()
}

impl Text {
    fn new() -> Option<Self> {
        let font = fontdue::Font::from_bytes(FONT_TTF, fontdue::FontSettings::default()).ok()?;
        Some(Text {
            font,
            cache: RwLock::new(HashMap::new()),
        })
    }

    /// The shared font, or `None` if the bundled font failed to parse.
    pub fn shared() -> Option<&'static Text> {
        static TEXT: OnceLock<Option<Text>> = OnceLock::new();
        TEXT.get_or_init(Text::new).as_ref()
    }

    /// Line height at `px` pixels.
    pub fn line_height(&self, px: f32) -> f32 {
        self.font
            .horizontal_line_metrics(px)
            .map_or(px * 1.2, |m| m.new_line_size)
    }

    fn ascent(&self, px: f32) -> f32 {
        self.font
            .horizontal_line_metrics(px)
            .map_or(px, |m| m.ascent)
    }

    fn with_glyph<R>(&self, c: char, px: f32, f: impl FnOnce(&Glyph) -> R) -> R {
        let key = (c, px.to_bits());
        if let Ok(cache) = self.cache.read()
            && let Some(g) = cache.get(&key)
        {
            return f(g);
        }
        let (metrics, coverage) = self.font.rasterize(c, px);
        let g = Glyph { metrics, coverage };
        let r = f(&g);
        if let Ok(mut cache) = self.cache.write() {
            cache.insert(key, g);
        }
        r
    }

    /// Width of `s` at `px` pixels.
    pub fn width(&self, s: &str, px: f32) -> f32 {
        s.chars()
            .map(|c| self.with_glyph(c, px, |g| g.metrics.advance_width))
            .sum()
    }

    /// Draws `s` at `px` pixels with its top-left corner at (`x`, `y`) in `color` (sRGB bytes).
    pub fn draw(&self, img: &mut Image, x: f32, y: f32, s: &str, px: f32, color: [u8; 3]) {
        let baseline = y + self.ascent(px);
        let mut pen = x;
        for c in s.chars() {
            self.with_glyph(c, px, |g| {
                let m = &g.metrics;
                let left = (pen + m.xmin as f32).round() as i64;
                let top = (baseline - m.height as f32 - m.ymin as f32).round() as i64;
                for row in 0..m.height {
                    for col in 0..m.width {
                        let a = g.coverage[row * m.width + col];
                        if a > 0 {
                            img.blend(left + col as i64, top + row as i64, color, a);
                        }
                    }
                }
                pen += m.advance_width;
            });
        }
    }
}

impl Image {
    /// Writes `s` in the bundled DejaVu Sans Mono at `px` pixels with its
    /// top-left corner at (`x`, `y`) in `color` (sRGB bytes), anti-aliased
    /// over what is there (captions for contact sheets and tools); glyphs
    /// outside the image are clipped. Returns the text's width in pixels, or
    /// `None` (drawing nothing) if the bundled font failed to load.
    pub fn draw_text(&mut self, x: f32, y: f32, s: &str, px: f32, color: [u8; 3]) -> Option<f32> {
        let text = Text::shared()?;
        text.draw(self, x, y, s, px, color);
        Some(text.width(s, px))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_inside_its_box_and_clipped_at_the_edges() {
        let mut img = Image {
            width: 60,
            height: 20,
            rgba: [255u8; 4].repeat(60 * 20),
        };
        let w = img.draw_text(2.0, 2.0, "Ps 1.0", 11.0, [0, 0, 0]);
        // Mono text: six advances of 0.6 em.
        assert!(
            w.is_some_and(|w| (w - 6.0 * 0.602 * 11.0).abs() < 0.5),
            "{w:?}"
        );
        let dark: Vec<(u32, u32)> = (0..20)
            .flat_map(|y| (0..60).map(move |x| (x, y)))
            .filter(|&(x, y)| img.pixel(x, y)[0] < 128)
            .collect();
        assert!(dark.len() > 30, "{}", dark.len());
        assert!(
            dark.iter()
                .all(|&(x, y)| (2..44).contains(&x) && (2..16).contains(&y))
        );
        // Partly or wholly outside: no panic, only what is inside is drawn.
        img.draw_text(50.0, -5.0, "clipped", 11.0, [0, 0, 0]);
        img.draw_text(-1e6, 1e6, "far", 11.0, [0, 0, 0]);
    }
}
