//! Text in the PNG figures and overlays, shaped and drawn here rather than by
//! plotters (whose text path maps one character to one glyph, which leaves
//! Bengali as boxes or as letters in the wrong order).
//!
//! Two fonts are embedded, both under the SIL Open Font Licence
//! (`assets/fonts/OFL.txt`): a subset of Noto Sans (Latin, Greek, punctuation,
//! `° ± × …`) and a subset of Noto Sans Bengali (`assets/fonts/subset.sh` makes
//! them). A string is cut into runs by script, each run is shaped by rustybuzz
//! with the font that covers it, and the glyph ids it returns are rasterised
//! from their outlines (ab_glyph) with anti-aliasing. SVG output names the same
//! families ([`FAMILIES`]) and leaves the shaping to the viewer.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, Glyph, GlyphId, PxScale};

/// Noto Sans Regular, subset (see `assets/fonts/subset.sh`).
pub(crate) static LATIN_FONT: &[u8] =
    include_bytes!("../../assets/fonts/NotoSans-Regular-subset.ttf");
/// Noto Sans Bengali Regular, subset.
pub(crate) static BENGALI_FONT: &[u8] =
    include_bytes!("../../assets/fonts/NotoSansBengali-Regular-subset.ttf");

/// The CSS font families SVG figures name, Latin first.
pub const FAMILIES: &str = "Noto Sans, Noto Sans Bengali, sans-serif";

/// Which embedded font a glyph comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// Noto Sans.
    Latin,
    /// Noto Sans Bengali.
    Bengali,
}

/// One glyph of a shaped string: its font, its glyph id (0 is `.notdef`, the
/// box a font draws for a character it lacks) and where its origin lies, in
/// pixels from the string's origin on the baseline (y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedGlyph {
    /// The font.
    pub face: Face,
    /// The glyph id in that font.
    pub id: u16,
    /// Horizontal offset, pixels.
    pub x: f32,
    /// Vertical offset, pixels.
    pub y: f32,
}

/// A shaped string at one size.
#[derive(Debug, Clone, PartialEq)]
pub struct Shaped {
    /// The glyphs, in visual order.
    pub glyphs: Vec<PlacedGlyph>,
    /// The advance width, pixels.
    pub width: f32,
    /// Height above the baseline, pixels (the Latin font's ascender).
    pub ascent: f32,
    /// Depth below the baseline, pixels (positive; the deeper of the two fonts).
    pub descent: f32,
    /// The size it was shaped at (the Latin font's ascender-to-descender height).
    pub px: f32,
}

impl Shaped {
    /// Line height: ascent plus descent.
    pub fn height(&self) -> f32 {
        self.ascent + self.descent
    }

    /// How many glyphs are `.notdef` (characters neither font covers).
    pub fn notdef(&self) -> usize {
        self.glyphs.iter().filter(|g| g.id == 0).count()
    }
}

struct Fonts {
    latin: FontRef<'static>,
    bengali: FontRef<'static>,
    rb_latin: rustybuzz::Face<'static>,
    rb_bengali: rustybuzz::Face<'static>,
}

fn fonts() -> Option<&'static Fonts> {
    static FONTS: OnceLock<Option<Fonts>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            Some(Fonts {
                latin: FontRef::try_from_slice(LATIN_FONT).ok()?,
                bengali: FontRef::try_from_slice(BENGALI_FONT).ok()?,
                rb_latin: rustybuzz::Face::from_slice(LATIN_FONT, 0)?,
                rb_bengali: rustybuzz::Face::from_slice(BENGALI_FONT, 0)?,
            })
        })
        .as_ref()
}

/// True when the embedded fonts parse (they always do; checked once).
pub(crate) fn available() -> bool {
    fonts().is_some()
}

/// Characters shaped with the Bengali font: the Bengali block, the dandas and
/// the joiners that steer conjuncts.
fn is_bengali(c: char) -> bool {
    matches!(
        c,
        '\u{0980}'..='\u{09FF}' | '\u{0964}' | '\u{0965}' | '\u{200C}' | '\u{200D}'
    )
}

