//! [`variables!`](crate::variables): an FMU's variable table with the shared groups
//! spliced in.

/// Declares an FMU's variables as [`twr_fmi_core::declare_variables!`] does, where an entry
/// may also be a group: `@robot` (M, I_p, l, m, I, r, n_w, g, b), `@preset` (the robot
/// preset), `@terrain` (terrain and its parameters) or `@real_time` (a controller's
/// `sample_period` and `computation_delay`, [`crate::real_time`]). A group's variables take their
/// place in the table (their value references follow in order), with the declarations,
/// start values and descriptions of [`crate::robot`] and [`crate::terrain`].
///
/// ```
/// mod fmu {
///     use twr_fmi_core::variable::Variable;
///     twr_interface::variables! {
///         T: f64 => Variable::real_input(0.0, "N.m", "Torque"),
///         @robot,
///         @preset,
///     }
/// }
/// assert_eq!(fmu::VARIABLES[1].name, "M");
/// assert_eq!(fmu::vr::preset.vr(), 10);
/// ```
#[macro_export]
macro_rules! variables {
    ($($body:tt)*) => {
        $crate::__splice_groups!([] $($body)*);
    };
}

/// The tt-muncher behind [`variables!`]: moves entries one by one into the accumulator,
/// expanding groups on the way (each group's list lives with the group, in
/// [`crate::robot`] and [`crate::terrain`]), then hands the whole list to
/// `declare_variables!`.
#[doc(hidden)]
#[macro_export]
macro_rules! __splice_groups {
    ([$($done:tt)*]) => {
        $crate::__core::declare_variables! { $($done)* }
    };
    ([$($done:tt)*] @robot $(, $($rest:tt)*)?) => {
        $crate::__robot_variables!([$($done)*] $($($rest)*)?);
    };
    ([$($done:tt)*] @preset $(, $($rest:tt)*)?) => {
        $crate::__preset_variable!([$($done)*] $($($rest)*)?);
    };
    ([$($done:tt)*] @real_time $(, $($rest:tt)*)?) => {
        $crate::__real_time_variables!([$($done)*] $($($rest)*)?);
    };
    ([$($done:tt)*] @terrain $(, $($rest:tt)*)?) => {
        $crate::__terrain_variables!([$($done)*] $($($rest)*)?);
    };
    ([$($done:tt)*] $name:ident : $ty:ty => $spec:expr $(, $($rest:tt)*)?) => {
        $crate::__splice_groups!([$($done)* $name: $ty => $spec,] $($($rest)*)?);
    };
}
