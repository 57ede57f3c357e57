//! `mrpedal`: the command-line tool on the pedal simulator core.

fn main() -> std::process::ExitCode {
    mrpedal::cli::main()
}
