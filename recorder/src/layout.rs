//! Where episodes live under `--data DIR`:
//!
//! ```text
//! DIR/episodes/<task>/<YYYYmmdd-HHMMSS>_<task>_<config>_<NNNN>.mcap          finished
//! DIR/episodes/<task>/<YYYYmmdd-HHMMSS>_<task>_<config>_<NNNN>.mcap.partial  being written / crashed
//! DIR/trash/<task>/…                                                         discarded or deleted
//! DIR/trash/recovered/…                                                      originals of recovered partials
//! ```
//!
//! Why: one folder per task keeps listings and dataset exports per task simple; the UTC start
//! time first makes `ls` chronological; task and config in the name let a human find the
//! "croissant left" runs without tools; `NNNN` is the episode index (from the metadata).
//! The trash is a sibling of `episodes/` on the same filesystem, so moving there is an atomic
//! rename, and nothing is ever deleted by ASA itself.

use std::path::{Path, PathBuf};

/// Suffix of a file that is being written or was left by a crash.
pub const PARTIAL_SUFFIX: &str = ".mcap.partial";

pub fn episodes_dir(data: &Path) -> PathBuf {
    data.join("episodes")
}

pub fn trash_dir(data: &Path) -> PathBuf {
    data.join("trash")
}

/// Keeps file names portable: letters, digits, `-` and `_`; anything else becomes `-`.
pub fn sanitize(s: &str) -> String {
    let out: String =
        s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '-' }).collect();
    if out.is_empty() { "unknown".into() } else { out }
}

/// `<YYYYmmdd-HHMMSS>_<task>_<config>_<NNNN>` (no extension), in UTC.
pub fn episode_stem(task: &str, config: &str, episode_index: u64, start_unix_ns: u64) -> String {
    format!("{}_{}_{}_{:04}", utc_stamp(start_unix_ns), sanitize(task), sanitize(config), episode_index)
}

/// `YYYYmmdd-HHMMSS` in UTC, without a date library (civil-from-days, H. Hinnant).
pub fn utc_stamp(unix_ns: u64) -> String {
    let secs = unix_ns / 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rem / 3600, (rem / 60) % 60, rem % 60)
}

/// Now, in Unix nanoseconds.
pub fn now_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// The finished name of a partial file (`x.mcap.partial` → `x.mcap`).
pub fn finished_path(partial: &Path) -> PathBuf {
    let s = partial.to_string_lossy();
    match s.strip_suffix(".partial") {
        Some(base) => PathBuf::from(base),
        None => partial.with_extension("mcap"),
    }
}

pub fn is_partial(path: &Path) -> bool {
    path.to_string_lossy().ends_with(PARTIAL_SUFFIX)
}

/// If `path` lies in `DIR/episodes/...`, returns `DIR`.
pub fn data_dir_of(path: &Path) -> Option<PathBuf> {
    let mut p = path.parent();
    while let Some(dir) = p {
        if dir.file_name().is_some_and(|n| n == "episodes") {
            return dir.parent().map(Path::to_path_buf);
        }
        p = dir.parent();
    }
    None
}

/// Where `path` (inside `DIR/episodes/`) goes in the trash: the same relative path under
/// `DIR/trash/`, with `-1`, `-2`, … appended if that name is taken (never overwrite).
pub fn trash_path_for(data: &Path, path: &Path) -> PathBuf {
    let rel = path
        .strip_prefix(episodes_dir(data))
        .map(Path::to_path_buf)
        .unwrap_or_else(|_| PathBuf::from(path.file_name().map(|n| n.to_os_string()).unwrap_or_default()));
    unique(trash_dir(data).join(rel))
}

/// `path`, or `path` with `-N` inserted before its extensions if it exists.
pub fn unique(path: PathBuf) -> PathBuf {
    if !path.exists() {
        return path;
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let (stem, ext) = match name.find('.') {
        Some(i) => (name[..i].to_string(), name[i..].to_string()),
        None => (name.clone(), String::new()),
    };
    for n in 1.. {
        let candidate = path.with_file_name(format!("{stem}-{n}{ext}"));
        if !candidate.exists() {
            return candidate;
        }
    }
    unreachable!("some suffix is free")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_and_names() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        // 2024-02-29 12:34:56 UTC
        assert_eq!(utc_stamp(1_709_210_096_000_000_000), "20240229-123456");
        assert_eq!(episode_stem("can disposal", "right/back", 7, 0), "19700101-000000_can-disposal_right-back_0007");
        assert_eq!(finished_path(Path::new("/a/b.mcap.partial")), PathBuf::from("/a/b.mcap"));
        assert_eq!(data_dir_of(Path::new("/d/episodes/t/x.mcap")), Some(PathBuf::from("/d")));
        assert_eq!(data_dir_of(Path::new("/d/x.mcap")), None);
    }
}
