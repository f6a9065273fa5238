fn main() {
    // Output piped into `head` (or a closed pager) ends the program quietly, as for any Unix
    // tool, instead of panicking on the broken pipe: Rust ignores SIGPIPE by default.
    // SAFETY: restoring a signal's default disposition before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(mcts_cem::cli::main());
}
