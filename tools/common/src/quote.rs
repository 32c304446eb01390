//! Quoting for the command lines and code snippets twr prints for a user to paste: every
//! word that comes from a file name, an FMU or a law file is quoted, so that pasting it
//! runs exactly that command and nothing else.

use std::borrow::Cow;

/// `word` as one POSIX shell word: unchanged when it holds only characters no shell
/// treats specially, else in single quotes (a `'` inside as `'\''`).
pub fn shell(word: &str) -> Cow<'_, str> {
    let plain = !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_@%+=:,./-".contains(&b));
    if plain {
        Cow::Borrowed(word)
    } else {
        Cow::Owned(format!("'{}'", word.replace('\'', r"'\''")))
    }
}

/// A command line of `words`, each quoted by [`shell`].
pub fn command<S: AsRef<str>>(words: &[S]) -> String {
    words
        .iter()
        .map(|w| shell(w.as_ref()).into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// `text` as a Python string literal (single quotes; backslash, quote and every
/// non-printable character escaped).
pub fn python(text: &str) -> String {
    let mut out = String::from("'");
    for c in text.chars() {
        match c {
            '\\' => out.push_str(r"\\"),
            '\'' => out.push_str(r"\'"),
            c if c.is_control() => out.push_str(&format!("\\U{:08x}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('\'');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pasted_command_runs_only_itself() {
        assert_eq!(shell("target/fmu/TwrPlant.fmu"), "target/fmu/TwrPlant.fmu");
        assert_eq!(shell("a b"), "'a b'");
        assert_eq!(shell("';touch x;'"), r"''\'';touch x;'\'''");
        assert_eq!(shell(""), "''");
        assert_eq!(shell("$(rm -rf ~)"), "'$(rm -rf ~)'");
        assert_eq!(shell("der(x)=1"), "'der(x)=1'");
        assert_eq!(
            command(&["twr", "verify", "my fmu.fmu"]),
            "twr verify 'my fmu.fmu'"
        );
        // The shell reads each quoted word back as it was.
        for word in ["';touch x;'", "a'b\"c$d`e\\f", "\n", "x y"] {
            let out = std::process::Command::new("sh")
                .args(["-c", &format!("printf %s {}", shell(word))])
                .output()
                .expect("sh");
            assert_eq!(String::from_utf8_lossy(&out.stdout), word);
        }
    }

    #[test]
    fn python_literals_escape_quotes_and_control_characters() {
        assert_eq!(python("TwrPlant"), "'TwrPlant'");
        assert_eq!(python("a'b\\c"), r"'a\'b\\c'");
        assert_eq!(python("a\nb"), r"'a\U0000000ab'");
    }
}
