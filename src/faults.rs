//! Fault injection for the fault suite (`tests/faults.rs`): environment variables that make this
//! process fail, halt, stall or produce NaN at a chosen point, so a test can kill it there or
//! watch how it copes. Each is read once; unset, a hook costs a load and a compare.
//!
//! | variable | effect |
//! |---|---|
//! | `MCTS_CEM_FAIL_WRITE=N` | the N-th atomic write fails as a full disk would, after writing half its temporary file |
//! | `MCTS_CEM_HALT_AFTER=N` | the process exits (code 99, no clean-up) right after its N-th checkpoint |
//! | `MCTS_CEM_STALL=POINT:N` | the process stops for good at the N-th time it reaches POINT, after saying so on stderr: `write` (an atomic write's temporary file synced, not yet renamed), `train` (a training epoch begun) |
//! | `MCTS_CEM_NAN_RETURNS=1` | every CEM fit sees its first candidate's return as NaN |
//! | `MCTS_CEM_AWAIT_SIGNAL=N` | before the process's N-th decision (all episodes, all trials, counted from 1), say so on stderr and wait until a Ctrl-C or SIGTERM is asked for (`interrupt::requested`), then go on: a signal lands inside an episode whatever the machine's speed |

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

fn number(var: &str) -> Option<u64> {
    std::env::var(var).ok()?.parse().ok()
}

/// Counts a hook's calls and says whether this one is the chosen N-th.
struct Nth {
    target: OnceLock<Option<u64>>,
    calls: AtomicU64,
}

impl Nth {
    const fn new() -> Self {
        Self { target: OnceLock::new(), calls: AtomicU64::new(0) }
    }

    fn hit(&self, target: impl FnOnce() -> Option<u64>) -> Option<u64> {
        let target = (*self.target.get_or_init(target))?;
        let n = self.calls.fetch_add(1, Ordering::SeqCst) + 1;
        (n == target).then_some(n)
    }
}

static FAIL_WRITE: Nth = Nth::new();
static HALT_AFTER: Nth = Nth::new();
static STALL_WRITE: Nth = Nth::new();
static STALL_TRAIN: Nth = Nth::new();
static NAN_RETURNS: OnceLock<bool> = OnceLock::new();
static AWAIT_SIGNAL: Nth = Nth::new();

/// Before a decision: on the one `MCTS_CEM_AWAIT_SIGNAL` chose, announce it and wait for a stop
/// to be asked for.
pub fn await_signal_before_decision() {
    if let Some(n) = AWAIT_SIGNAL.hit(|| number("MCTS_CEM_AWAIT_SIGNAL")) {
        eprintln!("awaiting a signal before decision {n}");
        while !crate::interrupt::requested() {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
}

/// `Some(n)` when this atomic write is the one `MCTS_CEM_FAIL_WRITE` chose.
pub fn fail_this_write() -> Option<u64> {
    FAIL_WRITE.hit(|| number("MCTS_CEM_FAIL_WRITE"))
}

/// After a checkpoint: exit 99 on the one `MCTS_CEM_HALT_AFTER` chose.
pub fn after_checkpoint() {
    if HALT_AFTER.hit(|| number("MCTS_CEM_HALT_AFTER")).is_some() {
        std::process::exit(99);
    }
}

/// The points `MCTS_CEM_STALL` can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    Write,
    Train,
}

/// Stop here for good (until killed) when `MCTS_CEM_STALL` names this point and count.
pub fn stall(point: Point) {
    let (counter, name) = match point {
        Point::Write => (&STALL_WRITE, "write"),
        Point::Train => (&STALL_TRAIN, "train"),
    };
    let chosen = || {
        let value = std::env::var("MCTS_CEM_STALL").ok()?;
        let (p, n) = value.split_once(':')?;
        (p == name).then(|| n.parse().ok()).flatten()
    };
    if let Some(n) = counter.hit(chosen) {
        eprintln!("stalled at {name} {n}");
        loop {
            std::thread::park();
        }
    }
}

/// Whether `MCTS_CEM_NAN_RETURNS` asks CEM to see a NaN return.
pub fn nan_returns() -> bool {
    *NAN_RETURNS.get_or_init(|| std::env::var("MCTS_CEM_NAN_RETURNS").is_ok_and(|v| v == "1"))
}
