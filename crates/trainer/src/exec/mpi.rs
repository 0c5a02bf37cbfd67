//! The MPI executor (feature `mpi`, on the system's MPI through rsmpi).
//!
//! Rank 0 runs the program; every other rank [`Cluster::serve`]s jobs. For one map, rank
//! 0 sends each worker the job (kind + context: the broadcast), then hands out batches of
//! indices on demand: a rank gets its next batch when it returns the last one, so a slow
//! rank holds up nobody for longer than one batch. Rank 0 computes batches too (a thread
//! of its own drives its pool) and puts every result back in index order.
//!
//! Only the main thread calls MPI (`MPI_THREAD_FUNNELED`). Waiting ranks poll with
//! `MPI_Improbe` and sleep between polls, so an idle rank costs no core (Open MPI's
//! blocking calls spin).
//!
//! Faults: a worker that reports an error stops the map with an error naming the rank
//! and the job. A rank that dies makes `mpirun` end the job; rank 0 then gets SIGTERM,
//! names the job it was running (e.g. `trial 0 generation 3`), the ranks it finds gone
//! (those on its node), and says how to resume. Everything rank 0 writes is written
//! whole (checkpoints are renamed into place) so the run directory resumes from its last
//! checkpoint with any number of ranks.

use super::{from_bytes, to_bytes, ExecError, InOrder, Job, RemoteTask, Task, TaskFactory, Wire};
use mpi::point_to_point::MatchedReceiveVec;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

const TAG_HELLO: i32 = 11;
const TAG_JOB: i32 = 12;
const TAG_BATCH: i32 = 13;
const TAG_RESULT: i32 = 14;
const TAG_ERROR: i32 = 15;
const TAG_STOP: i32 = 16;

/// Communication figures of rank 0, summed over maps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommStats {
    /// Maps run on more than one rank.
    pub maps: usize,
    /// Bytes of job messages sent (context to every worker).
    pub job_bytes: usize,
    /// Bytes of batch messages sent.
    pub batch_bytes: usize,
    /// Bytes of result messages received.
    pub result_bytes: usize,
    /// Batches handed out (to any rank, rank 0 included).
    pub batches: usize,
    /// Seconds rank 0's main thread spent encoding and sending jobs (the broadcast).
    pub broadcast_seconds: f64,
    /// Seconds it spent receiving, decoding and answering results (the gather).
    pub gather_seconds: f64,
    /// Wall seconds of the maps.
    pub map_seconds: f64,
}

struct Peer {
    threads: usize,
    pid: u32,
    host: String,
}

/// This process's place in an MPI job: its rank, the job's size, its thread pool.
pub struct Cluster {
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
    threads: usize,
    pool: rayon::ThreadPool,
    /// Rank 0: the other ranks, index = rank.
    peers: Vec<Peer>,
    /// Rank 0: the label of the running job (read by the SIGTERM message).
    current: Arc<Mutex<String>>,
    stats: Mutex<CommStats>,
    // Dropped last: MPI_Finalize.
    _universe: mpi::environment::Universe,
}

fn setup(e: impl std::fmt::Display) -> ExecError {
    ExecError::Setup(e.to_string())
}

/// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun with PMI).
pub fn launched_by_mpi() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK", "MPI_LOCALNRANKS"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// The size of rank `r`'s next batch when `left` indices remain, `threads[r]` being each
/// rank's threads. Guided: large while much remains (fewer messages), down to one index
/// per thread at the end (no rank waits long on another).
fn batch_len(threads: &[usize], r: usize, left: usize) -> usize {
    let t = threads.get(r).copied().unwrap_or(1).max(1);
    let total: usize = threads.iter().sum::<usize>().max(1);
    (left / (4 * total)).clamp(t, 4 * t).min(left)
}

fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command in parentheses; Z: exited, not reaped yet.
        Ok(s) => s.rsplit_once(')').is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

