use saltus::events::{Probe, first_up_crossing, h_functional};
use saltus::flow::{Coefficients, PhaseFlow};
use saltus::model::{Params, Phase, State};
use saltus::propagate::Propagator;
fn main() {
    let eta: f64 = std::env::args().nth(1).map_or(1.0, |s| s.parse().unwrap());
    let params = Params::new(0.1, 0.9, eta).unwrap();
    let coef = Coefficients::new(params);
    let mut prop = Propagator::new(params, State::at_rest(0.0));
    prop.advance(200.0 * params.period(), &mut ());
    let s = prop.state();
    let (mut tau, mut x, mut phase, mut on) = (s.tau, [s.z, s.zdot], prop.phase(), false);
    let gamma = 0.1;
    for n in 201..=203 {
        let tb = n as f64 * params.period();
        while tau < tb {
            let flow = PhaseFlow::new(&coef, phase, tau, x[0], x[1]);
            let sign = if phase == Phase::Contact { 1.0 } else { -1.0 };
            let bound = flow.derivative_bound(h_functional(gamma), 3);
            println!(
                "-- {phase:?} from {:.6} to {:.6} (on_surface {on})",
                tau - 200.0 * params.period(),
                tb - 200.0 * params.period()
            );
            let probe = |t: f64| {
                let p = flow.point(t);
                let k = p.kin;
                let pr = Probe {
                    g: sign * (k.z + 2.0 * gamma * k.zdot),
                    g1: sign * (k.zdot + 2.0 * gamma * k.zddot),
                    g2: sign * (k.zddot + 2.0 * gamma * k.zdddot),
                    k3: bound.at(&p, tb - t),
                };
                println!(
                    "   t {:.12} g {:+.3e} g1 {:+.3e} g2 {:+.3e} k3 {:.3e}",
                    t - tau,
                    pr.g,
                    pr.g1,
                    pr.g2,
                    pr.k3
                );
                pr
            };
            let r = first_up_crossing(probe, tau, tb, on);
            let end = r.unwrap_or(tb);
            x = flow.state(end);
            tau = end;
            if r.is_some() {
                phase = phase.other();
                on = true;
            } else {
                on = false;
            }
        }
    }
}
