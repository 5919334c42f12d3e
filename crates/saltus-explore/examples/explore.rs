//! `cargo run -p saltus-explore --example explore -- [SCENARIO] [--port N] [--bind IP]
//! [--out DIR] [--no-open]`: the server of `saltus explore`, for trying the page and for the
//! browser tests, until the CLI wires [`saltus_explore::serve`] in.

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut o = saltus_explore::Options::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value"));
        let r: Result<(), String> = match a.as_str() {
            "--port" => value("--port").and_then(|v| {
                v.parse()
                    .map(|p| o.port = Some(p))
                    .map_err(|_| format!("invalid --port '{v}'"))
            }),
            "--bind" => value("--bind").and_then(|v| {
                v.parse()
                    .map(|ip| o.bind = ip)
                    .map_err(|_| format!("invalid --bind '{v}'"))
            }),
            "--out" => value("--out").map(|v| o.out_dir = v.into()),
            "--no-open" => {
                o.open_browser = false;
                Ok(())
            }
            s if !s.starts_with('-') && o.scenario.is_none() => {
                o.scenario = Some(s.into());
                Ok(())
            }
            s => Err(format!("unexpected argument '{s}'")),
        };
        if let Err(e) = r {
            eprintln!("saltus explore: {e}");
            return ExitCode::from(2);
        }
    }
    match saltus_explore::serve(o) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("saltus explore: {e}");
            ExitCode::FAILURE
        }
    }
}
