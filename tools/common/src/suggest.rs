//! "Did you mean …?" for a misspelt name (a variable, a run, an FMU, an axis).

/// ` (did you mean "X"?)` for the candidate closest to `name`, if one is close enough
/// to be a misspelling (Jaro-Winkler similarity ≥ 0.8, or the same name in another
/// case); else an empty string.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let best = candidates
        .into_iter()
        .filter(|c| *c != name)
        .map(|c| {
            let score = if c.eq_ignore_ascii_case(name) {
                1.0
            } else {
                strsim::jaro_winkler(name, c)
            };
            (score, c)
        })
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((score, c)) if score >= 0.8 => format!(" (did you mean \"{c}\"?)"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn suggests_the_closest_name_only_when_it_is_close() {
        let names = ["theta0", "theta_dot0", "x_dot0", "slope"];
        assert_eq!(
            did_you_mean("thetta0", names),
            " (did you mean \"theta0\"?)"
        );
        assert_eq!(
            did_you_mean("theta_dot", names),
            " (did you mean \"theta_dot0\"?)"
        );
        assert_eq!(did_you_mean("Slope", names), " (did you mean \"slope\"?)");
        assert_eq!(did_you_mean("mass", names), "");
        assert_eq!(did_you_mean("x", std::iter::empty()), "");
        assert_eq!(
            did_you_mean(
                "TwrLfcb",
                ["TwrBaseline", "TwrGainScheduled", "TwrLfbc", "TwrPd"]
            ),
            " (did you mean \"TwrLfbc\"?)"
        );
    }
}
