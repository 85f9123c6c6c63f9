//! `cargo run -p pkm-dsl --example check -- FILE.robot`: print the diagnostics of a model file.

fn main() -> std::process::ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: check FILE.robot");
        return std::process::ExitCode::from(2);
    };
    let src = match std::fs::read_to_string(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: cannot read {path}: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    match pkm_dsl::compile(&src) {
        Ok(m) => {
            println!(
                "{path}: ok ({} pose variables, {} chains, {} sensors)",
                m.pose.len(),
                m.chains.len(),
                m.sensors.len()
            );
            std::process::ExitCode::SUCCESS
        }
        Err(d) => {
            eprint!("{}", d.render(&path, &src));
            std::process::ExitCode::FAILURE
        }
    }
}
