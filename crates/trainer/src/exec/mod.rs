//! Where the trainer's missions run. An [`Executor`] maps a [`Task`] over a list of
//! indices and hands the results to a sink **in index order**, so whatever runs the
//! missions (threads of one process, or MPI ranks each with its threads) the caller sees
//! the same sequence and writes the same bytes.
//!
//! * [`Executor::local`]: a rayon pool in this process (the default build, Rust only);
//! * `Executor::mpi` (feature `mpi`): rank 0 hands out small batches of indices on demand
//!   to every rank (itself included), gathers the results and keeps their order; the other
//!   ranks serve jobs ([`Executor::serve`]) until rank 0 is done.
//!
//! A job crosses ranks as its kind, a label for messages and a context (the bytes a worker
//! rebuilds the task from, e.g. a generation's populations); results cross as [`Wire`]
//! bytes, floats as their IEEE bits.

use rayon::prelude::*;
use std::collections::BTreeMap;
use thiserror::Error;

#[cfg(feature = "mpi")]
pub mod mpi;

/// A value that crosses ranks: little-endian bytes, floats as their bits (exact).
pub trait Wire: Sized {
    /// Appends the value.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads a value from the front of `input`, advancing it; `None` when malformed.
    fn take(input: &mut &[u8]) -> Option<Self>;
}

/// The bytes of `v`.
pub fn to_bytes<T: Wire>(v: &T) -> Vec<u8> {
    let mut out = Vec::new();
    v.put(&mut out);
    out
}

/// The value `bytes` hold (all of them), or `None`.
pub fn from_bytes<T: Wire>(mut bytes: &[u8]) -> Option<T> {
    let v = T::take(&mut bytes)?;
    bytes.is_empty().then_some(v)
}

impl Wire for u64 {
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (head, rest) = input.split_first_chunk::<8>()?;
        *input = rest;
        Some(u64::from_le_bytes(*head))
    }
}

impl Wire for u8 {
    fn put(&self, out: &mut Vec<u8>) {
        out.push(*self);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (&b, rest) = input.split_first()?;
        *input = rest;
        Some(b)
    }
}

impl Wire for usize {
    fn put(&self, out: &mut Vec<u8>) {
        (*self as u64).put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        usize::try_from(u64::take(input)?).ok()
    }
}

impl Wire for f64 {
    fn put(&self, out: &mut Vec<u8>) {
        self.to_bits().put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        u64::take(input).map(f64::from_bits)
    }
}

impl Wire for String {
    fn put(&self, out: &mut Vec<u8>) {
        self.len().put(out);
        out.extend_from_slice(self.as_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let n = usize::take(input)?;
        if input.len() < n {
            return None;
        }
        let (s, rest) = input.split_at(n);
        *input = rest;
        String::from_utf8(s.to_vec()).ok()
    }
}

impl<T: Wire> Wire for Vec<T> {
    fn put(&self, out: &mut Vec<u8>) {
        self.len().put(out);
        for v in self {
            v.put(out);
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let n = usize::take(input)?;
        // Every element takes at least one byte: a corrupt count cannot allocate much.
        if n > input.len() {
            return None;
        }
        (0..n).map(|_| T::take(input)).collect()
    }
}

impl<T: Wire> Wire for Option<T> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            None => out.push(0),
            Some(v) => {
                out.push(1);
                v.put(out);
            }
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (&flag, rest) = input.split_first()?;
        *input = rest;
        match flag {
            0 => Some(None),
            1 => T::take(input).map(Some),
            _ => None,
        }
    }
}

impl<T: Wire, E: Wire> Wire for Result<T, E> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            Ok(v) => {
                out.push(0);
                v.put(out);
            }
            Err(e) => {
                out.push(1);
                e.put(out);
            }
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (&flag, rest) = input.split_first()?;
        *input = rest;
        match flag {
            0 => T::take(input).map(Ok),
            1 => E::take(input).map(Err),
            _ => None,
        }
    }
}

impl<A: Wire, B: Wire> Wire for (A, B) {
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some((A::take(input)?, B::take(input)?))
    }
}

/// Work over indices, deterministic in the index (the same on every rank that builds it
/// from the same context).
pub trait Task: Sync {
    /// What one index gives.
    type Out: Wire + Send;
    /// Runs index `i`.
    fn run(&self, i: usize) -> Self::Out;
}

