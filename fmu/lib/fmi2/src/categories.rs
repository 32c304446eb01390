//! The log categories every FMU declares (in `<LogCategories>`, the documentation and the
//! logger's filter).

/// Name and description of each category.
pub const CATEGORIES: [(&str, &str); 4] = [
    (
        "logEvents",
        "Model events: initialization summary, falls, ends of runs",
    ),
    (
        "logStatusWarning",
        "Calls that return fmi2Warning, with the reason",
    ),
    (
        "logStatusDiscard",
        "Steps that return fmi2Discard, with the reason",
    ),
    (
        "logStatusError",
        "Calls that return fmi2Error, with the function, variable and reason",
    ),
];

/// The category names.
pub fn names() -> Vec<&'static str> {
    CATEGORIES.iter().map(|(c, _)| *c).collect()
}
