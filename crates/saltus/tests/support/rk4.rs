//! A separately written integrator: classical fixed-step RK4 on the model of docs/model.md, with
//! events found by a sign check of `h` at step ends and located by bisection on a partial RK4
//! step. This is the method of a careful hand-rolled script; it shares no code with saltus.

#[derive(Debug, Clone, Copy)]
pub struct Model {
    pub gamma: f64,
    pub omega: f64,
    pub eta: f64,
}

impl Model {
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    fn h(&self, z: f64, v: f64) -> f64 {
        z + 2.0 * self.gamma * v
    }

    /// z'' of the phase (`contact` true: the leg force acts).
    fn accel(&self, contact: bool, tau: f64, z: f64, v: f64) -> f64 {
        let floor = self.eta * self.omega * self.omega * (self.omega * tau).cos();
        if contact {
            -1.0 - self.h(z, v) + floor
        } else {
            -1.0 + floor
        }
    }

    /// The RK4 increments (dz, dv) of one step of length dt.
    fn step(&self, contact: bool, tau: f64, z: f64, v: f64, dt: f64) -> (f64, f64) {
        let k1z = v;
        let k1v = self.accel(contact, tau, z, v);
        let k2z = v + 0.5 * dt * k1v;
        let k2v = self.accel(
            contact,
            tau + 0.5 * dt,
            z + 0.5 * dt * k1z,
            v + 0.5 * dt * k1v,
        );
        let k3z = v + 0.5 * dt * k2v;
        let k3v = self.accel(
            contact,
            tau + 0.5 * dt,
            z + 0.5 * dt * k2z,
            v + 0.5 * dt * k2v,
        );
        let k4z = v + dt * k3v;
        let k4v = self.accel(contact, tau + dt, z + dt * k3z, v + dt * k3v);
        (
            dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z),
            dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        )
    }

    /// True where the phase `contact` has ended at this state.
    fn left(&self, contact: bool, z: f64, v: f64) -> bool {
        let h = self.h(z, v);
        if contact { h > 0.0 } else { h < 0.0 }
    }
}

#[derive(Debug, Clone, Default)]
pub struct Rk4Run {
    /// (z, z') at the end of each period.
    pub poincare: Vec<[f64; 2]>,
    /// (is take-off, tau) of each event found.
    pub events: Vec<(bool, f64)>,
}

/// A state with Kahan-compensated accumulation, so that the roundoff of many tiny steps does not
/// pile up (without it, 1e5 steps per period drift by 1e-11 per period).
#[derive(Debug, Clone, Copy)]
struct Compensated {
    z: f64,
    v: f64,
    cz: f64,
    cv: f64,
}

impl Compensated {
    fn add(mut self, dz: f64, dv: f64) -> Self {
        let y = dz - self.cz;
        let t = self.z + y;
        self.cz = (t - self.z) - y;
        self.z = t;
        let y = dv - self.cv;
        let t = self.v + y;
        self.cv = (t - self.v) - y;
        self.v = t;
        self
    }
}

/// Integrates `periods` forcing periods from `(tau0, z0, v0)` with `steps` RK4 steps per period.
pub fn simulate(m: Model, tau0: f64, x0: [f64; 2], periods: usize, steps: usize) -> Rk4Run {
    let t_period = m.period();
    let dt = t_period / steps as f64;
    let mut x = Compensated {
        z: x0[0],
        v: x0[1],
        cz: 0.0,
        cv: 0.0,
    };
    let mut contact = m.h(x.z, x.v) <= 0.0;
    let mut run = Rk4Run::default();
    for n in 0..periods {
        for k in 0..steps {
            let start = tau0 + n as f64 * t_period + k as f64 * dt;
            let end = if k + 1 == steps {
                tau0 + (n + 1) as f64 * t_period
            } else {
                tau0 + n as f64 * t_period + (k + 1) as f64 * dt
            };
            let mut tau = start;
            loop {
                let after = |len: f64| {
                    let (dz, dv) = m.step(contact, tau, x.z, x.v, len);
                    x.add(dz, dv)
                };
                let full = after(end - tau);
                if !m.left(contact, full.z, full.v) {
                    x = full;
                    break;
                }
                // Bisection on the length of a partial step for the sign change of h.
                let (mut lo, mut hi) = (0.0, end - tau);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    let xm = after(mid);
                    if m.left(contact, xm.z, xm.v) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                x = after(hi);
                run.events.push((contact, tau + hi));
                tau += hi;
                contact = !contact;
                if tau >= end {
                    break;
                }
            }
        }
        run.poincare.push([x.z, x.v]);
    }
    run
}

/// A fixed-step RK4 run that only checks the sign of `h` at step ends (no refinement inside a
/// step): returns the number of sign changes it sees over `[tau0, tau_end]`.
pub fn sign_changes_seen(m: Model, tau0: f64, x0: [f64; 2], tau_end: f64, dt: f64) -> usize {
    let (mut z, mut v) = (x0[0], x0[1]);
    let mut contact = m.h(z, v) <= 0.0;
    let mut tau = tau0;
    let mut seen = 0;
    while tau < tau_end {
        let (dz, dv) = m.step(contact, tau, z, v, dt);
        z += dz;
        v += dv;
        tau += dt;
        if m.left(contact, z, v) {
            seen += 1;
            contact = !contact;
        }
    }
    seen
}
