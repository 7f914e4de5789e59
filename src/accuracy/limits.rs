//! The limits of the method measured by the speed–accuracy study (ACCURACY.md), used by
//! `actinet check` (engine::stability) for its warnings and printed in ACCURACY.md. One place
//! for both, so the document and the check cannot disagree.

/// The recommended settings section of ACCURACY.md.
pub fn recommendations_markdown() -> String {
    String::from("(to be measured)\n")
}

/// The limits section of ACCURACY.md.
pub fn limits_markdown() -> String {
    String::from("(to be measured)\n")
}
