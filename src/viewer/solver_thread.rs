//! The viewer's solver thread: the UI hands it requests and never waits.
//!
//! Rules (tested below without a UI):
//! - requests are coalesced: when the thread gets to work, only the newest
//!   pending request is solved, older ones are dropped unsolved;
//! - a job running when a newer request arrives can see that it is
//!   superseded ([`Job::superseded`]) and stop early;
//! - every reply carries the id of the request it answers, and a
//!   [`LatestReply`] slot accepts a reply only if it is newer than the one it
//!   holds, so a stale result never replaces a newer one;
//! - a job that fails or panics is a reply with an error; the thread lives on;
//! - [`Busy`] tells another thread whether this one has work in hand, so a
//!   background job can give way to an urgent one on a machine with few cores.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the solver thread runs: one request in, one result out.
pub trait Backend: Send + 'static {
    type Request: Send + 'static;
    type Output: Send + 'static;
    fn run(&mut self, request: &Self::Request, job: &Job) -> Result<Self::Output, String>;
}

/// A running job's view of the thread: whether a newer request is waiting,
/// and a place to say which stage it is in.
pub struct Job {
    id: u64,
    latest: Arc<AtomicU64>,
    stage: Arc<Mutex<String>>,
}

impl Job {
    /// True once a newer request has been submitted.
    pub fn superseded(&self) -> bool {
        self.latest.load(Ordering::SeqCst) > self.id
    }

    pub fn set_stage(&self, stage: &str) {
        set(&self.stage, stage);
    }

    /// `set_stage` as a shareable function, for progress told from deep in a
    /// solve (a `Timings` observer, from the solver's own worker threads).
    pub fn stage_reporter(&self) -> Arc<dyn Fn(&str) + Send + Sync> {
        let stage = Arc::clone(&self.stage);
        Arc::new(move |s: &str| set(&stage, s))
    }
}

fn set(slot: &Mutex<String>, stage: &str) {
    if let Ok(mut s) = slot.lock() {
        stage.clone_into(&mut s);
    }
}

/// The answer to one request.
pub struct Reply<T> {
    pub id: u64,
    pub outcome: Result<T, String>,
    /// Time from the start of the job to its reply.
    pub elapsed: Duration,
}

/// Where the UI is: what it last asked for, and what is running.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// The id of the request being solved and how long it has run, if any.
    pub running: Option<(u64, Duration)>,
    pub stage: String,
}

struct Shared {
    latest: Arc<AtomicU64>,
    /// Id of the newest request answered.
    answered: Arc<AtomicU64>,
    stage: Arc<Mutex<String>>,
    running: Mutex<Option<(u64, Instant)>>,
}

pub struct SolverThread<B: Backend> {
    requests: Option<Sender<(u64, B::Request)>>,
    replies: Receiver<Reply<B::Output>>,
    shared: Arc<Shared>,
    next_id: u64,
    handle: Option<JoinHandle<()>>,
}

impl<B: Backend> SolverThread<B> {
    /// Starts the thread; `wake` is called after each reply (the viewer
    /// passes egui's `request_repaint`).
    pub fn spawn(mut backend: B, wake: impl Fn() + Send + 'static) -> Self {
        let (request_tx, request_rx) = channel::<(u64, B::Request)>();
        let (reply_tx, reply_rx) = channel();
        let shared = Arc::new(Shared {
            latest: Arc::new(AtomicU64::new(0)),
            answered: Arc::new(AtomicU64::new(0)),
            stage: Arc::new(Mutex::new(String::new())),
            running: Mutex::new(None),
        });
        let worker = Arc::clone(&shared);
        let handle = std::thread::Builder::new()
            .name("railmodes solver".into())
            .spawn(move || {
                while let Some((id, request)) = newest(&request_rx) {
                    *worker.running.lock().expect("solver state") = Some((id, Instant::now()));
                    let job = Job { id, latest: Arc::clone(&worker.latest), stage: Arc::clone(&worker.stage) };
                    let started = Instant::now();
                    let outcome = catch_unwind(AssertUnwindSafe(|| backend.run(&request, &job)))
                        .unwrap_or_else(|panic| Err(format!("the solver failed: {}", panic_message(&*panic))));
                    *worker.running.lock().expect("solver state") = None;
                    job.set_stage("");
                    worker.answered.store(id, Ordering::SeqCst);
                    if reply_tx.send(Reply { id, outcome, elapsed: started.elapsed() }).is_err() {
                        return;
                    }
                    wake();
                }
            })
            .expect("spawning the solver thread");
        SolverThread { requests: Some(request_tx), replies: reply_rx, shared, next_id: 0, handle: Some(handle) }
    }

