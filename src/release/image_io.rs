//! Images: one home for reading the head images.
//!
//! - [`dimensions`]: width and height from the header alone.
//! - [`decode`]: a lenient RGB decode for overlays and crops, bounded by the
//!   [`Limits`] (header size checked before decoding, allocations capped).
//! - [`decode_luma_strict`]: what `verify --deep` decodes (strict JPEG, luma plane),
//!   bounded the same way.
//! - [`jpeg_is_truncated`]: the ONE definition of a truncated JPEG: a scan with no
//!   end-of-image marker after it (bytes after the marker are allowed).

use crate::error::{DecodeError, Error, Result};
use crate::release::limits::{Budget, Limits};

/// Width and height from the header bytes alone (the `imagesize` crate reads the
/// PNG IHDR or the JPEG frame header without decoding); `None` when it cannot.
fn quick_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let size = imagesize::blob_size(bytes).ok()?;
    let w = u32::try_from(size.width).ok()?;
    let h = u32::try_from(size.height).ok()?;
    (w > 0 && h > 0).then_some((w, h))
}

/// Width and height from the first bytes of an image file.
pub fn dimensions(bytes: &[u8]) -> std::result::Result<(u32, u32), DecodeError> {
    if let Some(d) = quick_dimensions(bytes) {
        return Ok(d);
    }
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| DecodeError::Image(e.into()))?;
    Ok(reader.into_dimensions()?)
}

/// The bytes decoding a `width`×`height` image is estimated to hold at its
/// peak, from the header: a JPEG decoded to luma keeps its component planes
/// and output (4 bytes a pixel); any other format up to 8 bytes a pixel
/// decoded (16-bit RGBA), its 8-bit RGB copy and the luma plane (12).
pub(crate) fn decode_cost(format: Option<image::ImageFormat>, width: u32, height: u32) -> u64 {
    let pixels = u64::from(width) * u64::from(height);
    let per_pixel = if format == Some(image::ImageFormat::Jpeg) {
        4
    } else {
        12
    };
    pixels.saturating_mul(per_pixel)
}

/// Decodes an image held in memory, bounded by `limits`: the width and height
/// are read from the header first and checked with
/// [`Limits::check_image_pixels`], and the decoder itself is capped at those
/// dimensions and at 8 bytes per allowed pixel, so a header that lies cannot
/// make it allocate more. The format is taken from the bytes, not the name.
///
/// The decode waits for its share of the run's `budget` (the release's
/// [`Budget`], of [`Limits::max_decode_bytes`]; see [`Budget::reserve`]): the
/// pixels being decoded count in the same pool as the bytes read and held,
/// so threads decoding large images at once cannot together exceed it.
pub fn decode(
    path: &str,
    bytes: &[u8],
    limits: &Limits,
    budget: &Budget,
) -> Result<image::DynamicImage> {
    decode_budgeted(path, bytes, limits, Some(budget))
}

fn decode_budgeted(
    path: &str,
    bytes: &[u8],
    limits: &Limits,
    budget: Option<&Budget>,
) -> Result<image::DynamicImage> {
    let err = |e: DecodeError| Error::Decode {
        path: path.to_string(),
        source: e,
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| err(DecodeError::Image(e.into())))
    };
    let (width, height) = reader()?.into_dimensions().map_err(|e| err(e.into()))?;
    limits.check_image_pixels(path, width, height)?;
    let mut bounds = image::Limits::default();
    bounds.max_image_width = Some(width);
    bounds.max_image_height = Some(height);
    bounds.max_alloc = Some(limits.max_image_pixels.saturating_mul(8).max(1 << 20));
    let mut r = reader()?;
    if r.format() == Some(image::ImageFormat::Jpeg) && jpeg_is_truncated(bytes) {
        return Err(err(DecodeError::Truncated));
    }
    r.limits(bounds);
    let _permit = budget.map(|b| b.reserve(decode_cost(r.format(), width, height)));
    r.decode().map_err(|e| err(e.into()))
}

/// True when a JPEG has a scan (SOS, `FF DA`) with no end-of-image marker
/// (`FF D9`) after it. The decoder fills a cut-off scan with grey and reports
/// success, so truncation is checked here. Inside entropy-coded data every
/// `FF` is followed by `00` or a restart marker, so neither marker can occur
/// there by chance.
pub(crate) fn jpeg_is_truncated(bytes: &[u8]) -> bool {
    match bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]) {
        Some(sos) => !bytes[sos..].windows(2).any(|w| w == [0xFF, 0xD9]),
        None => false,
    }
}

