//! Errors that decide the exit code: bad input is exit 2, everything else exit 1.

/// Input the user can fix: a malformed manifest, a missing file, an unknown name, results
/// that belong to another configuration. The message names the file, the key and what was
/// expected; the CLI prints it and exits with code 2, having touched nothing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct InputError {
    pub message: String,
}

impl InputError {
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }
}

/// Exit code for bad input.
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code when some trial failed (the others ran and their results stand).
pub const EXIT_TRIAL_FAILED: i32 = 1;
/// Exit code of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;
/// Exit code of `estimate --limit-hours` when the projection is over the limit and not confirmed.
pub const EXIT_NEEDS_CONFIRMATION: i32 = 3;
