//! Issue #15: writing the Fig-6 sweep (eta from 0 to 3 in 3001 values, 100 kept periods: 300 100
//! Poincare rows) must cost at most 10% of computing it. The sweep is computed once; each
//! benchmark builds its table and writes it: as CSV to memory and to a file, as Parquet, and, for
//! comparison, as the CLI wrote it before (the `csv` crate, one `String` per field).
use criterion::{Criterion, criterion_group, criterion_main};
use saltus::analysis::simulate::Admissibility;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::sweep::{Direction, Sweep, SweepConfig, SweepParam, sweep};
use std::hint::black_box;
use std::io::Write;

fn fig6() -> Sweep {
    let config = SweepConfig {
        param: SweepParam::Eta,
        from: 0.0,
        to: 3.0,
        steps: 3001,
        direction: Direction::Up,
        base: Params::new(0.1, 0.9, 0.0).unwrap(),
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    sweep(&config, &|| {}).unwrap()
}

/// The sweep's CSV as the CLI wrote it before issue #15.
fn csv_crate(w: &mut dyn Write, s: &Sweep) {
    let mut csv = csv::Writer::from_writer(w);
    let t = s.table().unwrap();
    let names: Vec<&str> = t.columns().iter().map(|c| c.name.as_str()).collect();
    csv.write_record(&names).unwrap();
    for (direction, points) in [("up", &s.up), ("down", &s.down)] {
        for p in points {
            for (k, q) in p.poincare.iter().enumerate() {
                csv.write_record([
                    direction.to_string(),
                    p.value.to_string(),
                    k.to_string(),
                    q[0].to_string(),
                    q[1].to_string(),
                    p.period.to_string(),
                    p.regime.label(),
                    p.f_min.to_string(),
                    p.f_max.to_string(),
                    p.z_max.to_string(),
                    p.admissible.force_ok.to_string(),
                    p.admissible.compression_ok.to_string(),
                    p.transient_used.to_string(),
                    p.settled.to_string(),
                    p.transient_end.name().to_string(),
                ])
                .unwrap();
            }
        }
    }
    csv.flush().unwrap();
}

fn output(c: &mut Criterion) {
    let s = fig6();
    let mut group = c.benchmark_group("fig6_output");
    group.sample_size(10);
    let mut buf = Vec::with_capacity(40 << 20);
    group.bench_function("table", |b| b.iter(|| black_box(s.table().unwrap().rows())));
    group.bench_function("csv_to_memory", |b| {
        b.iter(|| {
            buf.clear();
            s.table().unwrap().write_csv(&mut buf).unwrap();
            black_box(buf.len())
        })
    });
    let path = std::env::temp_dir().join(format!("saltus-bench-{}.csv", std::process::id()));
    group.bench_function("csv_to_file", |b| {
        b.iter(|| {
            let f = std::fs::File::create(&path).unwrap();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
            s.table().unwrap().write_csv(&mut w).unwrap();
            w.into_inner().unwrap().sync_all().unwrap();
        })
    });
    group.bench_function("csv_crate_before_issue_15", |b| {
        b.iter(|| {
            buf.clear();
            csv_crate(&mut buf, &s);
            black_box(buf.len())
        })
    });
    group.bench_function("parquet_to_memory", |b| {
        b.iter(|| {
            black_box(
                saltus_report::parquet::to_bytes(&s.table().unwrap())
                    .unwrap()
                    .len(),
            )
        })
    });
    group.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, output);
criterion_main!(benches);
