//! Ctrl-C (SIGINT) or SIGTERM during `run`: the first asks every trial to abandon the episode in
//! flight — a Sparse Mountain Car episode can take an hour, so waiting for it is no option — and
//! no new trial to start; every finished episode is already checkpointed, so rerunning resumes
//! exactly. A second signal exits at once with code 130.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Install the handlers (once per process, by the `run` command).
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as the earlier signal left it: the second exits.
        signal_hook::flag::register_conditional_shutdown(signal, 130, &REQUESTED)?;
        signal_hook::flag::register(signal, &REQUESTED)?;
    }
    Ok(())
}

/// Whether a stop was asked for: work in progress should end as soon as it can, saving nothing
/// half-done.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// What an abandoned piece of work says.
pub const INTERRUPTED: &str = "interrupted (Ctrl-C or SIGTERM)";
