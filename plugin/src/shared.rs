//! [`Shared`]: an `Arc` compared by identity, for the large tables (IES atlas, cookies,
//! environment maps, irradiance probes) that components and frame resources hand around.
//!
//! Depends on nothing of the crate: `light` and `irradiance` both use it, so it sits below
//! both and neither depends on the other through it (`light::shaping` re-exports it).

use std::sync::Arc;

/// An `Arc` compared by identity: frame resources hold large shared tables, and "changed"
/// means "another table", never a deep comparison.
#[derive(Debug)]
pub struct Shared<T>(pub Arc<T>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(self.0.clone())
    }
}
impl<T> PartialEq for Shared<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
impl<T> std::ops::Deref for Shared<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}
