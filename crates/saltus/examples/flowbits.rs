//! The bits of a long exact run, to check that a change to the search changes no result:
//! `flowbits eta periods` prints, per period, the Poincare point, the Jacobian, the contact
//! time and the event and evaluation counts, and every event, all as raw bits in hex.
use saltus::engine::events::EventKind;
use saltus::engine::propagate::{ContactTime, HybridEvent, HybridObserver, Propagator};
use saltus::engine::system::{Hybrid, Space};
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::{FloorFlow, JumperFloor};
use std::io::Write;

/// The period's events (kind, tau, z, z') and its contact time.
struct Log {
    events: Vec<(EventKind, f64, f64, f64)>,
    contact: ContactTime,
}

impl HybridObserver<FloorFlow> for Log {
    fn segment(&mut self, flow: &FloorFlow, a: f64, b: f64) {
        self.contact.segment(flow, a, b);
    }
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        let kind = if e.took_off(0) {
            EventKind::TakeOff
        } else {
            EventKind::TouchDown
        };
        self.events.push((kind, e.tau, e.x[0], e.x[1]));
    }
}

fn main() -> saltus::Result<()> {
    let mut args = std::env::args().skip(1);
    let eta: f64 = args.next().map_or(1.8, |s| s.parse().unwrap());
    let periods: u32 = args.next().map_or(100_000, |s| s.parse().unwrap());
    let params = Params::new(0.1, 0.9, eta)?;
    let sys = JumperFloor::new(params)?;
    let space = sys.space();
    let mut prop = Propagator::new(sys, 0.0, &[-1.0, 0.0])?;
    let out = std::io::stdout();
    let mut out = std::io::BufWriter::new(out.lock());
    let mut log = Log {
        events: Vec::new(),
        contact: ContactTime::new(1),
    };
    let mut j = space.identity();
    for k in 1..=periods {
        log.events.clear();
        log.contact.reset();
        space.set_identity(&mut j);
        let step = prop.advance(f64::from(k) * params.period(), &mut log, Some(&mut j))?;
        let x = prop.x();
        write!(
            out,
            "{k} {:016x} {:016x} {:016x} | {:016x} {:016x} {:016x} {:016x} {:016x} {} {}",
            prop.tau().to_bits(),
            x[0].to_bits(),
            x[1].to_bits(),
            j[0][0].to_bits(),
            j[0][1].to_bits(),
            j[1][0].to_bits(),
            j[1][1].to_bits(),
            log.contact.time[0].to_bits(),
            step.events,
            step.evaluations
        )
        .unwrap();
        for (kind, tau, z, zdot) in &log.events {
            write!(
                out,
                " {kind:?}:{:016x}:{:016x}:{:016x}",
                tau.to_bits(),
                z.to_bits(),
                zdot.to_bits()
            )
            .unwrap();
        }
        writeln!(out).unwrap();
    }
    Ok(())
}
