//! What the environment decides for every call, in both modes: which
//! mode (`RSA_ACCEL`), whether ray masks apply (`RSA_EMBREE_MASKS`), and
//! which triangle test a scene gets (`RSA_EMBREE_TRIANGLES`).

use std::sync::OnceLock;

use rsa::scene::TriangleTest;

use super::abi::*;

/// The accelerator name of `RSA_ACCEL` (before any `:` or `;`).
pub fn accel_name() -> String {
    let v = std::env::var("RSA_ACCEL").unwrap_or_default();
    v.split([':', ';']).next().unwrap_or("").trim().to_string()
}

/// Whether the process is in passthrough mode (`RSA_ACCEL=embree`),
/// decided once.
pub fn passthrough() -> bool {
    static PASSTHROUGH: OnceLock<bool> = OnceLock::new();
    *PASSTHROUGH.get_or_init(|| accel_name() == "embree")
}

/// Whether ray masks apply: `RSA_EMBREE_MASKS=ignore` ignores them (which
/// makes Debian's Open3D, sending mask 0, usable).
pub fn masks_apply() -> bool {
    static APPLY: OnceLock<bool> = OnceLock::new();
    *APPLY.get_or_init(|| std::env::var("RSA_EMBREE_MASKS").map_or(true, |v| v != "ignore"))
}

/// The test the scene's triangles get: Embree's own for the scene's flags,
/// so that the answers are Embree's where rounding decides them (at shared
/// edges). Without `RTC_SCENE_FLAG_ROBUST` Embree tests triangles with its
/// Möller-Trumbore variant, reproduced bit for bit by
/// `rsa::geometry::moeller`; with it, Embree's robust (watertight) test,
/// for which librsa's watertight test stands in. `RSA_EMBREE_TRIANGLES`
/// overrides: `moeller` or `watertight` for every scene (`auto`, the
/// default, chooses as above). Anything else is taken as `auto`.
pub fn triangle_test(flags: RTCSceneFlags) -> TriangleTest {
    static CHOICE: OnceLock<Option<TriangleTest>> = OnceLock::new();
    let choice = *CHOICE.get_or_init(|| match std::env::var("RSA_EMBREE_TRIANGLES").as_deref() {
        Ok("moeller") => Some(TriangleTest::Embree),
        Ok("watertight") => Some(TriangleTest::Watertight),
        _ => None,
    });
    choice.unwrap_or(if flags & RTC_SCENE_FLAG_ROBUST != 0 {
        TriangleTest::Watertight
    } else {
        TriangleTest::Embree
    })
}
