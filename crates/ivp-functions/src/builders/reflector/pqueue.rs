//! The bounded max-priority queue of the smart refinement stage (MOOS-IvP `PQueue`).
//!
//! Reproduces the original's array layout exactly, including its quirk of storing the very
//! first insertion twice (slot 0 and slot 2, with an empty slot 1 holding key -1 / value 0):
//! golden `refl_smart` depends on the stale duplicate being popped and split again.
//!
//! Deviation: when the heap is full the original replaces a leaf chosen with C `rand()`; we
//! replace the leaf with the smallest priority (first such), which is deterministic and keeps
//! the worst-fitting pieces, the purpose of the queue.

pub(crate) struct PQueue {
    key: Vec<i64>,
    val: Vec<f64>,
    end_ix: i64,
    size: usize,
    num_leaves: usize,
    num_inodes: usize,
    active: bool,
}

#[inline]
fn parent(ix: usize) -> usize {
    if ix == 0 {
        0
    } else {
        (ix - 1) / 2
    }
}

impl PQueue {
    /// A queue of `levels` levels (capacity `2^(levels-1)`, at most 10 levels); 0 levels gives
    /// the null queue that ignores insertions.
    pub(crate) fn new(levels: u32) -> Self {
        // Deviation: one level would make the original index past its one-slot array (its
        // first insertion writes slot 0 and then counts two elements); we use two levels then.
        let active = levels > 0;
        let levels = levels.clamp(2, 10);
        let mut size = 1usize;
        for _ in 1..levels {
            size *= 2;
        }
        let num_leaves = size.div_ceil(2);
        PQueue {
            key: vec![-1; size],
            val: vec![0.0; size],
            end_ix: 0,
            size,
            num_leaves,
            num_inodes: num_leaves.saturating_sub(1),
            active,
        }
    }

    pub(crate) fn is_null(&self) -> bool {
        !self.active
    }

    pub(crate) fn insert(&mut self, new_key: i64, new_val: f64) {
        if !self.active {
            return;
        }
        let mut new_ix: usize = 0;
        if self.end_ix == 0 {
            self.key[0] = new_key;
            self.val[0] = new_val;
            self.end_ix += 1;
        }
        let last = self.size as i64 - 1;
        if self.end_ix == last {
            // Deterministic replacement (see module docs).
            let lo = self.num_inodes;
            let hi = (self.num_inodes + self.num_leaves).min(self.size);
            if lo >= hi {
                return;
            }
            let mut pick = lo;
            for i in lo..hi {
                if self.val[i] < self.val[pick] {
                    pick = i;
                }
            }
            if new_val < self.val[pick] {
                return;
            }
            new_ix = pick;
        }
        if self.end_ix < last {
            self.end_ix += 1;
            new_ix = self.end_ix as usize;
        }
        let mut ix = new_ix;
        let mut par = parent(ix);
        while ix > 0 && self.val[par] < new_val {
            self.key[ix] = self.key[par];
            self.val[ix] = self.val[par];
            ix = par;
            par = parent(ix);
        }
        self.key[ix] = new_key;
        self.val[ix] = new_val;
    }

    /// Priority of the top element (0 for an empty or null queue).
    pub(crate) fn best_val(&self) -> f64 {
        if !self.active || self.end_ix < 0 {
            return 0.0;
        }
        self.val[0]
    }

    /// Remove and return the top key (-1 when empty).
    pub(crate) fn remove_best(&mut self) -> i64 {
        if !self.active || self.end_ix < 0 {
            return -1;
        }
        let e = self.end_ix as usize;
        let ret = self.key[0];
        self.key[0] = self.key[e];
        self.val[0] = self.val[e];
        self.key[e] = -1;
        self.val[e] = 0.0;
        self.end_ix -= 1;
        self.heapify(0);
        ret
    }

    fn heapify(&mut self, mut g: usize) {
        loop {
            if self.end_ix < 0 || g as i64 > self.end_ix {
                return;
            }
            let heapsize = self.end_ix as usize;
            let left = 2 * g + 1;
            let right = 2 * g + 2;
            let mut largest = g;
            if left <= heapsize && self.val[left] > self.val[largest] {
                largest = left;
            }
            if right <= heapsize && self.val[right] > self.val[largest] {
                largest = right;
            }
            if largest == g {
                return;
            }
            self.key.swap(g, largest);
            self.val.swap(g, largest);
            g = largest;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_insertion_is_stored_twice() {
        let mut q = PQueue::new(8);
        q.insert(0, 5.0);
        q.insert(1, 3.0);
        assert_eq!(q.remove_best(), 0);
        assert_eq!(q.best_val(), 5.0);
        assert_eq!(q.remove_best(), 0);
        assert_eq!(q.remove_best(), 1);
        assert_eq!(q.remove_best(), -1); // the empty slot 1
    }

    #[test]
    fn null_queue_ignores() {
        let mut q = PQueue::new(0);
        q.insert(3, 1.0);
        assert!(q.is_null());
        assert_eq!(q.remove_best(), -1);
    }
}
