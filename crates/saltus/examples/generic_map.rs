//! Times a 50 x 50 regime map of the coupled model over (omega, mu), one group, through the
//! generic analyses: `cargo run --release -p saltus --example generic_map [nx ny transient keep]`.

use saltus::analysis::classify::RunSpec;
use saltus::analysis::map::{self, Axis, MapConfig};
use saltus::models::jumper_structure::{
    CoupledParams, Group, Harmonic, JumperStructure, Structure,
};

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("a count"))
        .collect();
    let get = |i: usize, d: usize| a.get(i).copied().unwrap_or(d);
    let sys = JumperStructure::new(CoupledParams {
        omega: 1.0,
        structure: Structure {
            beta: 1.6,
            zeta: 0.05,
        },
        groups: vec![Group::passive(0.1, 0.1)],
        shaker: vec![Harmonic {
            n: 1,
            amplitude: 1.8,
            phase: 0.0,
        }],
    })
    .expect("valid parameters");
    let cfg = MapConfig {
        x: Axis::new("omega", 0.5, 2.0, get(0, 50)),
        y: Axis::new("mu", 0.0, 0.5, get(1, 50)),
        run: RunSpec {
            transient: get(2, 200) as u64,
            keep: get(3, 100) as u64,
            tolerance: 1e-6,
            samples_per_period: 0,
        },
        fresh: false,
        limits: Default::default(),
    };
    let t = std::time::Instant::now();
    let rows = map::compute(&sys, &cfg, &|| {}).expect("the map");
    let secs = t.elapsed().as_secs_f64();
    let text = map::to_text(&sys, &cfg, &rows);
    let mut labels = std::collections::BTreeMap::new();
    for c in rows.iter().flatten() {
        *labels.entry(c.regime.label()).or_insert(0usize) += 1;
    }
    println!(
        "{} x {} cells, transient {} keep {}, {} threads: {secs:.2} s ({:.2} ms/cell), {} bytes",
        cfg.x.n,
        cfg.y.n,
        cfg.run.transient,
        cfg.run.keep,
        rayon::current_num_threads(),
        1e3 * secs / (cfg.x.n * cfg.y.n) as f64,
        text.len()
    );
    println!("labels: {labels:?}");
}
