//! A small propagation driver: pieces strung together at the events, window ends restarted,
//! stroboscopic points sampled inside windows (no restart there).

use super::flow::SeriesFlow;
use super::system::SeriesError;

/// A take-off or a touch-down of one person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrowdEvent {
    /// Its time.
    pub tau: f64,
    /// The person (0-based).
    pub person: usize,
    /// `true` for a take-off (contact -> flight), `false` for a touch-down.
    pub take_off: bool,
}

/// What [`propagate`] passed through.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Run {
    /// Every event, in time order (people switching together in increasing index).
    pub events: Vec<CrowdEvent>,
    /// The stroboscopic times `tau_start + n T`, `n = 1, 2, ...`, up to the end.
    pub strobe_tau: Vec<f64>,
    /// The states at those times, one after another (`2K + 2M` each).
    pub strobe_x: Vec<f64>,
    /// Pieces (an event or a window end each).
    pub pieces: u64,
}

/// Propagates `flow` from its start `flow.tau0()` (the people switched there on their surface)
/// to `tau_end`: search
/// ([`SeriesFlow::next_break`]), end the piece at the break, switch, restart in place
/// ([`SeriesFlow::advance_to`]); with a `period` `T`, the state at `tau_start + n T` is recorded
/// (evaluated inside the window it falls in). The flow is left at its last restart, valid at
/// `tau_end`. `Err` only where no progress can be made (a state grown to overflow).
pub fn propagate(
    flow: &mut SeriesFlow,
    tau_end: f64,
    period: Option<f64>,
    run: &mut Run,
) -> Result<(), SeriesError> {
    let start = flow.tau0();
    let dim = flow.dim();
    let mut strobe_n = 1u64;
    let strobe = |n: u64| period.map(|t| start + n as f64 * t);
    let mut from = start;
    // The people switched where the window began are on their surface there.
    let mut on: Vec<usize> = flow.switched_at_tau0().to_vec();
    let mut sw: Vec<usize> = Vec::new();
    let mut x = vec![0.0; dim];
    if tau_end <= start {
        return Ok(());
    }
    loop {
        let target = strobe(strobe_n).map_or(tau_end, |t| t.min(tau_end));
        let (t, switched) = flow.next_break(from, target, &on);
        sw.clear();
        sw.extend_from_slice(switched);
        if !sw.is_empty() {
            for &k in &sw {
                run.events.push(super::CrowdEvent {
                    tau: t,
                    person: k,
                    take_off: flow.contact().contains(k),
                });
            }
            flow.advance_to(t, &sw);
            run.pieces += 1;
            from = t;
            std::mem::swap(&mut on, &mut sw);
            continue;
        }
        if t >= target {
            if strobe(strobe_n).is_some_and(|s| s <= tau_end && t >= s) {
                flow.state(t, &mut x);
                run.strobe_tau.push(t);
                run.strobe_x.extend_from_slice(&x);
                strobe_n += 1;
            }
            if t >= tau_end {
                return Ok(());
            }
            if t < flow.window_end() {
                from = t;
                on.clear();
                continue;
            }
        }
        // The window's end: a piece end with no switch.
        if !(t > from || t > flow.tau0()) {
            return Err(SeriesError::Time { tau: t });
        }
        flow.advance_to(t, &[]);
        run.pieces += 1;
        from = t;
        on.clear();
    }
}