/// Cuts `text` into runs of one face. Spaces and combining marks stay with the
/// run they follow, so a Bengali word is shaped as one cluster sequence.
fn runs(text: &str) -> Vec<(Face, &str)> {
    let mut out: Vec<(Face, &str)> = Vec::new();
    let mut start = 0;
    let mut cur: Option<Face> = None;
    for (i, c) in text.char_indices() {
        let face = if is_bengali(c) {
            Face::Bengali
        } else if c == ' ' || c == '\u{00A0}' {
            cur.unwrap_or(Face::Latin)
        } else {
            Face::Latin
        };
        match cur {
            Some(f) if f != face => {
                out.push((f, &text[start..i]));
                start = i;
                cur = Some(face);
            }
            None => cur = Some(face),
            _ => {}
        }
    }
    if let Some(f) = cur {
        out.push((f, &text[start..]));
    }
    out
}

/// Shapes `text` at `px` pixels (the Latin font's line height, as plotters
/// sizes its fonts). Control characters are dropped. Left to right: the
/// release's names are Latin or Bengali, both written that way.
pub fn shape(text: &str, px: f32) -> Shaped {
    let px = if px.is_finite() {
        px.clamp(1.0, 2048.0)
    } else {
        12.0
    };
    // Noto Sans 2.x has no U+2212 MINUS SIGN: its hyphen-minus stands in.
    let clean: String = text
        .chars()
        .filter(|c| !c.is_control())
        .map(|c| if c == '\u{2212}' { '-' } else { c })
        .collect();
    let Some(f) = fonts() else {
        return Shaped {
            glyphs: Vec::new(),
            width: 0.0,
            ascent: px,
            descent: 0.0,
            px,
        };
    };
    // One units-to-pixels factor for both fonts (both have 1000 units per em), so
    // a Bengali letter and a Latin one of the same size sit on one line.
    let k = px / f.latin.height_unscaled();
    let mut glyphs = Vec::new();
    let mut pen = 0.0f32;
    for (face, run) in runs(&clean) {
        let rb = match face {
            Face::Latin => &f.rb_latin,
            Face::Bengali => &f.rb_bengali,
        };
        let mut buf = rustybuzz::UnicodeBuffer::new();
        buf.push_str(run);
        buf.guess_segment_properties();
        buf.set_direction(rustybuzz::Direction::LeftToRight);
        let out = rustybuzz::shape(rb, &[], buf);
        for (info, pos) in out.glyph_infos().iter().zip(out.glyph_positions()) {
            glyphs.push(PlacedGlyph {
                face,
                id: u16::try_from(info.glyph_id).unwrap_or(0),
                x: pen + pos.x_offset as f32 * k,
                y: -(pos.y_offset as f32) * k,
            });
            pen += pos.x_advance as f32 * k;
        }
    }
    let descent = f
        .latin
        .descent_unscaled()
        .min(f.bengali.descent_unscaled())
        .abs()
        * k;
    Shaped {
        glyphs,
        width: pen,
        ascent: f.latin.ascent_unscaled() * k,
        descent,
        px,
    }
}

/// Rasterises `shaped` with its origin on the baseline at `(x, y)`: calls
/// `put(px, py, coverage)` for every pixel the glyphs cover (coverage in
/// `(0, 1]`). Pixels may lie outside any target; the caller clips.
pub(crate) fn rasterise(shaped: &Shaped, (x, y): (f32, f32), mut put: impl FnMut(i32, i32, f32)) {
    let Some(f) = fonts() else { return };
    let k = shaped.px / f.latin.height_unscaled();
    for g in &shaped.glyphs {
        let font = match g.face {
            Face::Latin => &f.latin,
            Face::Bengali => &f.bengali,
        };
        let s = k * font.height_unscaled();
        let glyph = Glyph {
            id: GlyphId(g.id),
            scale: PxScale { x: s, y: s },
            position: ab_glyph::point(x + g.x, y + g.y),
        };
        if let Some(o) = font.outline_glyph(glyph) {
            let b = o.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            o.draw(|gx, gy, c| {
                if c > 0.0 {
                    put(bx + gx as i32, by + gy as i32, c.min(1.0));
                }
            });
        }
    }
}