/// A task as a worker rank runs it: results as [`Wire`] bytes.
pub trait RemoteTask: Sync {
    /// Runs index `i` and encodes its result.
    fn run_bytes(&self, i: usize) -> Vec<u8>;
}

impl<T: Task> RemoteTask for T {
    fn run_bytes(&self, i: usize) -> Vec<u8> {
        to_bytes(&self.run(i))
    }
}

/// Builds, on a worker rank, the task of a job from its kind and context.
pub type TaskFactory<'a> = dyn Fn(&str, &[u8]) -> Result<Box<dyn RemoteTask + 'a>, String> + 'a;

/// One parallel map: what it is (workers build the task from `kind` and the context) and
/// how messages name it.
pub struct Job<'a> {
    /// The kind, matched by the workers' [`TaskFactory`].
    pub kind: &'a str,
    /// For messages, e.g. `mmocic train: trial 0 generation 3`.
    pub label: String,
    /// Encodes the context; called only when other ranks take part.
    pub context: &'a dyn Fn() -> Vec<u8>,
}

/// A distributed map that could not finish.
#[derive(Debug, Error)]
pub enum ExecError {
    /// A rank reported an error, or sent what could not be read.
    #[error("{job}: rank {rank}: {reason}")]
    Rank {
        /// The job's label.
        job: String,
        /// The rank.
        rank: usize,
        /// Why.
        reason: String,
    },
    /// The MPI layer or the thread pool failed.
    #[error("{0}")]
    Setup(String),
}

/// Calls a sink in index order as results arrive in any order (or, not `ordered`, as
/// they arrive).
pub(crate) struct InOrder<'s, O> {
    order: Vec<usize>,
    ordered: bool,
    next: usize,
    held: BTreeMap<usize, O>,
    sink: &'s mut dyn FnMut(usize, O),
}

impl<'s, O> InOrder<'s, O> {
    pub(crate) fn new(order: &[usize], ordered: bool, sink: &'s mut dyn FnMut(usize, O)) -> Self {
        InOrder { order: order.to_vec(), ordered, next: 0, held: BTreeMap::new(), sink }
    }

    /// Result of `order[pos]`; passes on every result now in order (or this one at once).
    pub(crate) fn push(&mut self, pos: usize, out: O) {
        if !self.ordered {
            if let Some(&i) = self.order.get(pos) {
                (self.sink)(i, out);
                self.next += 1;
            }
            return;
        }
        self.held.insert(pos, out);
        while let Some(o) = self.held.remove(&self.next) {
            (self.sink)(self.order[self.next], o);
            self.next += 1;
        }
    }

    pub(crate) fn done(&self) -> bool {
        self.next == self.order.len()
    }
}

/// Where a map runs: a thread pool, or MPI ranks. Cheap to make; borrows what it runs on.
pub struct Executor<'a> {
    pool: &'a rayon::ThreadPool,
    #[cfg(feature = "mpi")]
    cluster: Option<&'a mpi::Cluster>,
    progress: Option<&'a (dyn Fn() + Sync)>,
}

impl<'a> Executor<'a> {
    /// Maps on `pool` in this process.
    pub fn local(pool: &'a rayon::ThreadPool) -> Self {
        Executor {
            pool,
            #[cfg(feature = "mpi")]
            cluster: None,
            progress: None,
        }
    }

    /// Maps on the ranks of `cluster` (rank 0's view; the other ranks call [`Self::serve`]).
    #[cfg(feature = "mpi")]
    pub fn mpi(cluster: &'a mpi::Cluster) -> Self {
        Executor { pool: cluster.pool(), cluster: Some(cluster), progress: None }
    }

    /// Calls `f` on rank 0 once per finished index (from any thread).
    pub fn with_progress(mut self, f: &'a (dyn Fn() + Sync)) -> Self {
        self.progress = Some(f);
        self
    }

    /// The local thread pool.
    pub fn pool(&self) -> &rayon::ThreadPool {
        self.pool
    }

    /// Ranks taking part (1 without MPI).
    pub fn ranks(&self) -> usize {
        #[cfg(feature = "mpi")]
        if let Some(c) = self.cluster {
            return c.size();
        }
        1
    }

