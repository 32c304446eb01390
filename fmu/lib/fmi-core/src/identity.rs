//! Who an FMU is: UUID-shaped hashes of its interface (the FMI 2.0 guid, the FMI 3.0
//! instantiationToken, and the identity an FMU state carries), cached per model, and the
//! artifacts `twr pack` takes from a binary.

use crate::model::Model;

/// The identity of model `M` that its FMU states carry: a hash of its interface (the
/// variable table and everything the model declares about itself), the same for both
/// standards, so that a state saved through one restores through the other and a state
/// of another build or model is refused.
pub fn identity<M: Model>() -> String {
    cached_uuid::<M>(2, || uuid_of(&interface_text::<M>()))
}

/// What [`identity`] hashes: every declaration of the model, in a fixed textual form.
fn interface_text<M: Model>() -> String {
    format!(
        "{:?}\n{:?}\nME {} DD {} events {} {:?}\nsplit {}",
        M::INFO,
        M::variables(),
        M::MODEL_EXCHANGE,
        M::PROVIDES_DIRECTIONAL_DERIVATIVE,
        M::EVENT_INDICATORS,
        M::EVENT_INDICATOR_VARIABLES,
        M::SPLIT_FEEDTHROUGH,
    )
}

/// The UUID `compute` gives for model `M` and `kind` (0: the 2.0 guid; the 3.0 layer
/// keeps its instantiationToken under 1), computed once and then read from a cache.
pub fn cached_uuid<M: Model>(kind: u8, compute: fn() -> String) -> String {
    use std::any::TypeId;
    use std::sync::Mutex;
    // Fixed slots, no heap: an importer that loads and unloads the library again and
    // again (fmpy does, per simulation) must not leak a cache it cannot free.
    const LEN: usize = 38;
    type Slot = Option<(TypeId, u8, [u8; LEN])>;
    static CACHE: Mutex<[Slot; 8]> = Mutex::new([None; 8]);
    let id = TypeId::of::<M>();
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, _, g)) = cache
        .iter()
        .flatten()
        .find(|(t, k, _)| *t == id && *k == kind)
    {
        return String::from_utf8_lossy(g).into_owned();
    }
    let g = compute();
    if let (Ok(bytes), Some(slot)) = (
        <[u8; LEN]>::try_from(g.as_bytes()),
        cache.iter_mut().find(|s| s.is_none()),
    ) {
        *slot = Some((id, kind, bytes));
    }
    g
}

/// A UUID-shaped hash of `text` in braces (two FNV-1a passes): the 2.0 guid and the 3.0
/// instantiationToken of a model description.
pub fn uuid_of(text: &str) -> String {
    let a = crate::bytes::fnv1a(crate::bytes::FNV_OFFSET, text.as_bytes());
    let b = crate::bytes::fnv1a(a ^ 0x9e37_79b9_7f4a_7c15, text.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// What `twr pack` needs from an FMU crate to build its `.fmu` archive.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmuArtifacts {
    /// The modelIdentifier: the shared library is `binaries/linux64/<id>.so`.
    pub model_identifier: String,
    /// The complete `modelDescription.xml`.
    pub model_description: String,
    /// `documentation/index.html`: model summary and variable table.
    pub documentation_html: String,
}
