//! The ray queries of a render, recorded and replayed: [`Recorder`] is an [`Accel`]
//! that hands every query to the real accelerator and writes it down, per render thread
//! and in order, batches as batches; [`replay`] asks the bare accelerator the same
//! queries again, each thread its own list, so that the time spent inside the queries
//! can be told from the rest of the render.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use snell::accel::{Accel, AccelInfo, Hit};
use snell::geom::Ray;

/// One query as the render made it; its rays follow the previous call's in
/// [`Log::rays`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    /// [`Accel::intersect`] of one ray.
    Intersect,
    /// [`Accel::occluded`] of one ray.
    Occluded,
    /// [`Accel::intersect_batch`] of this many rays.
    IntersectBatch(u32),
    /// [`Accel::occluded_batch`] of this many rays.
    OccludedBatch(u32),
}

impl Call {
    fn rays(self) -> usize {
        match self {
            Call::Intersect | Call::Occluded => 1,
            Call::IntersectBatch(n) | Call::OccludedBatch(n) => n as usize,
        }
    }
}

/// What the queries answered: closest hits found and occlusion rays blocked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Answers {
    pub hits: u64,
    pub blocked: u64,
}

impl Answers {
    fn add(&mut self, other: Answers) {
        self.hits += other.hits;
        self.blocked += other.blocked;
    }
}

/// The queries one render thread made, in order.
#[derive(Default)]
pub struct Log {
    pub calls: Vec<Call>,
    pub rays: Vec<Ray>,
    /// What the real accelerator answered to the recorded queries.
    pub answers: Answers,
}

/// Bytes a [`Log`] holds per call and per ray.
const CALL_BYTES: usize = size_of::<Call>();
const RAY_BYTES: usize = size_of::<Ray>();

/// An [`Accel`] that records every query it passes on to `inner`, one [`Log`] per
/// thread of the pool it runs on, until its logs would hold more than `limit` bytes
/// (counted by their vectors' capacities); the queries after that are answered but
/// only counted ([`Recording::dropped`]).
pub struct Recorder<'a> {
    inner: &'a dyn Accel,
    logs: Vec<Mutex<Log>>,
    bytes: AtomicUsize,
    limit: usize,
    full: AtomicBool,
    dropped: AtomicUsize,
}

/// A finished recording: the logs by thread index, and the rays not recorded because
/// the limit was reached.
pub struct Recording {
    pub logs: Vec<Log>,
    pub dropped: usize,
}

impl Recording {
    /// Rays recorded, all threads.
    pub fn rays(&self) -> usize {
        self.logs.iter().map(|l| l.rays.len()).sum()
    }

    /// Calls recorded of each kind: (intersect, occluded, intersect_batch, occluded_batch).
    pub fn call_counts(&self) -> [usize; 4] {
        let mut counts = [0; 4];
        for call in self.logs.iter().flat_map(|l| &l.calls) {
            counts[match call {
                Call::Intersect => 0,
                Call::Occluded => 1,
                Call::IntersectBatch(_) => 2,
                Call::OccludedBatch(_) => 3,
            }] += 1;
        }
        counts
    }

    /// What the real accelerator answered to the recorded queries.
    pub fn answers(&self) -> Answers {
        let mut all = Answers::default();
        for log in &self.logs {
            all.add(log.answers);
        }
        all
    }
}

impl<'a> Recorder<'a> {
    /// A recorder in front of `inner` for a pool of `threads` threads, its logs holding
    /// at most `limit` bytes.
    pub fn new(inner: &'a dyn Accel, threads: usize, limit: usize) -> Self {
        Recorder {
            inner,
            logs: (0..threads.max(1)).map(|_| Mutex::new(Log::default())).collect(),
            bytes: AtomicUsize::new(0),
            limit,
            full: AtomicBool::new(false),
            dropped: AtomicUsize::new(0),
        }
    }

