//! Which Vuer client generation a session speaks, from what the client says about itself, so
//! that the scene it is sent holds only elements it can render.
//!
//! A client renders each scene element by looking its tag up in its component table; a tag it
//! does not know falls through to react-three-fiber, which throws ("R3F: Head is not part of
//! the THREE namespace!") and takes the whole page down — no VR button, no poses. What each
//! generation's bundle knows and sends (read from the PyPI wheels' `client_build/`, and seen
//! in Chromium with an emulated Quest 3):
//!
//! | generation | first message | MotionControllers | Hands | Head |
//! |---|---|---|---|---|
//! | 0.0.32rc7 (OpenTeleVision) | none of its own: its INIT is dropped (below) | no | yes | no |
//! | 0.0.60 (xr_teleoperate / televuer) | CAMERA_MOVE: its INIT is dropped (below) | yes | yes | no (head by CAMERA_MOVE) |
//! | 0.0.98+ (vuer 0.1.x) | INIT `value: {client, pkgVersion, …}` | yes | yes | yes |
//!
//! Both 0.0.x bundles do call `sendMsg({etype: "INIT"})` in their socket's `onOpen`, but their
//! `sendMsg` returns early unless the socket's `readyState` is truthy, and the one it reads is
//! from the render before the socket opened (CONNECTING = 0): the INIT never leaves the page.
//! So a client whose first message is not INIT (or that says nothing within `INIT_WAIT` of the
//! session) is a 0.0.x client, and so is one that sends a bare INIT. It gets the 0.0.60 scene,
//! the generation of the teleop projects that drive arms with controllers; an OpenTeleVision
//! client says what it is in its socket URL (`?ws=…&vuer=0.0.32rc7`), which wins over
//! everything else.

use std::fmt;

/// A client generation, by the scene elements it can render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Generation {
    /// 0.0.32rc7 and older (OpenTeleVision): hand tracking only, head by CAMERA_MOVE.
    HandsOnly,
    /// 0.0.33 – 0.0.97 (0.0.60: xr_teleoperate, televuer): controllers and hands, head by
    /// CAMERA_MOVE; no `Head` element.
    Controllers,
    /// 0.0.98 and newer (bundled with vuer 0.1.x): controllers, hands and the `Head` element
    /// that makes the client send HEAD_MOVE.
    Current,
}

impl Generation {
    /// The generation of a client from its INIT (`client` and `pkgVersion` of its value, both
    /// absent in a bare INIT) and the version named in its socket URL (`vuer=`), which wins.
    pub fn from_init(client: Option<&str>, version: Option<&str>, url_hint: Option<&str>) -> Generation {
        if let Some(v) = url_hint.and_then(parse_version) {
            return Self::of_version(v);
        }
        match version.and_then(parse_version) {
            Some(v) => Self::of_version(v),
            // INIT with client info arrived with the generation that knows `Head`.
            None if client.is_some() => Generation::Current,
            None => Generation::Controllers,
        }
    }

    /// The generation of a client whose first message was not INIT, or that sent nothing at
    /// first: a 0.0.x client (see the module's notes), unless its socket URL says otherwise.
    pub fn without_init(url_hint: Option<&str>) -> Generation {
        url_hint.and_then(parse_version).map_or(Generation::Controllers, Self::of_version)
    }

    fn of_version(v: (u32, u32, u32)) -> Generation {
        if v <= (0, 0, 32) {
            Generation::HandsOnly
        } else if v < (0, 0, 98) {
            Generation::Controllers
        } else {
            Generation::Current
        }
    }

    /// Whether the client renders a `MotionControllers` element (and so sends CONTROLLER_MOVE).
    pub fn has_controllers(self) -> bool {
        self != Generation::HandsOnly
    }

    /// Whether the client renders a `Head` element (and so sends HEAD_MOVE).
    pub fn has_head(self) -> bool {
        self == Generation::Current
    }
}

impl fmt::Display for Generation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Generation::HandsOnly => "0.0.32 (hands only)",
            Generation::Controllers => "0.0.60 (no Head element)",
            Generation::Current => "0.0.98+",
        })
    }
}

/// `major.minor.patch` from a version such as `0.0.32rc7` or `0.1.6` (the digits leading each
/// part; a missing part is 0); `None` when the first part has no digits.
fn parse_version(s: &str) -> Option<(u32, u32, u32)> {
    let mut parts = s.trim().trim_start_matches('v').split('.').map(|p| {
        let digits: String = p.chars().take_while(char::is_ascii_digit).collect();
        digits.parse::<u32>().ok()
    });
    let major = parts.next().flatten()?;
    let minor = parts.next().flatten().unwrap_or(0);
    let patch = parts.next().flatten().unwrap_or(0);
    Some((major, minor, patch))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_parse_as_their_leading_digits() {
        assert_eq!(parse_version("0.0.32rc7"), Some((0, 0, 32)));
        assert_eq!(parse_version("0.0.102"), Some((0, 0, 102)));
        assert_eq!(parse_version("v0.1"), Some((0, 1, 0)));
        assert_eq!(parse_version("browser"), None);
        assert_eq!(parse_version(""), None);
    }

    #[test]
    fn each_generation_from_what_its_client_sends() {
        // 0.1.6's bundle: INIT {client: "browser", pkg: "@vuer-ai/vuer", pkgVersion: "0.0.102"}.
        assert_eq!(Generation::from_init(Some("browser"), Some("0.0.102"), None), Generation::Current);
        // Client info without a version: the generation that sends info knows Head.
        assert_eq!(Generation::from_init(Some("browser"), None, None), Generation::Current);
        // 0.0.60 and 0.0.32rc7 both send a bare INIT.
        assert_eq!(Generation::from_init(None, None, None), Generation::Controllers);
        // The socket URL tells the one a bare INIT cannot.
        assert_eq!(Generation::from_init(None, None, Some("0.0.32rc7")), Generation::HandsOnly);
        assert_eq!(Generation::from_init(None, None, Some("0.0.60")), Generation::Controllers);
        assert_eq!(Generation::from_init(Some("browser"), Some("0.0.102"), Some("0.0.60")), Generation::Controllers);
        // A hint that is no version is ignored.
        assert_eq!(Generation::from_init(None, None, Some("old")), Generation::Controllers);
        // 0.0.x bundles drop their own INIT: no INIT is a 0.0.x client, Head left out.
        assert_eq!(Generation::without_init(None), Generation::Controllers);
        assert_eq!(Generation::without_init(Some("0.0.32rc7")), Generation::HandsOnly);
        assert_eq!(Generation::without_init(Some("0.1.6")), Generation::Current);
        assert!(!Generation::HandsOnly.has_controllers() && !Generation::HandsOnly.has_head());
        assert!(Generation::Controllers.has_controllers() && !Generation::Controllers.has_head());
        assert!(Generation::Current.has_controllers() && Generation::Current.has_head());
    }
}
