//! The paper's Fig. 6 sweep: eta from 0 to 3 at step 0.001, 200 + 100 periods per value.
//! `cargo run --release -p saltus --example fig6`
use saltus::model::{Admissibility, Params};
use saltus::sweep::{Direction, SweepConfig, SweepParam, sweep};

fn main() -> saltus::Result<()> {
    let config = SweepConfig {
        param: SweepParam::Eta,
        from: 0.0,
        to: 3.0,
        steps: 3001,
        direction: Direction::Up,
        base: Params::new(0.1, 0.9, 0.0)?,
        transient: 200,
        keep: 100,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let t = std::time::Instant::now();
    let s = sweep(&config, &|| {})?;
    eprintln!(
        "{} values in {:.3} s",
        s.up.len(),
        t.elapsed().as_secs_f64()
    );
    for tr in &s.transitions {
        println!(
            "{:>8} -> {:<8} between {:.3} and {:.3}",
            tr.from, tr.to, tr.between[0], tr.between[1]
        );
    }
    Ok(())
}