impl Cluster {
    /// Initializes MPI; `threads` is this rank's pool size.
    pub fn init(threads: usize) -> Result<Self, ExecError> {
        let threads = threads.max(1);
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .ok_or_else(|| setup("MPI is already initialized"))?;
        let world = universe.world();
        let rank = usize::try_from(world.rank()).map_err(setup)?;
        let size = usize::try_from(world.size()).map_err(setup)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| setup(format!("thread pool: {e}")))?;
        let host = mpi::environment::processor_name().unwrap_or_default();
        let mut peers = Vec::new();
        if rank == 0 {
            peers.push(Peer { threads, pid: std::process::id(), host: host.clone() });
            for r in 1..size {
                let (bytes, _) =
                    world.process_at_rank(r as i32).receive_vec_with_tag::<u8>(TAG_HELLO);
                let (t, (pid, h)) = from_bytes::<(usize, (u64, String))>(&bytes)
                    .ok_or_else(|| setup(format!("rank {r}: unreadable hello")))?;
                peers.push(Peer { threads: t.max(1), pid: pid as u32, host: h });
            }
        } else {
            let hello = to_bytes(&(threads, (u64::from(std::process::id()), host)));
            world.process_at_rank(0).send_with_tag(&hello[..], TAG_HELLO);
        }
        let c = Cluster {
            world,
            rank,
            size,
            threads,
            pool,
            peers,
            current: Arc::new(Mutex::new(String::from("start-up"))),
            stats: Mutex::new(CommStats::default()),
            _universe: universe,
        };
        c.watch_signals();
        Ok(c)
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Ranks in the job.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Whether this is rank 0 (the one that runs the program).
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// Threads of this rank's pool.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Threads of every rank (rank 0 only; empty elsewhere).
    pub fn threads_per_rank(&self) -> Vec<usize> {
        self.peers.iter().map(|p| p.threads).collect()
    }

    /// This rank's pool.
    pub fn pool(&self) -> &rayon::ThreadPool {
        &self.pool
    }

