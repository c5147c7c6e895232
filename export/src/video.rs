//! Episode videos: head-camera JPEGs decoded (at half scale where that still covers the
//! output, which skips most of the decoder's work), resized to the dataset's square size, and
//! encoded by the `ffmpeg` command (H.264, yuv420p, a key frame every 2 frames so that any
//! frame decodes fast) into one mp4 holding several episodes back to back.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::ExportError;

/// The encoder's settings, recorded in `info.json`'s video `info` block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoSettings {
    pub size: u32,
    pub fps: u32,
    /// Key-frame interval (LeRobot's default is 2).
    pub gop: u32,
    /// x264's constant rate factor.
    pub crf: u32,
}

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

/// An mp4 being written by `ffmpeg` from raw RGB frames on its standard input.
pub struct VideoWriter {
    child: Child,
    stdin: Option<ChildStdin>,
    path: PathBuf,
    frames: u64,
    frame_bytes: usize,
}

impl VideoWriter {
    /// Starts `ffmpeg` writing `path`; a clear error when the command is missing.
    pub fn create(path: &Path, s: &VideoSettings) -> Result<Self, ExportError> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| ExportError::io(dir, e))?;
        }
        let size = format!("{}x{}", s.size, s.size);
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-s", &size, "-r", &s.fps.to_string(), "-i", "-"])
            .args(["-c:v", "libx264", "-preset", "ultrafast", "-pix_fmt", "yuv420p", "-threads", "1"])
            .args(["-g", &s.gop.to_string(), "-crf", &s.crf.to_string(), "-movflags", "+faststart"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                ExportError::Encoder(format!("cannot run ffmpeg ({e}); install it (Debian: apt install ffmpeg)"))
            })?;
        let stdin = child.stdin.take();
        Ok(Self { child, stdin, path: path.to_path_buf(), frames: 0, frame_bytes: (s.size * s.size * 3) as usize })
    }

    /// Appends one `size`×`size` RGB frame.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), ExportError> {
        if rgb.len() != self.frame_bytes {
            return Err(ExportError::Encoder(format!("a frame of {} bytes, not {}", rgb.len(), self.frame_bytes)));
        }
        let stdin = self.stdin.as_mut().ok_or_else(|| ExportError::Encoder("ffmpeg's input is closed".into()))?;
        stdin.write_all(rgb).map_err(|e| ExportError::Encoder(format!("ffmpeg stopped taking frames: {e}")))?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far: the next episode starts at this frame.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Closes the input and waits for the file; ffmpeg's complaint when it failed.
    pub fn finish(mut self) -> Result<PathBuf, ExportError> {
        drop(self.stdin.take());
        let out = self.child.wait_with_output().map_err(|e| ExportError::Encoder(e.to_string()))?;
        if !out.status.success() {
            return Err(ExportError::Encoder(format!(
                "ffmpeg failed writing {}: {}",
                self.path.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        Ok(self.path)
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