/// What `verify --deep` decodes: a JPEG strictly to its luma plane
/// ([`jpeg_strict_decode`]); any other format through [`decode`] (bounded by
/// `limits`) and then to BT.601 luma, so it hashes like a JPEG of the same pixels.
/// The decode holds its share of the run's `budget` as [`decode`] does.
/// The error is the decoder's message (the caller names the file).
pub(crate) fn decode_luma_strict(
    path: &str,
    bytes: &[u8],
    limits: &Limits,
    budget: &Budget,
) -> std::result::Result<image::GrayImage, DecodeError> {
    let format = image::guess_format(bytes).ok();
    let (w, h) = dimensions(bytes)?;
    limits.check_image_pixels(path, w, h).map_err(refused)?;
    // Held until the luma plane is made: the decoded image and its copies
    // count against the budget shared by every thread.
    let _permit = budget.reserve(decode_cost(format, w, h));
    if format == Some(image::ImageFormat::Jpeg) {
        return jpeg_strict_decode(bytes);
    }
    match decode_budgeted(path, bytes, limits, None) {
        Ok(img) => Ok(luma_601(&img.into_rgb8())),
        Err(e) => match e {
            Error::Decode { source, .. } => Err(source),
            e => Err(refused(e)),
        },
    }
}

/// A library error as a [`DecodeError::Refused`]: an image error's message
/// (without the file's name), else the whole message.
fn refused(e: Error) -> DecodeError {
    let message = match e.unhinted() {
        Error::Image { message, .. } => message.clone(),
        Error::LimitExceeded(l) => l.unplaced(),
        e => e.to_string(),
    };
    DecodeError::Refused {
        message,
        error: Box::new(e),
    }
}

/// Decodes a JPEG with zune-jpeg in strict mode (truncated or corrupt data is an
/// error, not grey fill) to its luma plane: the decoder `verify --deep` uses.
/// Every component's entropy-coded data is still decoded (the components are
/// interleaved in the stream, and that is where damage shows); only the chroma
/// planes' reconstruction and the colour conversion are skipped, since the
/// perceptual hash reads luma.
pub fn jpeg_strict_decode(bytes: &[u8]) -> Result<image::GrayImage, DecodeError> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    use zune_core::options::DecoderOptions;
    let strict = DecoderOptions::default().set_strict_mode(true);
    let mut dec = zune_jpeg::JpegDecoder::new_with_options(
        ZCursor::new(bytes),
        strict.jpeg_set_out_colorspace(ColorSpace::Luma),
    );
    dec.decode_headers()
        .map_err(|e| DecodeError::Jpeg(format!("{e:?}")))?;
    // The decoder maps CMYK and YCCK (Adobe) only to RGB: such a JPEG is
    // converted to RGB, as every other command reads it, then to BT.601 luma.
    let four_channel = matches!(
        dec.input_colorspace(),
        Some(ColorSpace::CMYK | ColorSpace::YCCK)
    );
    if four_channel {
        dec = zune_jpeg::JpegDecoder::new_with_options(
            ZCursor::new(bytes),
            strict.jpeg_set_out_colorspace(ColorSpace::RGB),
        );
    }
    let pixels = dec
        .decode()
        .map_err(|e| DecodeError::Jpeg(format!("{e:?}")))?;
    let (w, h) = dec
        .dimensions()
        .ok_or(DecodeError::Output("no dimensions after decoding"))?;
    let w = u32::try_from(w).map_err(|_| DecodeError::Output("width too large"))?;
    let h = u32::try_from(h).map_err(|_| DecodeError::Output("height too large"))?;
    let wrong = || DecodeError::Output("decoded buffer has the wrong size");
    if four_channel {
        let rgb = image::RgbImage::from_raw(w, h, pixels).ok_or_else(wrong)?;
        return Ok(luma_601(&rgb));
    }
    image::GrayImage::from_raw(w, h, pixels).ok_or_else(wrong)
}

