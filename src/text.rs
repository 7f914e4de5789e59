//! Text helpers shared by error messages and figure captions.

/// How many characters of a value an error message shows.
pub const VALUE_CHARS: usize = 60;

/// `s` cut to at most `max_chars` characters (not bytes, so a multi-byte character is never
/// split), trailing white space dropped and `…` appended when anything was cut.
pub fn shorten(s: &str, max_chars: usize) -> String {
    match s.char_indices().nth(max_chars) {
        None => s.to_string(),
        Some((end, _)) => format!("{}…", s[..end].trim_end()),
    }
}

/// A TOML value as an error message shows it: its TOML text, shortened to [`VALUE_CHARS`].
pub fn shown_value(v: &toml::Value) -> String {
    shorten(&v.to_string(), VALUE_CHARS)
}

/// An integer exponent in Unicode superscripts (`-3` → `⁻³`), as figure labels write powers.
pub fn superscript(exponent: i32) -> String {
    exponent
        .to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// A text file the user wrote (a scene, a sweep file), read whole. The error is the reason
/// alone (the caller names the file): the I/O error, or where the file stops being UTF-8.
pub fn read_text(path: &std::path::Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    utf8_text(bytes)
}

/// `bytes` as a string, or an error saying at which line and column they stop being UTF-8.
pub fn utf8_text(bytes: Vec<u8>) -> Result<String, String> {
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let bad = e.as_bytes()[good.len()];
        // `good` is valid UTF-8, so it splits into lines and characters
        let good = std::str::from_utf8(good).unwrap_or_default();
        let line = good.matches('\n').count() + 1;
        let column = good.rsplit('\n').next().unwrap_or_default().chars().count() + 1;
        format!(
            "not UTF-8 text: byte 0x{bad:02X} at line {line}, column {column} is not valid \
             UTF-8; save the file as UTF-8"
        )
    })
}

/// The candidate nearest to `word` in edit distance (characters inserted, deleted or replaced,
/// ignoring case), if it is near enough to be a likely typo: at most a third of `word`'s
/// characters off, and at least one. The first of equally near candidates wins.
pub fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let allowed = (word.chars().count() / 3).max(1);
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, _)| *d <= allowed)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Levenshtein distance between `a` and `b`, over lower-cased characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().flat_map(char::to_lowercase).collect();
    let b: Vec<char> = b.chars().flat_map(char::to_lowercase).collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let replaced = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = replaced.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_by_characters_not_bytes() {
        assert_eq!(shorten("µµµµ", 2), "µµ…");
        assert_eq!(shorten("σ0 = 200 Pa", 3), "σ0…");
        assert_eq!(shorten("abc", 3), "abc");
        assert_eq!(shorten("abcd", 3), "abc…");
        assert_eq!(shorten("", 0), "");
        assert_eq!(shorten("a", 0), "…");
        // every cut point of a string of 1- to 4-byte characters is a character boundary
        let s = "aµ€😀".repeat(5);
        for n in 0..=s.chars().count() + 1 {
            let cut = shorten(&s, n);
            assert!(cut.trim_end_matches('…').chars().count() <= n, "{n}: {cut}");
        }
    }

    #[test]
    fn suggests_only_near_candidates() {
        let keys = ["stress", "stiffness", "mass", "kT"];
        assert_eq!(closest("stres", &keys), Some("stress"));
        assert_eq!(closest("stifness", &keys), Some("stiffness"));
        assert_eq!(closest("kt", &keys), Some("kT"));
        assert_eq!(closest("µass", &keys), Some("mass"));
        assert_eq!(closest("viscosity", &keys), None);
        assert_eq!(closest("", &keys), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("σσ", "σ"), 1);
    }

    #[test]
    fn exponents_in_superscripts() {
        assert_eq!(superscript(-3), "⁻³");
        assert_eq!(superscript(0), "⁰");
        assert_eq!(superscript(1234567890), "¹²³⁴⁵⁶⁷⁸⁹⁰");
        assert_eq!(superscript(i32::MIN), "⁻²¹⁴⁷⁴⁸³⁶⁴⁸");
    }

    #[test]
    fn malformed_utf8_is_located() {
        assert_eq!(utf8_text(b"a = 1\n".to_vec()).unwrap(), "a = 1\n");
        let e = utf8_text(b"a = 1\nb = \"\xc2\xb5\xff\"\n".to_vec()).unwrap_err();
        assert_eq!(
            e,
            "not UTF-8 text: byte 0xFF at line 2, column 7 is not valid UTF-8; save the file as \
             UTF-8"
        );
        // a multi-byte character cut short at the end of the file
        let e = utf8_text(b"\xe2\x82".to_vec()).unwrap_err();
        assert!(e.contains("byte 0xE2 at line 1, column 1"), "{e}");
    }

    #[test]
    fn values_are_shown_as_toml_text() {
        let long = toml::Value::String("µ".repeat(100));
        let shown = shown_value(&long);
        assert_eq!(shown.chars().count(), VALUE_CHARS + 1);
        assert!(shown.starts_with("\"µ") && shown.ends_with('…'), "{shown}");
        assert_eq!(shown_value(&toml::Value::Integer(7)), "7");
    }
}
