//! The census of valid crowds at scale (issue #22): the generator of `tests/census.rs` (the same
//! scenarios: the test runs indices 0..1000, this runs `0..N`), each scenario written as files,
//! loaded and simulated as a user runs it, the outcomes counted.
//!
//! ```text
//! cargo run --release -p saltus --example census [N = 100000] [START = 0]
//! cargo run --release -p saltus --example census show I [DIR]   # scenario I's files
//! ```
//!
//! Prints the tally (outcomes, the invariant of every 50th scenario, the features the scenarios
//! exercised), the failures' indices (each a reproducer: `census::case(i)` writes its file), the
//! slowest scenarios, the five checked invariants nearest the bound and the wall time; the scenarios run in parallel (rayon), and the counts do not depend on the
//! thread count. Exits 1 if any scenario failed or any invariant disagreed.

#[path = "../tests/census.rs"]
mod census;

use rayon::prelude::*;

fn main() {
    // `census show I [DIR]`: scenario I's files (in DIR, else the TOML on stdout).
    let raw: Vec<String> = std::env::args().skip(1).collect();
    if raw.first().map(String::as_str) == Some("show") {
        let i: u64 = raw.get(1).and_then(|a| a.parse().ok()).unwrap_or_else(|| {
            eprintln!("census: usage: census show I [DIR]");
            std::process::exit(2)
        });
        let c = census::case(i);
        match raw.get(2) {
            Some(dir) => {
                let path = census::write_case(&c, std::path::Path::new(dir)).unwrap_or_else(|e| {
                    eprintln!("census: cannot write {dir}: {e}");
                    std::process::exit(1)
                });
                println!("{}", path.display());
            }
            None => print!("{}{}", c.toml, c.csv.unwrap_or_default()),
        }
        return;
    }
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| {
            a.parse().unwrap_or_else(|_| {
                eprintln!("census: {a:?} is not a count (usage: census [N] [START])");
                std::process::exit(2)
            })
        })
        .collect();
    let n = args.first().copied().unwrap_or(100_000);
    let start = args.get(1).copied().unwrap_or(0);
    let root = census::scratch("example");
    let t0 = std::time::Instant::now();
    let done = std::sync::atomic::AtomicU64::new(0);
    // The scenarios in flight and when each started: a watchdog names those running for more
    // than a minute (a scenario that does not end is a failure to report with its index).
    let flight = std::sync::Arc::new(std::sync::Mutex::new(std::collections::BTreeMap::<
        u64,
        std::time::Instant,
    >::new()));
    {
        let flight = flight.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(std::time::Duration::from_secs(30));
                let long: Vec<(u64, u64)> = flight
                    .lock()
                    .map(|f| {
                        f.iter()
                            .map(|(i, t)| (*i, t.elapsed().as_secs()))
                            .filter(|(_, s)| *s >= 60)
                            .collect()
                    })
                    .unwrap_or_default();
                for (i, s) in long {
                    eprintln!("census: scenario {i} has run for {s} s");
                }
            }
        });
    }
    let records: Vec<census::Record> = (start..start + n)
        .into_par_iter()
        .map(|i| {
            if let Ok(mut f) = flight.lock() {
                f.insert(i, std::time::Instant::now());
            }
            let r = census::run_case(i, &root);
            if let Ok(mut f) = flight.lock() {
                f.remove(&i);
            }
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if d % 10_000 == 0 {
                eprintln!("census: {d} of {n} after {:.1?}", t0.elapsed());
            }
            r
        })
        .collect();
    let _ = std::fs::remove_dir_all(&root);
    let mut t = census::Tally::default();
    for r in &records {
        t.add(r);
    }
    print!("{}", t.report());
    let mut slow: Vec<&census::Record> = records.iter().collect();
    slow.sort_by(|a, b| b.seconds.total_cmp(&a.seconds));
    for r in slow.iter().take(8) {
        println!(
            "  slow: scenario {} ({:.2} s, K = {}, M = {}, {} events)",
            r.index, r.seconds, r.k, r.m, r.events
        );
    }
    // The checked invariants nearest the bound (`AGREE`): where an engine's accuracy moved.
    let mut agreed: Vec<(u64, &str, f64, bool)> = records
        .iter()
        .filter_map(|r| match r.check {
            census::Check::Agreed(kind, w) => Some((
                r.index,
                kind,
                w,
                matches!(r.outcome, census::Outcome::FellBack(_)),
            )),
            _ => None,
        })
        .collect();
    agreed.sort_by(|a, b| b.2.total_cmp(&a.2));
    for (i, kind, w, fell_back) in agreed.iter().take(5) {
        println!(
            "  nearest the bound: scenario {i} ({kind}{}): {w:.2e}",
            if *fell_back { ", fell back" } else { "" }
        );
    }
    println!(
        "scenarios {start}..{}: wall time {:.1?} on {} threads",
        start + n,
        t0.elapsed(),
        rayon::current_num_threads()
    );
    if !t.failures.is_empty() || !t.disagreements.is_empty() {
        std::process::exit(1);
    }
}