    /// Runs `task` on every index of `todo` and calls `sink(index, result)` in the order of
    /// `todo`, whatever ran them. Only rank 0 calls this.
    pub fn map<T: Task>(
        &self,
        job: &Job<'_>,
        todo: &[usize],
        task: &T,
        sink: &mut dyn FnMut(usize, T::Out),
    ) -> Result<(), ExecError> {
        self.map_with(job, todo, task, true, sink)
    }

    /// [`Self::map`], but `sink(index, result)` is called (on the calling thread) as soon
    /// as each result reaches rank 0, in an order that depends on timing. For a journal of
    /// finished work: what is on disk when the process is killed is everything finished.
    pub fn map_as_done<T: Task>(
        &self,
        job: &Job<'_>,
        todo: &[usize],
        task: &T,
        sink: &mut dyn FnMut(usize, T::Out),
    ) -> Result<(), ExecError> {
        self.map_with(job, todo, task, false, sink)
    }

    fn map_with<T: Task>(
        &self,
        job: &Job<'_>,
        todo: &[usize],
        task: &T,
        ordered: bool,
        sink: &mut dyn FnMut(usize, T::Out),
    ) -> Result<(), ExecError> {
        #[cfg(feature = "mpi")]
        if let Some(c) = self.cluster {
            if c.size() > 1 {
                return c.map(job, todo, task, ordered, sink, self.progress);
            }
        }
        let _ = job;
        let progress = self.progress;
        let pool = self.pool;
        let mut order = InOrder::new(todo, ordered, sink);
        let (tx, rx) = std::sync::mpsc::channel::<(usize, T::Out)>();
        std::thread::scope(|s| {
            s.spawn(move || {
                pool.install(|| {
                    todo.par_iter().enumerate().for_each_with(tx, |tx, (pos, &i)| {
                        let out = task.run(i);
                        if let Some(p) = progress {
                            p();
                        }
                        // The receiver lives until every sender is gone.
                        let _ = tx.send((pos, out));
                    })
                })
            });
            for (pos, out) in rx {
                order.push(pos, out);
            }
        });
        if order.done() {
            Ok(())
        } else {
            Err(ExecError::Setup("a worker thread panicked".into()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Square;
    impl Task for Square {
        type Out = (u64, Option<String>);
        fn run(&self, i: usize) -> Self::Out {
            ((i * i) as u64, (i % 3 == 0).then(|| format!("x{i}")))
        }
    }

    #[test]
    fn wire_round_trips_exactly() {
        let v: Vec<(f64, Result<Vec<u64>, String>)> = vec![
            (-0.0, Ok(vec![1, u64::MAX])),
            (f64::NAN, Err("é,\n".into())),
            (1.0 / 3.0, Ok(vec![])),
        ];
        let b = to_bytes(&v);
        let back: Vec<(f64, Result<Vec<u64>, String>)> = from_bytes(&b).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(back[0].0.to_bits(), (-0.0f64).to_bits());
        assert!(back[1].0.is_nan());
        assert_eq!(back[1].1, Err("é,\n".into()));
        assert_eq!(back[2].0, 1.0 / 3.0);
        assert!(from_bytes::<Vec<u64>>(&b[..b.len() - 1]).is_none());
        assert!(from_bytes::<Vec<u64>>(&[255; 8]).is_none(), "a huge count is refused");
    }

    #[test]
    fn local_map_calls_the_sink_in_order() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let todo: Vec<usize> = (0..50).rev().step_by(2).collect();
        let mut got = Vec::new();
        let job = Job { kind: "square", label: "test".into(), context: &Vec::new };
        Executor::local(&pool).map(&job, &todo, &Square, &mut |i, o| got.push((i, o))).unwrap();
        let want: Vec<_> = todo.iter().map(|&i| (i, Square.run(i))).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn map_as_done_delivers_every_index_once() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let todo: Vec<usize> = (0..50).rev().step_by(2).collect();
        let mut got = Vec::new();
        let job = Job { kind: "square", label: "test".into(), context: &Vec::new };
        Executor::local(&pool)
            .map_as_done(&job, &todo, &Square, &mut |i, o| got.push((i, o)))
            .unwrap();
        got.sort();
        let mut want: Vec<_> = todo.iter().map(|&i| (i, Square.run(i))).collect();
        want.sort();
        assert_eq!(got, want);
    }
}
