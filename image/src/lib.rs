//! Head-camera frames as policies take them: a JPEG decoded at the smallest DCT scale that
//! still covers the output and area-resized to a square, and a cache that decodes each frame
//! once however many plans' histories hold it. Shared by the export (what training sees) and
//! every policy host (what deployment sees), so both see the same pixels, and kept apart from
//! the export's arrow and parquet so that hosting a policy does not link them.

use asa_robot::robot::CameraFrame;

/// A 640×480 (or any) JPEG as a `size`×`size` RGB image.
pub fn decode_resized(jpeg: &[u8], size: u32, out: &mut Vec<u8>) -> Result<(), String> {
    let mut d = jpeg_decoder::Decoder::new(jpeg);
    d.read_info().map_err(|e| format!("not a JPEG: {e}"))?;
    let info = d.info().ok_or("not a JPEG")?;
    // The smallest DCT scale that still has at least `size` pixels each way.
    let (w0, h0) = (u32::from(info.width), u32::from(info.height));
    let mut scale = 1;
    while scale < 8 && w0 / (scale * 2) >= size && h0 / (scale * 2) >= size {
        scale *= 2;
    }
    let (w, h) = d.scale((w0 / scale) as u16, (h0 / scale) as u16).map_err(|e| format!("JPEG scale: {e}"))?;
    let pixels = d.decode().map_err(|e| format!("JPEG decode: {e}"))?;
    let info = d.info().ok_or("not a JPEG")?;
    let rgb: Vec<u8> = match info.pixel_format {
        jpeg_decoder::PixelFormat::RGB24 => pixels,
        jpeg_decoder::PixelFormat::L8 => pixels.iter().flat_map(|&l| [l, l, l]).collect(),
        other => return Err(format!("unsupported JPEG pixel format {other:?}")),
    };
    resize_area(&rgb, u32::from(w), u32::from(h), size, size, out);
    Ok(())
}

/// Area-averaging resize of an RGB image (each output pixel the mean of the input it covers).
pub fn resize_area(src: &[u8], sw: u32, sh: u32, dw: u32, dh: u32, out: &mut Vec<u8>) {
    out.clear();
    out.resize((dw * dh * 3) as usize, 0);
    let (fx, fy) = (sw as f64 / dw as f64, sh as f64 / dh as f64);
    // Input span and weights per output column, shared by every row.
    let spans = |n: u32, f: f64, limit: u32| -> Vec<Vec<(usize, f64)>> {
        (0..n)
            .map(|o| {
                let (a, b) = (o as f64 * f, (o as f64 + 1.0) * f);
                let mut v = Vec::new();
                let mut i = a.floor() as u32;
                while (i as f64) < b && i < limit {
                    let w = (b.min(i as f64 + 1.0) - a.max(i as f64)).max(0.0);
                    if w > 0.0 {
                        v.push((i as usize, w));
                    }
                    i += 1;
                }
                v
            })
            .collect()
    };
    let (cols, rows) = (spans(dw, fx, sw), spans(dh, fy, sh));
    let stride = sw as usize * 3;
    for (oy, row) in rows.iter().enumerate() {
        for (ox, col) in cols.iter().enumerate() {
            let mut acc = [0.0f64; 3];
            let mut total = 0.0;
            for &(y, wy) in row {
                for &(x, wx) in col {
                    let w = wx * wy;
                    let p = y * stride + x * 3;
                    for c in 0..3 {
                        acc[c] += w * f64::from(src[p + c]);
                    }
                    total += w;
                }
            }
            let o = (oy * dw as usize + ox) * 3;
            for c in 0..3 {
                out[o + c] = (acc[c] / total.max(1e-12)).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// A head frame as the policy takes it: decoded and resized to `size`×`size` RGB.
fn image(frame: &CameraFrame, size: u32) -> Result<Vec<u8>, String> {
    let mut rgb = Vec::new();
    decode_resized(&frame.jpeg, size, &mut rgb).map_err(|e| format!("head frame: {e}"))?;
    Ok(rgb)
}

/// Decoded head frames by (capture time, sequence): a history frame is in several plans'
/// observations (one per second for 5 s) and is decoded once.
#[derive(Debug, Default)]
pub struct FrameCache {
    frames: std::collections::VecDeque<(FrameKey, std::sync::Arc<Vec<u8>>)>,
}

/// A frame's identity in the cache: (capture time, sequence).
type FrameKey = (u64, u64);

impl FrameCache {
    /// Frames kept: the current one and the 5 history frames, with room to spare.
    const KEEP: usize = 12;

    /// The frame decoded at `size`×`size`, from the cache or decoded now.
    pub fn get(&mut self, f: &CameraFrame, size: u32) -> Result<std::sync::Arc<Vec<u8>>, String> {
        let key = (f.capture_time_ns, f.sequence);
        if let Some((_, rgb)) = self.frames.iter().find(|(k, _)| *k == key) {
            return Ok(rgb.clone());
        }
        let rgb = std::sync::Arc::new(image(f, size)?);
        self.frames.push_back((key, rgb.clone()));
        while self.frames.len() > Self::KEEP {
            self.frames.pop_front();
        }
        Ok(rgb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_resize_keeps_flat_colour_and_averages_blocks() {
        let src: Vec<u8> = (0..4 * 4).flat_map(|_| [10u8, 200, 30]).collect();
        let mut out = Vec::new();
        resize_area(&src, 4, 4, 3, 3, &mut out);
        assert!(out.chunks(3).all(|p| p == [10, 200, 30]));
        // 2×1 → 1×1: the mean of a black and a white pixel.
        resize_area(&[0, 0, 0, 255, 255, 255], 2, 1, 1, 1, &mut out);
        assert_eq!(out, vec![128, 128, 128]);
    }
}