    /// Rank 0's communication figures so far.
    pub fn stats(&self) -> CommStats {
        self.stats.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// SIGTERM (what mpirun sends when a rank dies, and what a scheduler sends on cancel):
    /// rank 0 says what it was doing and which ranks are gone, then exits; the others give
    /// rank 0 a moment to look before they go.
    fn watch_signals(&self) {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGTERM, SIGINT]) else {
            return;
        };
        let current = Arc::clone(&self.current);
        let size = self.size;
        let me = mpi::environment::processor_name().unwrap_or_default();
        let on_node: Vec<(usize, u32)> = self
            .peers
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, p)| p.host == me)
            .map(|(r, p)| (r, p.pid))
            .collect();
        let remote = self.peers.iter().skip(1).any(|p| p.host != me);
        let root = self.rank == 0;
        std::thread::spawn(move || {
            let Some(sig) = signals.forever().next() else { return };
            if !root {
                std::thread::sleep(Duration::from_millis(500));
                std::process::exit(128 + sig);
            }
            let job = current.lock().map(|s| s.clone()).unwrap_or_default();
            let gone: Vec<String> = on_node
                .iter()
                .filter(|(_, pid)| !process_alive(*pid))
                .map(|(r, pid)| format!("rank {r} (pid {pid})"))
                .collect();
            let who = if !gone.is_empty() {
                format!("{} ended", gone.join(", "))
            } else if remote {
                "a rank on another node ended or the job was cancelled (mpirun names the rank)"
                    .to_string()
            } else {
                "the job was cancelled".to_string()
            };
            eprintln!(
                "mmocic: stopped by signal {sig} during {job} on {size} ranks: {who}. \
                 The output directory keeps everything finished before: run the same command \
                 with --resume (any number of ranks) to go on."
            );
            std::process::exit(128 + sig);
        });
    }

    fn send(&self, rank: usize, tag: i32, bytes: &[u8]) {
        self.world.process_at_rank(rank as i32).send_with_tag(bytes, tag);
    }

    /// One waiting message from `from` (any rank if `None`): (bytes, tag, source).
    fn poll(&self, from: Option<usize>) -> Option<(Vec<u8>, i32, usize)> {
        let probed = match from {
            Some(r) => self.world.process_at_rank(r as i32).immediate_matched_probe(),
            None => self.world.any_process().immediate_matched_probe(),
        };
        let (msg, status) = probed?;
        let tag = status.tag();
        let src = usize::try_from(status.source_rank()).unwrap_or(0);
        let (bytes, _) = (msg, status).matched_receive_vec::<u8>();
        Some((bytes, tag, src))
    }

    pub(super) fn map<T: Task>(
        &self,
        job: &Job<'_>,
        todo: &[usize],
        task: &T,
        ordered: bool,
        sink: &mut dyn FnMut(usize, T::Out),
        progress: Option<&(dyn Fn() + Sync)>,
    ) -> Result<(), ExecError> {
        let start = Instant::now();
        if let Ok(mut c) = self.current.lock() {
            c.clone_from(&job.label);
        }
        let mut stats = CommStats { maps: 1, ..CommStats::default() };
        let t0 = Instant::now();
        let mut head = to_bytes(&job.kind.to_string());
        head.extend((job.context)());
        for r in 1..self.size {
            self.send(r, TAG_JOB, &head);
        }
        stats.job_bytes = head.len() * (self.size - 1);
        stats.broadcast_seconds = t0.elapsed().as_secs_f64();

        // Positions in `todo` still to hand out.
        let next = Mutex::new(0usize);
        let take = |n: usize| -> Vec<usize> {
            let Ok(mut nx) = next.lock() else { return Vec::new() };
            let a = *nx;
            let b = (a + n).min(todo.len());
            *nx = b;
            (a..b).collect()
        };
        let left = || todo.len() - next.lock().map_or(todo.len(), |n| *n);
        let mut order = InOrder::new(todo, ordered, sink);
        let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); self.size];
        let local_batches = AtomicUsize::new(0);
        let threads = self.threads_per_rank();
        let pool = &self.pool;
        let (tx, rx) = mpsc::channel::<Vec<(usize, T::Out)>>();

        let result = std::thread::scope(|s| {
            // Rank 0's share: batches for its own pool, taken from the same queue.
            s.spawn(|| loop {
                let batch = take(batch_len(&threads, 0, left()));
                if batch.is_empty() {
                    break;
                }
                local_batches.fetch_add(1, Ordering::Relaxed);
                let outs: Vec<(usize, T::Out)> = pool.install(|| {
                    use rayon::prelude::*;
                    batch
                        .par_iter()
                        .map(|&pos| {
                            let o = task.run(todo[pos]);
                            if let Some(p) = progress {
                                p();
                            }
                            (pos, o)
                        })
                        .collect()
                });
                if tx.send(outs).is_err() {
                    break;
                }
            });
            let hand_out = |r: usize, out_of: &mut Vec<Vec<usize>>, stats: &mut CommStats| {
                let batch = take(batch_len(&threads, r, left()));
                if !batch.is_empty() {
                    let idx: Vec<usize> = batch.iter().map(|&p| todo[p]).collect();
                    let bytes = to_bytes(&idx);
                    self.send(r, TAG_BATCH, &bytes);
                    stats.batch_bytes += bytes.len();
                    stats.batches += 1;
                }
                out_of[r] = batch;
            };
            for r in 1..self.size {
                hand_out(r, &mut out_of, &mut stats);
            }
            let mut dispatch = || -> Result<(), ExecError> {
                let mut idle = 0u32;
                while !order.done() {
                    let mut busy = false;
                    while let Ok(outs) = rx.try_recv() {
                        for (pos, o) in outs {
                            order.push(pos, o);
                        }
                        busy = true;
                    }
                    let tg = Instant::now();
                    if let Some((bytes, tag, src)) = self.poll(None) {
                        busy = true;
                        let rank_err = |reason: String| ExecError::Rank {
                            job: job.label.clone(),
                            rank: src,
                            reason,
                        };
                        match tag {
                            TAG_RESULT => {
                                stats.result_bytes += bytes.len();
                                let outs = from_bytes::<Vec<Vec<u8>>>(&bytes)
                                    .ok_or_else(|| rank_err("unreadable results".into()))?;
                                let batch = std::mem::take(&mut out_of[src]);
                                if outs.len() != batch.len() {
                                    return Err(rank_err(format!(
                                        "{} results for a batch of {}",
                                        outs.len(),
                                        batch.len()
                                    )));
                                }
                                hand_out(src, &mut out_of, &mut stats);
                                for (pos, b) in batch.into_iter().zip(outs) {
                                    let o = from_bytes::<T::Out>(&b)
                                        .ok_or_else(|| rank_err("unreadable result".into()))?;
                                    if let Some(p) = progress {
                                        p();
                                    }
                                    order.push(pos, o);
                                }
                            }
                            TAG_ERROR => {
                                let reason = from_bytes::<String>(&bytes).unwrap_or_default();
                                return Err(rank_err(reason));
                            }
                            other => {
                                return Err(rank_err(format!("unexpected message (tag {other})")))
                            }
                        }
                        stats.gather_seconds += tg.elapsed().as_secs_f64();
                    }
                    if busy {
                        idle = 0;
                    } else {
                        idle = (idle + 1).min(6);
                        std::thread::sleep(Duration::from_micros(25 << idle));
                    }
                }
                Ok(())
            };
            let r = dispatch();
            if r.is_err() {
                // Rank 0's own thread stops after its batch.
                if let Ok(mut n) = next.lock() {
                    *n = todo.len();
                }
            }
            r
        });
        stats.batches += local_batches.into_inner();
        stats.map_seconds = start.elapsed().as_secs_f64();
        if let Ok(mut all) = self.stats.lock() {
            all.maps += stats.maps;
            all.job_bytes += stats.job_bytes;
            all.batch_bytes += stats.batch_bytes;
            all.result_bytes += stats.result_bytes;
            all.batches += stats.batches;
            all.broadcast_seconds += stats.broadcast_seconds;
            all.gather_seconds += stats.gather_seconds;
            all.map_seconds += stats.map_seconds;
        }
        result
    }

    /// A worker rank's loop: builds each job's task with `factory`, runs the batches rank 0
    /// sends, returns when rank 0 is done. Returns at once on rank 0.
    pub fn serve(&self, factory: &TaskFactory<'_>) -> Result<(), ExecError> {
        if self.is_root() {
            return Ok(());
        }
        let mut task: Option<Box<dyn RemoteTask + '_>> = None;
        let mut idle = 0u32;
        loop {
            let Some((bytes, tag, _)) = self.poll(Some(0)) else {
                idle = (idle + 1).min(6);
                std::thread::sleep(Duration::from_micros(25 << idle));
                continue;
            };
            idle = 0;
            match tag {
                TAG_JOB => {
                    let mut rest: &[u8] = &bytes;
                    let built = String::take(&mut rest)
                        .ok_or_else(|| "unreadable job".to_string())
                        .and_then(|kind| factory(&kind, rest));
                    match built {
                        Ok(t) => task = Some(t),
                        Err(e) => {
                            task = None;
                            self.send(0, TAG_ERROR, &to_bytes(&e));
                        }
                    }
                }
                TAG_BATCH => {
                    let (Some(t), Some(idx)) = (&task, from_bytes::<Vec<usize>>(&bytes)) else {
                        self.send(0, TAG_ERROR, &to_bytes(&"a batch without a job".to_string()));
                        continue;
                    };
                    let outs: Vec<Vec<u8>> = self.pool.install(|| {
                        use rayon::prelude::*;
                        idx.par_iter().map(|&i| t.run_bytes(i)).collect()
                    });
                    self.send(0, TAG_RESULT, &to_bytes(&outs));
                }
                TAG_STOP => return Ok(()),
                _ => {}
            }
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.rank == 0 {
            for r in 1..self.size {
                self.send(r, TAG_STOP, &[]);
            }
        }
    }
}