    /// The logs, once the render is done.
    pub fn finish(self) -> Recording {
        let logs = self.logs.into_iter().map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner())).collect();
        Recording { logs, dropped: self.dropped.into_inner() }
    }

    /// Writes `call` with its `rays` and `answers` into this thread's log, unless the
    /// log would grow past the limit.
    fn record(&self, call: Call, rays: &[Ray], answers: Answers) {
        if self.full.load(Ordering::Relaxed) {
            self.dropped.fetch_add(rays.len(), Ordering::Relaxed);
            return;
        }
        // Queries from outside the pool (none today) go to the first log.
        let index = rayon::current_thread_index().unwrap_or(0) % self.logs.len();
        let mut log = self.logs[index].lock().unwrap_or_else(|e| e.into_inner());
        let grow = growth(log.rays.len(), log.rays.capacity(), rays.len()) * RAY_BYTES
            + growth(log.calls.len(), log.calls.capacity(), 1) * CALL_BYTES;
        if grow > 0 {
            let total = self.bytes.fetch_add(grow, Ordering::Relaxed) + grow;
            if total > self.limit {
                self.bytes.fetch_sub(grow, Ordering::Relaxed);
                self.full.store(true, Ordering::Relaxed);
                self.dropped.fetch_add(rays.len(), Ordering::Relaxed);
                return;
            }
            let (r, c) = (log.rays.len(), log.calls.len());
            let (rc, cc) = (log.rays.capacity(), log.calls.capacity());
            log.rays.reserve_exact(rc + growth(r, rc, rays.len()) - r);
            log.calls.reserve_exact(cc + growth(c, cc, 1) - c);
        }
        log.rays.extend_from_slice(rays);
        log.calls.push(call);
        log.answers.add(answers);
    }
}

/// Elements a vector of `len` and `capacity` grows by to take `more`: none while they
/// fit, else to twice its capacity (at least 4096 elements, and enough for `more`).
fn growth(len: usize, capacity: usize, more: usize) -> usize {
    if len + more <= capacity { 0 } else { (2 * capacity).max(4096).max(len + more) - capacity }
}

fn hit_count(hits: &[Option<Hit>]) -> u64 {
    hits.iter().filter(|h| h.is_some()).count() as u64
}

fn blocked_count(blocked: &[bool]) -> u64 {
    blocked.iter().filter(|b| **b).count() as u64
}

impl Accel for Recorder<'_> {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let hit = self.inner.intersect(ray);
        self.record(Call::Intersect, std::slice::from_ref(ray), Answers { hits: u64::from(hit.is_some()), blocked: 0 });
        hit
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let blocked = self.inner.occluded(ray);
        self.record(Call::Occluded, std::slice::from_ref(ray), Answers { hits: 0, blocked: u64::from(blocked) });
        blocked
    }

    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        self.inner.intersect_batch(rays, hits);
        let n = u32::try_from(rays.len()).expect("a batch of fewer than 2³² rays");
        self.record(Call::IntersectBatch(n), rays, Answers { hits: hit_count(hits), blocked: 0 });
    }

    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool]) {
        self.inner.occluded_batch(rays, occluded);
        let n = u32::try_from(rays.len()).expect("a batch of fewer than 2³² rays");
        self.record(Call::OccludedBatch(n), rays, Answers { hits: 0, blocked: blocked_count(occluded) });
    }

    fn occlusion_batch_size(&self) -> usize {
        self.inner.occlusion_batch_size()
    }

    fn info(&self) -> AccelInfo {
        self.inner.info()
    }
}

/// Asks `accel` every query of `log` again, in order, batches as batches; returns what
/// it answered.
pub fn replay_log(accel: &dyn Accel, log: &Log) -> Answers {
    let mut answers = Answers::default();
    let (mut hits, mut blocked) = (Vec::new(), Vec::new());
    let mut at = 0;
    for &call in &log.calls {
        let rays = &log.rays[at..at + call.rays()];
        at += rays.len();
        match call {
            Call::Intersect => answers.hits += u64::from(accel.intersect(&rays[0]).is_some()),
            Call::Occluded => answers.blocked += u64::from(accel.occluded(&rays[0])),
            Call::IntersectBatch(_) => {
                hits.clear();
                hits.resize(rays.len(), None);
                accel.intersect_batch(rays, &mut hits);
                answers.hits += hit_count(&hits);
            }
            Call::OccludedBatch(_) => {
                blocked.clear();
                blocked.resize(rays.len(), false);
                accel.occluded_batch(rays, &mut blocked);
                answers.blocked += blocked_count(&blocked);
            }
        }
    }
    answers
}

/// Replays `recording` on `pool`: thread i of the pool asks `accel` the queries render
/// thread i made (a pool of as many threads as the render's). Returns all the answers.
pub fn replay(pool: &rayon::ThreadPool, accel: &dyn Accel, recording: &Recording) -> Answers {
    let per_thread = pool.broadcast(|ctx| {
        let mut answers = Answers::default();
        // With fewer threads than logs (never, with the render's pool size), a thread
        // takes every log its index is congruent to.
        for log in recording.logs.iter().skip(ctx.index()).step_by(ctx.num_threads()) {
            answers.add(replay_log(accel, log));
        }
        answers
    });
    let mut all = Answers::default();
    for a in per_thread {
        all.add(a);
    }
    all
}