    /// Queues a request and returns its id; ids grow with every call.
    pub fn submit(&mut self, request: B::Request) -> u64 {
        self.next_id += 1;
        self.shared.latest.store(self.next_id, Ordering::SeqCst);
        if let Some(tx) = &self.requests {
            // A send fails only if the thread is gone; `poll` then reports nothing new.
            let _ = tx.send((self.next_id, request));
        }
        self.next_id
    }

    /// The replies that arrived since the last call, oldest first.
    pub fn poll(&self) -> Vec<Reply<B::Output>> {
        self.replies.try_iter().collect()
    }

    /// Id of the newest request submitted (0 before the first).
    pub fn latest_id(&self) -> u64 {
        self.next_id
    }

    /// A handle that reads whether this thread has a request queued or running.
    pub fn busy(&self) -> Busy {
        Busy { latest: Arc::clone(&self.shared.latest), answered: Arc::clone(&self.shared.answered) }
    }

    pub fn progress(&self) -> Progress {
        let running = self.shared.running.lock().ok().and_then(|r| r.map(|(id, t)| (id, t.elapsed())));
        let stage = self.shared.stage.lock().map(|s| s.clone()).unwrap_or_default();
        Progress { running, stage }
    }
}

impl<B: Backend> Drop for SolverThread<B> {
    /// Closing the channel ends the thread after its current job.
    fn drop(&mut self) {
        self.requests = None;
        // A running job sees itself superseded and stops early.
        self.shared.latest.store(u64::MAX, Ordering::SeqCst);
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

/// Whether a solver thread has work in hand: a request submitted and not yet
/// answered (queued or running).
#[derive(Clone)]
pub struct Busy {
    latest: Arc<AtomicU64>,
    answered: Arc<AtomicU64>,
}

impl Busy {
    pub fn get(&self) -> bool {
        self.latest.load(Ordering::SeqCst) > self.answered.load(Ordering::SeqCst)
    }
}

/// Blocks for a request, then skips to the newest one queued behind it.
/// `None` once the sending side is gone.
fn newest<R>(rx: &Receiver<(u64, R)>) -> Option<(u64, R)> {
    let mut request = rx.recv().ok()?;
    loop {
        match rx.try_recv() {
            Ok(newer) => request = newer,
            Err(TryRecvError::Empty) => return Some(request),
            Err(TryRecvError::Disconnected) => return Some(request),
        }
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// The newest reply seen so far, with the newest successful result kept
/// apart, so that an error is shown next to the last good result.
pub struct LatestReply<T> {
    /// Id of the newest reply accepted (good or bad).
    pub id: u64,
    /// The newest good result and its request id.
    pub good: Option<(u64, T)>,
    /// The error of the newest reply, if that reply failed.
    pub error: Option<String>,
    pub elapsed: Option<Duration>,
}

impl<T> Default for LatestReply<T> {
    fn default() -> Self {
        LatestReply { id: 0, good: None, error: None, elapsed: None }
    }
}

impl<T> LatestReply<T> {
    /// Takes `reply` if it answers a newer request than any accepted so
    /// far; returns whether it did.
    pub fn accept(&mut self, reply: Reply<T>) -> bool {
        if reply.id <= self.id {
            return false;
        }
        self.id = reply.id;
        self.elapsed = Some(reply.elapsed);
        match reply.outcome {
            Ok(value) => {
                self.good = Some((reply.id, value));
                self.error = None;
            }
            Err(e) => self.error = Some(e),
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::{sync_channel, SyncSender};

    /// Records what it solves; each job first waits for a go from the test,
    /// so the test decides what is queued while a job runs.
    struct Gated {
        go: Receiver<()>,
        solved: SyncSender<u32>,
    }

    impl Backend for Gated {
        type Request = u32;
        type Output = u32;
        fn run(&mut self, request: &u32, job: &Job) -> Result<u32, String> {
            self.go.recv().map_err(|e| e.to_string())?;
            let _ = self.solved.send(*request);
            match *request {
                0 => panic!("the backend panicked"),
                1 => Err("singular mass".into()),
                r if job.superseded() => Err(format!("{r} superseded")),
                r => Ok(r * 10),
            }
        }
    }

    fn gated() -> (SolverThread<Gated>, SyncSender<()>, Receiver<u32>) {
        let (go_tx, go_rx) = sync_channel(0);
        let (solved_tx, solved_rx) = sync_channel(16);
        (SolverThread::spawn(Gated { go: go_rx, solved: solved_tx }, || {}), go_tx, solved_rx)
    }

    fn wait_replies(thread: &SolverThread<Gated>, n: usize) -> Vec<Reply<u32>> {
        let mut out = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(10);
        while out.len() < n && Instant::now() < deadline {
            out.extend(thread.poll());
            std::thread::sleep(Duration::from_millis(2));
        }
        out
    }

    #[test]
    fn requests_queued_behind_a_running_job_are_coalesced_to_the_newest() {
        let (mut thread, go, solved) = gated();
        let first = thread.submit(5);
        // Wait until the job for 5 has started (the thread blocks on `go`).
        while thread.progress().running.is_none() {
            std::thread::sleep(Duration::from_millis(1));
        }
        for r in [6, 7, 8] {
            thread.submit(r);
        }
        go.send(()).unwrap(); // 5 finishes, superseded by now
        go.send(()).unwrap(); // the next job: only 8 should be solved
        let replies = wait_replies(&thread, 2);
        assert_eq!(solved.try_iter().collect::<Vec<_>>(), vec![5, 8]);
        assert_eq!(replies.iter().map(|r| r.id).collect::<Vec<_>>(), vec![first, thread.latest_id()]);
        assert_eq!(replies[0].outcome, Err("5 superseded".to_string()));
        assert_eq!(replies[1].outcome, Ok(80));
    }

    #[test]
    fn busy_from_submit_until_the_newest_request_is_answered() {
        let (mut thread, go, _solved) = gated();
        let busy = thread.busy();
        assert!(!busy.get());
        thread.submit(5);
        assert!(busy.get(), "queued, not yet running");
        while thread.progress().running.is_none() {
            std::thread::sleep(Duration::from_millis(1));
        }
        thread.submit(6);
        go.send(()).unwrap();
        wait_replies(&thread, 1);
        assert!(busy.get(), "5 answered, 6 still to solve");
        go.send(()).unwrap();
        wait_replies(&thread, 1);
        assert!(!busy.get());
    }

    #[test]
    fn a_stale_reply_never_replaces_a_newer_one() {
        let mut slot = LatestReply::default();
        let reply = |id, outcome| Reply { id, outcome, elapsed: Duration::ZERO };
        assert!(slot.accept(reply(3, Ok(30))));
        assert!(!slot.accept(reply(2, Ok(20))));
        assert_eq!(slot.good, Some((3, 30)));
        assert!(slot.accept(reply(4, Err("boom".to_string()))));
        // The error is shown, the last good result stays.
        assert_eq!(slot.good, Some((3, 30)));
        assert_eq!(slot.error.as_deref(), Some("boom"));
        assert!(!slot.accept(reply(4, Ok(40))));
        assert!(slot.accept(reply(5, Ok(50))));
        assert_eq!((slot.good, slot.error), (Some((5, 50)), None));
    }

    #[test]
    fn a_failing_or_panicking_job_is_an_error_reply_and_the_thread_lives_on() {
        let (mut thread, go, _solved) = gated();
        thread.submit(0);
        go.send(()).unwrap();
        let panicked = wait_replies(&thread, 1);
        thread.submit(1);
        go.send(()).unwrap();
        let failed = wait_replies(&thread, 1);
        thread.submit(4);
        go.send(()).unwrap();
        let fine = wait_replies(&thread, 1);
        assert_eq!(panicked[0].outcome, Err("the solver failed: the backend panicked".to_string()));
        assert_eq!(failed[0].outcome, Err("singular mass".to_string()));
        assert_eq!(fine[0].outcome, Ok(40));
    }
}
