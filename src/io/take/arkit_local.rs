//! Stand-in for `core::arkit` until it lands: the 52 ARKit names and the canonical name
//! of a name in any convention.

/// ARKit's 52 blendshapes, Apple's spelling, in Live Link Face's column order.
pub const ARKIT_NAMES: [&str; 52] = [
    "eyeBlinkLeft",
    "eyeLookDownLeft",
    "eyeLookInLeft",
    "eyeLookOutLeft",
    "eyeLookUpLeft",
    "eyeSquintLeft",
    "eyeWideLeft",
    "eyeBlinkRight",
    "eyeLookDownRight",
    "eyeLookInRight",
    "eyeLookOutRight",
    "eyeLookUpRight",
    "eyeSquintRight",
    "eyeWideRight",
    "jawForward",
    "jawLeft",
    "jawRight",
    "jawOpen",
    "mouthClose",
    "mouthFunnel",
    "mouthPucker",
    "mouthLeft",
    "mouthRight",
    "mouthSmileLeft",
    "mouthSmileRight",
    "mouthFrownLeft",
    "mouthFrownRight",
    "mouthDimpleLeft",
    "mouthDimpleRight",
    "mouthStretchLeft",
    "mouthStretchRight",
    "mouthRollLower",
    "mouthRollUpper",
    "mouthShrugLower",
    "mouthShrugUpper",
    "mouthPressLeft",
    "mouthPressRight",
    "mouthLowerDownLeft",
    "mouthLowerDownRight",
    "mouthUpperUpLeft",
    "mouthUpperUpRight",
    "browDownLeft",
    "browDownRight",
    "browInnerUp",
    "browOuterUpLeft",
    "browOuterUpRight",
    "cheekPuff",
    "cheekSquintLeft",
    "cheekSquintRight",
    "noseSneerLeft",
    "noseSneerRight",
    "tongueOut",
];

/// The ARKit name `name` spells in any convention (`eyeBlinkLeft`, `EyeBlinkLeft`,
/// `eyeBlink_L`), or None.
pub fn canonical(name: &str) -> Option<&'static str> {
    let n = name.trim();
    let n = if let Some(s) = n.strip_suffix("_L").or_else(|| n.strip_suffix("_l")) {
        format!("{s}Left")
    } else if let Some(s) = n.strip_suffix("_R").or_else(|| n.strip_suffix("_r")) {
        format!("{s}Right")
    } else {
        n.to_string()
    };
    ARKIT_NAMES
        .iter()
        .copied()
        .find(|a| a.eq_ignore_ascii_case(&n))
}
