//! JPEG encoding of camera frames: what goes to the headset, the robot link and episodes.

/// Why a frame could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum JpegError {
    #[error("frame of {width}×{height} does not fit JPEG's 65535-pixel limit")]
    TooLarge { width: u32, height: u32 },
    #[error("frame buffer holds {got} bytes, {width}×{height} RGBA needs {want}")]
    WrongSize { width: u32, height: u32, got: usize, want: usize },
    #[error("JPEG encoding failed: {0}")]
    Encode(String),
}

/// Default quality: 80 keeps a 640×480 frame near 40–60 KB, small enough for 30 Hz over
/// a headset's Wi-Fi and for ten-minute episodes, with no visible blocking on the objects.
pub const DEFAULT_QUALITY: u8 = 80;

/// Encodes tightly packed RGBA8 rows into `out` (cleared first; its capacity is reused).
pub fn encode_rgba(rgba: &[u8], width: u32, height: u32, quality: u8, out: &mut Vec<u8>) -> Result<(), JpegError> {
    let (w, h) = match (u16::try_from(width), u16::try_from(height)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(JpegError::TooLarge { width, height }),
    };
    let want = width as usize * height as usize * 4;
    if rgba.len() != want {
        return Err(JpegError::WrongSize { width, height, got: rgba.len(), want });
    }
    out.clear();
    let encoder = jpeg_encoder::Encoder::new(&mut *out, quality.clamp(1, 100));
    encoder.encode(rgba, w, h, jpeg_encoder::ColorType::Rgba).map_err(|e| JpegError::Encode(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoded_frames_decode_to_the_same_picture() {
        let (w, h) = (64u32, 48u32);
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba.extend_from_slice(&[if x < w / 2 { 220 } else { 20 }, (y * 5) as u8, 60, 255]);
            }
        }
        let mut jpeg = Vec::new();
        encode_rgba(&rgba, w, h, DEFAULT_QUALITY, &mut jpeg).expect("encode");
        assert_eq!(&jpeg[..2], &[0xFF, 0xD8], "JPEG SOI marker");
        let mut dec = zune_jpeg::JpegDecoder::new(&jpeg);
        let rgb = dec.decode().expect("decode");
        let info = dec.info().expect("info");
        assert_eq!((u32::from(info.width), u32::from(info.height)), (w, h));
        let at = |x: u32, y: u32| rgb[((y * w + x) * 3) as usize];
        assert!(at(5, 20) > 190 && at(w - 5, 20) < 50, "left bright, right dark");
    }

    #[test]
    fn a_buffer_of_the_wrong_size_is_an_error() {
        let mut out = Vec::new();
        assert!(matches!(encode_rgba(&[0; 10], 4, 4, 80, &mut out), Err(JpegError::WrongSize { .. })));
        assert!(matches!(encode_rgba(&[], 70_000, 1, 80, &mut out), Err(JpegError::TooLarge { .. })));
    }
}
