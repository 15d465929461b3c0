//! Parallel scatter of per-query results back into particle arrays.
//!
//! The loops of a step return one result per active particle, in the order of the active
//! list; writing them back into the structure-of-arrays store was a serial loop over the
//! active particles (≈ 5 % of an all-active step on 2 threads, docs/performance.md session
//! 11). An [`ActiveSet`] is an index list checked once to be strictly increasing, so its
//! entries are distinct; [`ActiveSet::scatter`] then writes `dst[active[k]] = f(k)` from many
//! threads at once without two threads ever touching one element.

use rayon::prelude::*;

/// Indices into particle arrays of length `n`, strictly increasing (hence distinct).
#[derive(Clone, Copy, Debug)]
pub struct ActiveSet<'a> {
    idx: &'a [usize],
    n: usize,
}

/// Error of [`ActiveSet::new`]: the list is not strictly increasing or runs past the arrays.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("active list not strictly increasing below {n} at position {at}")]
pub struct NotStrictlyIncreasing {
    pub at: usize,
    pub n: usize,
}

/// A raw view of a slice for writes at distinct indices from several threads.
struct SharedSlice<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: the only access is `write` at indices that [`ActiveSet`] guarantees distinct, so
// no element is accessed by two threads; T: Send lets values move into another thread.
unsafe impl<T: Send> Sync for SharedSlice<T> {}
unsafe impl<T: Send> Send for SharedSlice<T> {}

impl<T> SharedSlice<T> {
    /// # Safety
    /// `i < len`, and no other thread reads or writes element `i` during the call.
    #[inline(always)]
    unsafe fn write(&self, i: usize, v: T) {
        debug_assert!(i < self.len);
        *self.ptr.add(i) = v;
    }
    /// # Safety
    /// As for [`Self::write`]; the reference must not outlive the exclusive access.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn get_mut(&self, i: usize) -> &mut T {
        debug_assert!(i < self.len);
        &mut *self.ptr.add(i)
    }
}

impl<'a> ActiveSet<'a> {
    /// Checks that `idx` is strictly increasing and below `n` (O(len), once per loop).
    pub fn new(idx: &'a [usize], n: usize) -> Result<Self, NotStrictlyIncreasing> {
        for (k, w) in idx.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(NotStrictlyIncreasing { at: k + 1, n });
            }
        }
        if let Some(&last) = idx.last() {
            if last >= n {
                return Err(NotStrictlyIncreasing { at: idx.len() - 1, n });
            }
        }
        Ok(Self { idx, n })
    }

    pub fn indices(&self) -> &'a [usize] {
        self.idx
    }

    /// `dst[active[k]] = f(k, active[k])` for every k, in parallel. Elements of `dst` that
    /// are not in the set are untouched.
    pub fn scatter<T: Send, F: Fn(usize, usize) -> T + Sync>(&self, dst: &mut [T], f: F) {
        assert_eq!(dst.len(), self.n, "scatter target of the wrong length");
        if self.idx.len() == self.n {
            // Every particle: the set is 0..n, a plain parallel map.
            dst.par_iter_mut().enumerate().for_each(|(i, d)| *d = f(i, i));
            return;
        }
        let out = SharedSlice { ptr: dst.as_mut_ptr(), len: dst.len() };
        self.idx.par_iter().enumerate().with_min_len(1024).for_each(|(k, &i)| {
            // SAFETY: i < n = dst.len() and the indices are distinct (checked in `new`), so
            // this is the only access to element i; `dst` is borrowed mutably for the call.
            unsafe { out.write(i, f(k, i)) };
        });
    }
}

impl ActiveSet<'_> {
    /// `f(k, active[k], &mut dst[active[k]])` for every k, in parallel: an in-place update of
    /// the elements in the set.
    pub fn update<T: Send, F: Fn(usize, usize, &mut T) + Sync>(&self, dst: &mut [T], f: F) {
        assert_eq!(dst.len(), self.n, "update target of the wrong length");
        if self.idx.len() == self.n {
            dst.par_iter_mut().enumerate().for_each(|(i, d)| f(i, i, d));
            return;
        }
        let out = SharedSlice { ptr: dst.as_mut_ptr(), len: dst.len() };
        self.idx.par_iter().enumerate().with_min_len(1024).for_each(|(k, &i)| {
            // SAFETY: as in `scatter`: i < dst.len(), distinct indices, so the reference is
            // the only access to element i while `f` runs.
            f(k, i, unsafe { out.get_mut(i) });
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_repeats_unsorted_and_out_of_range() {
        assert!(ActiveSet::new(&[0, 2, 5], 6).is_ok());
        assert_eq!(ActiveSet::new(&[0, 2, 2], 6).unwrap_err().at, 2);
        assert_eq!(ActiveSet::new(&[3, 1], 6).unwrap_err().at, 1);
        assert!(ActiveSet::new(&[0, 6], 6).is_err());
        assert!(ActiveSet::new(&[], 0).is_ok());
    }

    #[test]
    fn scatter_writes_exactly_the_set_in_parallel() {
        let n = 100_003;
        let idx: Vec<usize> = (0..n).filter(|i| i % 7 != 3).collect();
        let set = ActiveSet::new(&idx, n).unwrap();
        let mut dst = vec![-1i64; n];
        set.scatter(&mut dst, |k, i| (k as i64) * 1_000_000 + i as i64);
        let mut k = 0;
        for (i, &d) in dst.iter().enumerate() {
            if i % 7 == 3 {
                assert_eq!(d, -1);
            } else {
                assert_eq!(d, (k as i64) * 1_000_000 + i as i64);
                k += 1;
            }
        }
        let all: Vec<usize> = (0..n).collect();
        ActiveSet::new(&all, n).unwrap().scatter(&mut dst, |k, i| (k + i) as i64);
        assert!(dst.iter().enumerate().all(|(i, &d)| d == 2 * i as i64));
        // In-place updates of the set only.
        set.update(&mut dst, |k, i, d| *d += (k + i) as i64);
        let mut k = 0;
        for (i, &d) in dst.iter().enumerate() {
            if i % 7 == 3 {
                assert_eq!(d, 2 * i as i64);
            } else {
                assert_eq!(d, 2 * i as i64 + (k + i) as i64);
                k += 1;
            }
        }
    }
}