/// The luma plane of an RGB image with JPEG's (BT.601) weights, so that a
/// non-JPEG image hashes like a JPEG of the same pixels.
fn luma_601(img: &image::RgbImage) -> image::GrayImage {
    image::GrayImage::from_fn(img.width(), img.height(), |x, y| {
        let p = img.get_pixel(x, y).0;
        let y =
            (299 * u32::from(p[0]) + 587 * u32::from(p[1]) + 114 * u32::from(p[2]) + 500) / 1000;
        image::Luma([y as u8])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::release::limits::Limits;
    use std::io::Cursor;

    /// A fresh run budget under the default limits.
    fn run() -> Budget {
        Budget::new(&Limits::default())
    }

    fn png(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_pixel(w, h, image::Rgb([10, 20, 30]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn pixel_bound_is_checked_before_decoding() {
        let bytes = png(40, 30);
        let tight = Limits {
            max_image_pixels: 40 * 30 - 1,
            ..Limits::default()
        };
        let e = decode("a.png", &bytes, &tight, &run()).unwrap_err();
        assert!(
            matches!(
                e.unhinted(),
                Error::LimitExceeded(l) if l.path == "a.png"
                    && l.limit == crate::error::hint::Limit::ImagePixels
                    && l.got == Some(1200)
                    && l.max == 1199
            ),
            "{e:?}"
        );
        let exact = Limits {
            max_image_pixels: 40 * 30,
            ..Limits::default()
        };
        let img = decode("a.png", &bytes, &exact, &run()).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (40, 30));
        assert_eq!(img.get_pixel(39, 29).0, [10, 20, 30]);
    }

    #[test]
    fn a_header_declaring_a_huge_image_fails_without_decoding() {
        // A PNG whose IHDR claims 100000 × 100000 (10^10 pixels) over a 1×1 body:
        // the declared size is refused, whatever the body holds.
        let mut bytes = png(1, 1);
        // IHDR data starts at byte 16: width (BE u32), height (BE u32); fix its CRC.
        bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        let crc = crc32fast::hash(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = decode("big.png", &bytes, &Limits::default(), &run())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("declares 100000×100000 = 10000000000 pixels"),
            "{e}"
        );
    }

    #[test]
    fn a_truncated_jpeg_is_an_error_not_a_grey_image() {
        let img =
            image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 4, y as u8 * 5, 90]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
        let bytes = out.into_inner();
        assert_eq!(&bytes[bytes.len() - 2..], &[0xFF, 0xD9]);
        let whole = decode("a.jpg", &bytes, &Limits::default(), &run()).unwrap();
        assert_eq!((whole.width(), whole.height()), (64, 48));
        let sos = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]).unwrap();
        for cut in [bytes.len() - 2, (sos + bytes.len()) / 2] {
            let e = decode("a.jpg", &bytes[..cut], &Limits::default(), &run())
                .unwrap_err()
                .to_string();
            assert_eq!(
                e,
                "a.jpg: image: truncated JPEG: no end-of-image marker after the last scan"
            );
        }
        // Trailing bytes after the end-of-image marker are allowed.
        let mut padded = bytes.clone();
        padded.extend([0u8; 16]);
        assert!(decode("a.jpg", &padded, &Limits::default(), &run()).is_ok());
    }

    #[test]
    fn garbage_and_empty_bytes_are_errors_naming_the_file() {
        for bytes in [&b""[..], b"\xff\xd8\xff", b"not an image"] {
            let e = decode("x.jpg", bytes, &Limits::default(), &run())
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.jpg: image: "), "{e}");
        }
    }

    /// The image crate's own reading of the size (`None`: it could not read one).
    fn by_decoder(bytes: &[u8]) -> Option<(u32, u32)> {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .ok()?
            .into_dimensions()
            .ok()
    }

    fn encode(w: u32, h: u32, format: image::ImageFormat) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let mut out = Cursor::new(Vec::new());
        img.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    #[test]
    fn decode_costs_follow_the_format() {
        assert_eq!(
            decode_cost(Some(image::ImageFormat::Jpeg), 8192, 8192),
            256 << 20
        );
        assert_eq!(
            decode_cost(Some(image::ImageFormat::Png), 8192, 8192),
            768 << 20
        );
    }

    #[test]
    fn a_decode_holds_its_cost_in_the_run_budget_and_gives_it_back() {
        // 600×433 PNG: 12 bytes a pixel. Another thread's share of 3 MB under
        // a cap of 4 MB leaves no room, so the decode waits until it is given
        // back: the decode and the held bytes are one pool.
        let png = encode(600, 433, image::ImageFormat::Png);
        let png_len = png.len() as u64;
        let cost = decode_cost(Some(image::ImageFormat::Png), 600, 433);
        assert_eq!(cost, 600 * 433 * 12);
        let budget = Budget::new(&Limits {
            max_decode_bytes: 4_000_000,
            ..Limits::default()
        });
        let seen = std::sync::Mutex::new(Vec::new());
        std::thread::scope(|s| {
            let other = budget.reserve(3_000_000);
            let (budget, seen) = (&budget, &seen);
            let t = s.spawn(move || {
                // The file's bytes, held as `Release::read` holds them: a
                // holder still waits while another holder runs.
                let _bytes = budget.reserve(png.len() as u64);
                let img = decode("a.png", &png, &Limits::default(), budget).unwrap();
                seen.lock().unwrap().push("decoded");
                img.width()
            });
            std::thread::sleep(std::time::Duration::from_millis(200));
            // Still waiting for room: nothing decoded while the share is held.
            assert!(seen.lock().unwrap().is_empty());
            assert_eq!(budget.held(), 3_000_000 + png_len);
            seen.lock().unwrap().push("given back");
            drop(other);
            assert_eq!(t.join().unwrap(), 600);
        });
        assert_eq!(*seen.lock().unwrap(), ["given back", "decoded"]);
        assert_eq!(budget.held(), 0);
    }

    const CMYK: &[u8] = include_bytes!("../../fixtures/hostile/cmyk.jpg");

    #[test]
    fn a_cmyk_jpeg_decodes_converted() {
        let budget = Budget::new(&Limits::default());
        let rgb = decode("cmyk.jpg", CMYK, &Limits::default(), &budget)
            .unwrap()
            .to_rgb8();
        assert_eq!(rgb.dimensions(), (64, 48));
        let luma = decode_luma_strict("cmyk.jpg", CMYK, &Limits::default(), &budget).unwrap();
        assert_eq!(luma.dimensions(), (64, 48));
        // Adobe CMYK is stored inverted: block (0, 0) holds C 0, M 0, Y 40, K 30.
        assert_eq!(rgb.get_pixel(0, 0).0, [225, 225, 190]);
        assert_eq!(rgb.get_pixel(63, 47).0, [27, 49, 190]);
        // The strict luma is the luma of the RGB every other command reads.
        assert_eq!(luma, luma_601(&rgb));
    }

    #[test]
    fn header_sizes_agree_with_the_decoder() {
        for (w, h) in [(1, 1), (150, 201), (600, 433), (1031, 77)] {
            for f in [image::ImageFormat::Jpeg, image::ImageFormat::Png] {
                let b = encode(w, h, f);
                assert_eq!(quick_dimensions(&b), Some((w, h)), "{f:?}");
                assert_eq!(by_decoder(&b), Some((w, h)));
                assert_eq!(dimensions(&b).ok(), Some((w, h)));
            }
        }
    }

    #[test]
    fn jpeg_segments_before_the_frame_are_skipped() {
        let b = encode(321, 123, image::ImageFormat::Jpeg);
        // An APP1 segment of 5000 bytes and two fill bytes after SOI.
        let mut app1 = vec![0xFF, 0xFF, 0xFF, 0xE1];
        app1.extend(5002u16.to_be_bytes());
        app1.extend(std::iter::repeat_n(0xAB, 5000));
        let mut spliced = b[..2].to_vec();
        spliced.extend(&app1);
        spliced.extend(&b[2..]);
        // Fill bytes before a marker are legal; whichever path reads them, the size is right.
        assert_eq!(dimensions(&spliced).ok(), Some((321, 123)));
        assert_eq!(by_decoder(&spliced), Some((321, 123)));
        let mut plain = b[..2].to_vec();
        plain.extend(&app1[2..]);
        plain.extend(&b[2..]);
        assert_eq!(quick_dimensions(&plain), Some((321, 123)));
        // Cut inside the APP1 segment: no answer here, and the decoder fails too.
        assert_eq!(quick_dimensions(&spliced[..3000]), None);
        assert!(dimensions(&spliced[..3000]).is_err());
        assert!(dimensions(b"not an image").is_err());
        assert!(dimensions(&[0xFF, 0xD8, 0xFF, 0xD9]).is_err());
    }
}