/// Where a line of text is anchored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// The point is the left end (or centre, or right end) of the line...
    Left,
    /// ...its centre...
    Center,
    /// ...its right end.
    Right,
}

/// Vertical anchor of a line of text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// The point is the top of the line box...
    Top,
    /// ...its middle...
    Middle,
    /// ...its bottom.
    Bottom,
}

/// The baseline origin of `shaped` anchored at `at`.
pub fn origin(shaped: &Shaped, at: (f32, f32), h: Align, v: VAlign) -> (f32, f32) {
    let x = match h {
        Align::Left => at.0,
        Align::Center => at.0 - shaped.width / 2.0,
        Align::Right => at.0 - shaped.width,
    };
    let y = match v {
        VAlign::Top => at.1 + shaped.ascent,
        VAlign::Middle => at.1 + (shaped.ascent - shaped.descent) / 2.0,
        VAlign::Bottom => at.1 - shaped.descent,
    };
    (x, y)
}

/// Draws `text` at `px` pixels onto an RGB image in `color`, anchored at `at`,
/// blending by coverage and clipping to the image. Returns what was drawn.
pub fn draw_rgb(
    img: &mut image::RgbImage,
    text: &str,
    px: f32,
    at: (f32, f32),
    (h, v): (Align, VAlign),
    color: [u8; 3],
) -> Shaped {
    let shaped = shape(text, px);
    let o = origin(&shaped, at, h, v);
    let (w, ht) = img.dimensions();
    rasterise(&shaped, o, |x, y, c| {
        if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < ht {
            let p = img.get_pixel_mut(x as u32, y as u32);
            for (d, s) in p.0.iter_mut().zip(color) {
                *d = (f32::from(*d) * (1.0 - c) + f32::from(s) * c).round() as u8;
            }
        }
    });
    shaped
}

