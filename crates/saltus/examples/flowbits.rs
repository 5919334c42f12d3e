//! The bits of a long exact run, to check that a change to the search changes no result:
//! `flowbits eta periods` prints, per period, the Poincare point, the Jacobian, the contact
//! time and the event and evaluation counts, and every event, all as raw bits in hex.
use saltus::events::Event;
use saltus::model::{Params, State};
use saltus::propagate::{Observer, Propagator};
use std::io::Write;

struct Events(Vec<Event>);

impl Observer for Events {
    fn event(&mut self, e: &Event) {
        self.0.push(*e);
    }
}

fn main() -> saltus::Result<()> {
    let mut args = std::env::args().skip(1);
    let eta: f64 = args.next().map_or(1.8, |s| s.parse().unwrap());
    let periods: u32 = args.next().map_or(100_000, |s| s.parse().unwrap());
    let params = Params::new(0.1, 0.9, eta)?;
    let mut prop = Propagator::new(params, State::at_rest(0.0));
    let out = std::io::stdout();
    let mut out = std::io::BufWriter::new(out.lock());
    let mut obs = Events(Vec::new());
    for k in 1..=periods {
        obs.0.clear();
        let adv = prop.advance(f64::from(k) * params.period(), &mut obs);
        let s = prop.state();
        let j = adv.jacobian;
        write!(
            out,
            "{k} {:016x} {:016x} {:016x} | {:016x} {:016x} {:016x} {:016x} {:016x} {} {}",
            s.tau.to_bits(),
            s.z.to_bits(),
            s.zdot.to_bits(),
            j[0][0].to_bits(),
            j[0][1].to_bits(),
            j[1][0].to_bits(),
            j[1][1].to_bits(),
            adv.contact_time.to_bits(),
            adv.events,
            adv.evaluations
        )
        .unwrap();
        for e in &obs.0 {
            write!(
                out,
                " {:?}:{:016x}:{:016x}:{:016x}",
                e.kind,
                e.tau.to_bits(),
                e.z.to_bits(),
                e.zdot.to_bits()
            )
            .unwrap();
        }
        writeln!(out).unwrap();
    }
    Ok(())
}
