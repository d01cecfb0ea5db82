//! Bind-once caches: a node keeps the state it derived from its input meshes while it keeps
//! receiving the same meshes.

use std::sync::{Arc, Mutex};

use geom::Mesh;

/// What a binding was made from: the input meshes (by `Arc` identity; the cache holds them,
/// so an address cannot be reused while it is cached) and parameters (bitwise).
#[derive(Clone, Debug)]
pub(crate) struct Key {
    meshes: Vec<Arc<Mesh>>,
    params: Vec<u64>,
}

impl Key {
    /// A key from meshes and parameters.
    pub(crate) fn new(meshes: &[&Arc<Mesh>], params: &[f64]) -> Key {
        Key {
            meshes: meshes.iter().map(|m| Arc::clone(m)).collect(),
            params: params.iter().map(|p| p.to_bits()).collect(),
        }
    }

    fn matches(&self, other: &Key) -> bool {
        self.params == other.params
            && self.meshes.len() == other.meshes.len()
            && self.meshes.iter().zip(&other.meshes).all(|(a, b)| Arc::ptr_eq(a, b))
    }
}

/// One cached binding. Evaluations of different frames may run in parallel: they share the
/// entry under a lock and compute outside it, so results never depend on the order.
#[derive(Debug)]
pub(crate) struct BindCache<T> {
    entry: Mutex<Option<(Key, Arc<T>)>>,
}

impl<T> Default for BindCache<T> {
    fn default() -> Self {
        BindCache { entry: Mutex::new(None) }
    }
}

impl<T> BindCache<T> {
    /// The binding for `key`, made by `make` when the cached one is for other inputs.
    pub(crate) fn get_or_try(
        &self,
        key: Key,
        make: impl FnOnce() -> Result<T, String>,
    ) -> Result<Arc<T>, String> {
        if let Ok(e) = self.entry.lock()
            && let Some((k, v)) = e.as_ref()
            && k.matches(&key)
        {
            return Ok(Arc::clone(v));
        }
        let v = Arc::new(make()?);
        if let Ok(mut e) = self.entry.lock() {
            *e = Some((key, Arc::clone(&v)));
        }
        Ok(v)
    }

    /// Whether a binding is cached (for tests).
    #[cfg(test)]
    pub(crate) fn is_bound(&self) -> bool {
        self.entry.lock().map(|e| e.is_some()).unwrap_or(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn same_meshes_reuse_the_binding_other_meshes_rebind() {
        let c: BindCache<usize> = BindCache::default();
        let a = Arc::new(Mesh::unit_cube());
        let b = Arc::new(Mesh::unit_cube());
        let calls = Cell::new(0);
        let make = || {
            calls.set(calls.get() + 1);
            Ok(calls.get())
        };
        assert_eq!(*c.get_or_try(Key::new(&[&a], &[1.0]), make).unwrap(), 1);
        assert_eq!(*c.get_or_try(Key::new(&[&a], &[1.0]), make).unwrap(), 1);
        // Equal contents but another Arc: rebind (identity, not equality).
        assert_eq!(*c.get_or_try(Key::new(&[&b], &[1.0]), make).unwrap(), 2);
        assert_eq!(*c.get_or_try(Key::new(&[&b], &[2.0]), make).unwrap(), 3);
        assert_eq!(calls.get(), 3);
        assert!(c.is_bound());
    }
}
