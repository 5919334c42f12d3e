//! Times diffsol's Tsit45 on runs from rest and prints the Poincare points as JSON lines, for the
//! work-precision diagram of `bench/compare`.
//! `cargo run --release -p saltus-crosscheck --example workprecision -- ETA PERIODS TOL...`
use saltus_crosscheck::{Model, Tolerances, integrate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let etas: Vec<f64> = args[0]
        .split(',')
        .map(|v| v.parse().expect("eta"))
        .collect();
    let periods: usize = args[1].parse().expect("periods");
    for tol in &args[2..] {
        let tol: f64 = tol.parse().expect("tolerance");
        let start = std::time::Instant::now();
        let mut points = Vec::new();
        for &eta in &etas {
            let model = Model {
                gamma: 0.1,
                omega: 0.9,
                eta,
            };
            let outputs: Vec<f64> = (1..=periods).map(|n| n as f64 * model.period()).collect();
            let run = integrate(
                model,
                0.0,
                [-1.0, 0.0],
                None,
                &outputs,
                Tolerances {
                    rtol: tol,
                    atol: tol,
                },
            )
            .expect("diffsol run");
            points.push(run.outputs.iter().map(|o| [o[1], o[2]]).collect::<Vec<_>>());
        }
        let secs = start.elapsed().as_secs_f64();
        let pts: Vec<String> = points
            .iter()
            .map(|p| {
                format!(
                    "[{}]",
                    p.iter()
                        .map(|q| format!("[{:e},{:e}]", q[0], q[1]))
                        .collect::<Vec<_>>()
                        .join(",")
                )
            })
            .collect();
        println!(
            "{{\"tol\": {tol:e}, \"seconds\": {secs:e}, \"points\": [{}]}}",
            pts.join(",")
        );
    }
}
