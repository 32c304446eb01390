//! The outcome of a call, in the words both standards share (fmi2Status and fmi3Status
//! are the same numbers; FMI 2.0 adds fmi2Pending, which no call of ours returns).

/// The status of a call.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Things are not quite right, but the computation can continue.
    Warning = 1,
    /// The call could not be completed as asked (a run ended inside a step).
    Discard = 2,
    /// The call failed; the instance may be reset or freed.
    Error = 3,
    /// The instance is corrupt; nothing but freeing it is possible.
    Fatal = 4,
}
