//! The 52 ARKit blendshape names and the conventions tools spell them in: ARKit's own
//! (`eyeBlinkLeft`), Live Link Face's (`EyeBlinkLeft`) and the side-suffix style of many
//! rigs and of ICT-FaceKit (`eyeBlink_L`). A name in any of them is recognised, so a take
//! and a character's targets match whatever each one uses.

/// The ARKit blendshapes, in the order of Live Link Face's CSV columns.
pub const NAMES: [&str; 52] = [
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

/// Shapes whose `Left`/`Right` is a direction of motion, not a side of the face: the
/// suffix style keeps them whole (ICT-FaceKit's `jawLeft.obj`, `mouthRight.obj`).
const DIRECTIONS: [&str; 4] = ["jawLeft", "jawRight", "mouthLeft", "mouthRight"];

/// How target names are spelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convention {
    /// As the source names them (no conversion).
    Template,
    /// ARKit's: `eyeBlinkLeft`, `jawOpen`.
    Arkit,
    /// Live Link Face's: `EyeBlinkLeft`, `JawOpen`.
    LiveLink,
    /// Side suffixes: `eyeBlink_L`, `jawOpen`.
    Suffix,
}

impl Convention {
    pub fn as_str(self) -> &'static str {
        match self {
            Convention::Template => "template",
            Convention::Arkit => "arkit",
            Convention::LiveLink => "livelink",
            Convention::Suffix => "suffix",
        }
    }
}

/// Left or right, as ARKit means it: the performer's (the face's own) side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Side {
    Left,
    Right,
}

/// What a name is in ARKit's set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Match {
    /// One of the 52.
    Whole(&'static str),
    /// One side of a shape ARKit has as one (ICT-FaceKit's `browInnerUp_L`, `cheekPuff_R`).
    Half(&'static str, Side),
}

/// Splits a side suffix off: `eyeBlink_L`, `eyeBlink.L`, `eyeBlinkLeft`, `EyeBlink_Left`.
fn split_side(name: &str) -> (&str, Option<Side>) {
    const SUFFIXES: [(&str, Side); 10] = [
        ("_left", Side::Left),
        ("_right", Side::Right),
        ("left", Side::Left),
        ("right", Side::Right),
        ("_l", Side::Left),
        ("_r", Side::Right),
        (".l", Side::Left),
        (".r", Side::Right),
        ("-l", Side::Left),
        ("-r", Side::Right),
    ];
    let lower = name.to_ascii_lowercase();
    for (suffix, side) in SUFFIXES {
        if lower.len() > suffix.len() && lower.ends_with(suffix) {
            return (&name[..name.len() - suffix.len()], Some(side));
        }
    }
    (name, None)
}

fn find(base: &str, side: Option<Side>) -> Option<&'static str> {
    let want = match side {
        None => base.to_ascii_lowercase(),
        Some(Side::Left) => format!("{}left", base.to_ascii_lowercase()),
        Some(Side::Right) => format!("{}right", base.to_ascii_lowercase()),
    };
    NAMES
        .iter()
        .copied()
        .find(|n| n.to_ascii_lowercase() == want)
}

/// What `name` is in ARKit's set, in any convention and any letter case; `None` for a
/// name that is not an ARKit shape.
pub fn identify(name: &str) -> Option<Match> {
    let name = name.trim();
    if let Some(n) = find(name, None) {
        return Some(Match::Whole(n));
    }
    let (base, side) = split_side(name);
    let side = side?;
    if let Some(n) = find(base, Some(side)) {
        return Some(Match::Whole(n));
    }
    find(base, None).map(|n| Match::Half(n, side))
}

/// The ARKit name of `name` when it is one of the 52 in any convention.
pub fn canonical(name: &str) -> Option<&'static str> {
    match identify(name)? {
        Match::Whole(n) => Some(n),
        Match::Half(..) => None,
    }
}

/// `arkit` (one of [`NAMES`]) spelled in `convention` (`Template` spells it as ARKit does).
pub fn spell(arkit: &str, convention: Convention) -> String {
    match convention {
        Convention::Template | Convention::Arkit => arkit.to_string(),
        Convention::LiveLink => upper_first(arkit),
        Convention::Suffix if DIRECTIONS.contains(&arkit) => arkit.to_string(),
        Convention::Suffix => {
            let (base, side) = split_side(arkit);
            match side {
                Some(Side::Left) => format!("{base}_L"),
                Some(Side::Right) => format!("{base}_R"),
                None => arkit.to_string(),
            }
        }
    }
}

/// One side of the sideless ARKit shape `arkit`, spelled in `convention` (ARKit has no
/// name for it, so `Arkit` uses its `Left`/`Right` words and `LiveLink` capitalizes that).
pub fn spell_half(arkit: &str, side: Side, convention: Convention) -> String {
    let word = match side {
        Side::Left => "Left",
        Side::Right => "Right",
    };
    match convention {
        Convention::Template | Convention::Arkit => format!("{arkit}{word}"),
        Convention::LiveLink => upper_first(&format!("{arkit}{word}")),
        Convention::Suffix => format!("{arkit}_{}", &word[..1]),
    }
}

fn upper_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_convention_spells_a_name_that_is_recognised_as_itself() {
        for n in NAMES {
            for c in [Convention::Arkit, Convention::LiveLink, Convention::Suffix] {
                let spelled = spell(n, c);
                assert_eq!(canonical(&spelled), Some(n), "{n} as {c:?}: {spelled}");
            }
        }
        assert_eq!(spell("eyeBlinkLeft", Convention::LiveLink), "EyeBlinkLeft");
        assert_eq!(spell("eyeBlinkLeft", Convention::Suffix), "eyeBlink_L");
        assert_eq!(spell("jawOpen", Convention::Suffix), "jawOpen");
        assert_eq!(spell("jawLeft", Convention::Suffix), "jawLeft");
        assert_eq!(spell("mouthRight", Convention::Suffix), "mouthRight");
    }

    #[test]
    fn names_of_other_tools_are_recognised() {
        assert_eq!(canonical("eyeBlink_L"), Some("eyeBlinkLeft"));
        assert_eq!(canonical("EyeBlinkRight"), Some("eyeBlinkRight"));
        assert_eq!(canonical("mouthSmile.R"), Some("mouthSmileRight"));
        assert_eq!(canonical("MOUTHCLOSE"), Some("mouthClose"));
        assert_eq!(canonical("jawLeft"), Some("jawLeft"));
        assert_eq!(canonical("mouthLeft"), Some("mouthLeft"));
        assert_eq!(canonical("smile"), None);
        assert_eq!(canonical("HeadYaw"), None);
        assert_eq!(
            identify("browInnerUp_L"),
            Some(Match::Half("browInnerUp", Side::Left))
        );
        assert_eq!(
            identify("cheekPuff_R"),
            Some(Match::Half("cheekPuff", Side::Right))
        );
        assert_eq!(
            spell_half("browInnerUp", Side::Left, Convention::Suffix),
            "browInnerUp_L"
        );
        assert_eq!(
            identify(&spell_half("cheekPuff", Side::Right, Convention::LiveLink)),
            Some(Match::Half("cheekPuff", Side::Right))
        );
    }

    #[test]
    fn the_set_has_52_distinct_names() {
        let mut v: Vec<String> = NAMES.iter().map(|n| n.to_ascii_lowercase()).collect();
        v.sort();
        v.dedup();
        assert_eq!(v.len(), 52);
    }
}
