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
        "Calls that return a warning (fmi2Warning, fmi3Warning), with the reason",
    ),
    (
        "logStatusDiscard",
        "Steps that return fmi2Discard, with the reason (FMI 3.0 reports a run that ends in a step as terminateSimulation, under logEvents)",
    ),
    (
        "logStatusError",
        "Calls that return an error (fmi2Error, fmi3Error), with the function, variable and reason",
    ),
];

/// The category names.
pub fn names() -> Vec<&'static str> {
    CATEGORIES.iter().map(|(c, _)| *c).collect()
}
