//! Horizontal ground.

use super::profile::{Extent, Profile, Terrain};

/// Horizontal ground z = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flat;

impl Terrain for Flat {
    fn profile(&self, _x: f64) -> Profile {
        Profile::default()
    }

    fn curved_extent(&self) -> Option<Extent> {
        None
    }

    fn is_plane(&self) -> bool {
        true
    }
}
