//! Finite unions of closed intervals of the real line: the sets of jumping rates a study
//! reports (where stable period-1 jumping exists, where it is lost), with their measure.
//!
//! A set is kept normalised: sorted, disjoint, each `from <= to` (touching intervals merged).

use serde::{Deserialize, Serialize};

/// A closed interval `[from, to]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The lower end (serialised as `start`, docs/conventions.md).
    #[serde(rename = "start", alias = "from")]
    pub from: f64,
    /// The upper end (serialised as `stop`).
    #[serde(rename = "stop", alias = "to")]
    pub to: f64,
}

impl Interval {
    /// `[min(a, b), max(a, b)]`; NaN ends where either is NaN (`f64::min` would drop it and
    /// make a point of the other), so that [`union`] drops the interval.
    pub fn new(a: f64, b: f64) -> Interval {
        if a.is_nan() || b.is_nan() {
            return Interval {
                from: f64::NAN,
                to: f64::NAN,
            };
        }
        Interval {
            from: a.min(b),
            to: a.max(b),
        }
    }

    /// Its length `to - from`.
    pub fn width(&self) -> f64 {
        self.to - self.from
    }

    /// Whether `x` lies in it.
    pub fn contains(&self, x: f64) -> bool {
        self.from <= x && x <= self.to
    }
}

/// The normalised union of `v`: sorted by lower end, overlapping or touching intervals merged;
/// intervals with a non-finite end are dropped.
pub fn union(mut v: Vec<Interval>) -> Vec<Interval> {
    v.retain(|i| i.from.is_finite() && i.to.is_finite());
    v.sort_by(|a, b| a.from.total_cmp(&b.from));
    let mut out: Vec<Interval> = Vec::with_capacity(v.len());
    for i in v {
        match out.last_mut() {
            Some(last) if i.from <= last.to => last.to = last.to.max(i.to),
            _ => out.push(i),
        }
    }
    out
}

/// The total length of a normalised set.
pub fn measure(set: &[Interval]) -> f64 {
    // From +0 (an empty float sum is -0).
    set.iter().fold(0.0, |m, i| m + i.width())
}

/// The intersection of two normalised sets (normalised).
pub fn intersect(a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    let mut out = Vec::new();
    for x in a {
        for y in b {
            let (lo, hi) = (x.from.max(y.from), x.to.min(y.to));
            if lo <= hi {
                out.push(Interval { from: lo, to: hi });
            }
        }
    }
    union(out)
}

/// The closure of `within` minus the normalised set `a` (normalised; the gaps of `a` in
/// `within`, each with its ends).
pub fn complement(a: &[Interval], within: Interval) -> Vec<Interval> {
    let mut out = Vec::new();
    let mut lo = within.from;
    for i in intersect(a, &[within]) {
        if i.from > lo {
            out.push(Interval {
                from: lo,
                to: i.from,
            });
        }
        lo = lo.max(i.to);
    }
    if lo < within.to {
        out.push(Interval {
            from: lo,
            to: within.to,
        });
    }
    out
}

/// The closure of `a` minus `b` (both normalised): `a` intersected with the gaps of `b`.
pub fn difference(a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    let Some(hull) = hull(a) else {
        return Vec::new();
    };
    // Zero-length remnants at the ends of b's intervals are not part of the difference.
    intersect(a, &complement(b, hull))
        .into_iter()
        .filter(|i| i.width() > 0.0)
        .collect()
}

/// The smallest interval holding a normalised set (`None` for the empty set).
pub fn hull(a: &[Interval]) -> Option<Interval> {
    Some(Interval {
        from: a.first()?.from,
        to: a.last()?.to,
    })
}

/// Whether `x` lies in the normalised set.
pub fn contains(set: &[Interval], x: f64) -> bool {
    set.iter().any(|i| i.contains(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(a: f64, b: f64) -> Interval {
        Interval::new(a, b)
    }

    #[test]
    fn union_merges_and_sorts() {
        let u = union(vec![iv(3.0, 4.0), iv(0.0, 1.0), iv(0.5, 2.0), iv(2.0, 2.5)]);
        assert_eq!(u, vec![iv(0.0, 2.5), iv(3.0, 4.0)]);
        assert_eq!(measure(&u), 3.5);
        assert!(union(vec![iv(f64::NAN, 1.0)]).is_empty());
    }

    #[test]
    fn set_algebra() {
        let a = vec![iv(0.0, 2.0), iv(3.0, 5.0)];
        let b = vec![iv(1.0, 4.0)];
        assert_eq!(intersect(&a, &b), vec![iv(1.0, 2.0), iv(3.0, 4.0)]);
        assert_eq!(
            complement(&a, iv(-1.0, 6.0)),
            vec![iv(-1.0, 0.0), iv(2.0, 3.0), iv(5.0, 6.0)]
        );
        assert_eq!(difference(&a, &b), vec![iv(0.0, 1.0), iv(4.0, 5.0)]);
        assert_eq!(measure(&difference(&b, &b)), 0.0);
        assert!(contains(&a, 4.0) && !contains(&a, 2.5));
    }
}