/// Breaks `text` into lines no wider than `max_width` pixels at `px`: at spaces
/// where it can, else after `_`, `-` or `.`, else between any two characters
/// (never inside a Bengali cluster: a vowel sign or virama stays with its
/// letter). Nothing is dropped; a single character wider than the line gets a
/// line of its own.
pub fn wrap(text: &str, px: f32, max_width: f32) -> Vec<String> {
    let width = |s: &str| shape(s, px).width;
    let mut lines = Vec::new();
    let mut rest: &str = text.trim();
    while !rest.is_empty() {
        if width(rest) <= max_width {
            lines.push(rest.to_string());
            break;
        }
        // Candidate break points: byte offsets where a line may end.
        let cuts: Vec<usize> = rest
            .char_indices()
            .skip(1)
            .filter(|&(i, c)| !is_mark(c) && !prev_is_virama_or_joiner(rest, i))
            .map(|(i, _)| i)
            .collect();
        let fits = |i: usize| width(rest[..i].trim_end()) <= max_width;
        // The longest prefix that fits (binary search on the monotone widths).
        let (mut lo, mut hi) = (0usize, cuts.len());
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if fits(cuts[mid - 1]) {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        let best = if lo == 0 {
            cuts.first().copied().unwrap_or(rest.len())
        } else {
            let limit = cuts[lo - 1];
            // Prefer a space, then a separator, in the fitting prefix.
            // (Only past half the line, so that a line is not left nearly empty.)
            let good = |i: usize| i * 2 >= limit && i < rest.len();
            let after = |i: usize| i + 1;
            rest[..limit]
                .rfind(' ')
                .map(after)
                .filter(|&i| good(i))
                .or_else(|| {
                    rest[..limit]
                        .rfind(['_', '-', '.'])
                        .map(after)
                        .filter(|&i| good(i))
                })
                .unwrap_or(limit)
        };
        lines.push(rest[..best].trim_end().to_string());
        rest = rest[best..].trim_start();
    }
    if lines.is_empty() {
        lines.push(String::new());
    }
    lines
}

/// Combining marks (Bengali vowel signs, virama, nukta, candrabindu…).
fn is_mark(c: char) -> bool {
    matches!(c,
        '\u{0300}'..='\u{036F}'
        | '\u{0981}'..='\u{0983}'
        | '\u{09BC}'
        | '\u{09BE}'..='\u{09CD}'
        | '\u{09D7}'
        | '\u{09E2}'..='\u{09E3}'
        | '\u{09FE}'
        | '\u{200C}'
        | '\u{200D}')
}

fn prev_is_virama_or_joiner(s: &str, i: usize) -> bool {
    s[..i]
        .chars()
        .next_back()
        .is_some_and(|c| matches!(c, '\u{09CD}' | '\u{200C}' | '\u{200D}'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_split_by_script() {
        assert_eq!(
            runs("রহিম_1.jpg"),
            vec![(Face::Bengali, "রহিম"), (Face::Latin, "_1.jpg")]
        );
        assert_eq!(
            runs("yaw 3 রহিম করিম x"),
            vec![
                (Face::Latin, "yaw 3 "),
                (Face::Bengali, "রহিম করিম "),
                (Face::Latin, "x")
            ]
        );
        assert!(runs("").is_empty());
    }

    #[test]
    fn bengali_shapes_without_notdef() {
        let s = shape("রহিম", 20.0);
        assert!(s.glyphs.iter().all(|g| g.face == Face::Bengali));
        // র হ ি ম: four characters, the vowel sign i is reordered before হ.
        assert_eq!(s.glyphs.len(), 4, "{:?}", s.glyphs);
        assert_eq!(s.notdef(), 0);
        assert!(s.width > 20.0 && s.width < 80.0, "{}", s.width);
        // A conjunct: ক্ষ shapes to fewer glyphs than its three characters.
        let k = shape("ক্ষ", 20.0);
        assert_eq!(k.notdef(), 0);
        assert!(k.glyphs.len() < 3, "{:?}", k.glyphs);
        // Latin punctuation the figures use.
        assert_eq!(shape("Δ1.5° ±2 × … −3", 14.0).notdef(), 0);
        // A character neither font has is .notdef, and counted.
        assert_eq!(shape("漢", 14.0).notdef(), 1);
    }

    #[test]
    fn drawn_pixels_lie_in_the_text_box() {
        let mut img = image::RgbImage::from_pixel(120, 40, image::Rgb([0, 0, 0]));
        let s = draw_rgb(
            &mut img,
            "রহিম",
            24.0,
            (4.0, 4.0),
            (Align::Left, VAlign::Top),
            [255, 255, 255],
        );
        let lit: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] > 128)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(lit.len() > 40, "{}", lit.len());
        let right = 4.0 + s.width + 2.0;
        assert!(lit.iter().all(|&(x, y)| (x as f32) <= right && y < 40));
    }

    #[test]
    fn wrap_keeps_every_character() {
        let t = "yaw 12.3 Baul_singer_at_Kushtia_with_a_long_name_0.jpg";
        let lines = wrap(t, 14.0, 90.0);
        assert!(lines.len() >= 3, "{lines:?}");
        assert_eq!(lines.concat().replace(' ', ""), t.replace(' ', ""));
        for l in &lines {
            assert!(
                shape(l, 14.0).width <= 90.0 || l.chars().count() == 1,
                "{l}"
            );
        }
        // Bengali: a vowel sign never starts a line.
        let b = wrap("রহিমকরিমরহিমকরিম", 14.0, 30.0);
        assert!(b.len() > 1, "{b:?}");
        assert!(b.iter().all(|l| !l.starts_with(is_mark)), "{b:?}");
        assert_eq!(b.concat(), "রহিমকরিমরহিমকরিম");
        assert_eq!(wrap("", 14.0, 30.0), vec![String::new()]);
    }
}
