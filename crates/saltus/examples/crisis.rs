//! Locates the explosion (boundary crisis) of the chaotic attractor at `Omega = 0.9`,
//! `gamma = 0.1`, `eta ~ 2.41` with [`saltus::analysis::crisis::locate_explosion`], and times it.
//!
//! `cargo run --release -p saltus --example crisis [quick]`

use saltus::analysis::crisis::{CrisisConfig, locate_explosion};
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::model::Params;

fn main() -> Result<(), saltus::Error> {
    let quick = std::env::args().any(|a| a == "quick");
    let config = if quick {
        CrisisConfig::quick()
    } else {
        CrisisConfig::standard()
    };
    let base =
        saltus::models::jumper_floor::JumperFloor::new(Params::new(0.1, 0.9, config.small)?)?;
    let t0 = std::time::Instant::now();
    let r = locate_explosion(&base, &config, &Unwatched)?;
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "apex: small attractor {:.4} (eta {}), large {:.4} (eta {}); threshold {:.4}",
        r.z_small, config.small, r.z_large, config.large, r.threshold
    );
    println!("eta        escapes censored  tau_esc      se     max_obs  fitted");
    for e in &r.escapes {
        let s = &e.stats;
        println!(
            "{:<10} {:>7} {:>8} {:>9.1} {:>8.1} {:>9} {}",
            e.value, s.escapes, s.censored, s.mean, s.stderr, s.max_observed, e.fitted
        );
    }
    if let Some(f) = &r.fit {
        println!(
            "fit: eta_c = {:.7} +- {:.2e} (profile [{:.7}, {:.7}]), kappa = {:.4} +- {:.4}, \
         C = {:.4e} +- {:.2e}, chi2 = {:.2} / {} dof (scale {:.2})",
            f.p_c,
            f.p_c_se,
            f.p_c_interval[0],
            f.p_c_interval[1],
            f.kappa,
            f.kappa_se,
            f.c,
            f.c_se,
            f.chi2,
            f.dof,
            f.scale
        );
    }
    println!(
        "escape onset bracket (unfitted below fitted): {:?}",
        r.onset
    );
    println!("bisected onset [holds, leaks]: {:?}", r.crisis);
    if let Some(g) = &r.fixed_fit {
        println!(
            "fit at eta_c = {:.7}: kappa = {:.4} +- {:.4}, C = {:.4e} +- {:.2e}, chi2 = {:.2} / {} dof",
            g.p_c, g.kappa, g.kappa_se, g.c, g.c_se, g.chi2, g.dof
        );
    }
    println!(
        "downward sweep: {} values from {} by {}; shown: falls, retries, changes of period",
        r.sweep.len(),
        config.large,
        config.sweep_step
    );
    let mut last_period = usize::MAX;
    for s in &r.sweep {
        if s.small || s.tried > 1 || s.period != last_period {
            println!(
                "  eta {:.5} apex_max {:.4} small {} tried {} period {}",
                s.value, s.apex_max, s.small, s.tried, s.period
            );
        }
        last_period = s.period;
    }
    println!(
        "interruptions (every start fell, large again below): {:?}",
        r.interruptions
    );
    println!("lower end of the large attractor: {:?}", r.lower_end);
    println!("wall time {wall:.1} s (std::time::Instant, --release)");
    Ok(())
}
