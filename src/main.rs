fn main() {
    std::process::exit(mcts_cem::cli::main());
}
