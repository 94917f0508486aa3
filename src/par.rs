//! What the parallel loops share.

/// A raw pointer that rayon tasks may share, for loops in which each task writes elements no
/// other task touches; every use says why its writes are disjoint.
pub(crate) struct SyncPtr<T>(pub(crate) *mut T);

// SAFETY: the pointer itself is plain data; the users guarantee that concurrent tasks write
// disjoint elements through it (see each call site).
unsafe impl<T> Send for SyncPtr<T> {}
// SAFETY: as above.
unsafe impl<T> Sync for SyncPtr<T> {}

impl<T> Clone for SyncPtr<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for SyncPtr<T> {}

impl<T> SyncPtr<T> {
    /// The pointer.
    #[inline(always)]
    pub(crate) fn get(&self) -> *mut T {
        self.0
    }
}
