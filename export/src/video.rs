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
