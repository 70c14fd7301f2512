//! What a run measured: latency histograms (µs) of the successful requests and of
//! each kind of failure, per task ([`TaskStats`]) and merged ([`Totals`]).

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;
use std::time::Duration;

use hdrhistogram::Histogram;

use crate::call::Failure;

/// Largest latency the histogram holds (µs); larger values are clamped.
pub(crate) const MAX_LATENCY_US: u64 = 3_600_000_000;

pub(crate) fn new_histogram() -> Result<Histogram<u64>, String> {
    Histogram::new_with_bounds(1, MAX_LATENCY_US, 3).map_err(|e| format!("histogram: {e}"))
}

/// The failures of one key (e.g. `http 503`): how many, the first message, and how
/// long they took to come back (µs; for shed requests, the time to shed).
pub(crate) struct ErrorStats {
    pub(crate) count: u64,
    pub(crate) first: String,
    pub(crate) hist: Histogram<u64>,
}

impl ErrorStats {
    fn new(first: String) -> Result<Self, String> {
        Ok(Self {
            count: 0,
            first,
            hist: new_histogram()?,
        })
    }

    fn merge(&mut self, other: &ErrorStats) -> Result<(), String> {
        self.count += other.count;
        self.hist
            .add(&other.hist)
            .map_err(|e| format!("histogram: {e}"))
    }
}

/// One task's requests.
pub(crate) struct TaskStats {
    pub(crate) hist: Histogram<u64>,
    pub(crate) ok: u64,
    pub(crate) errors: BTreeMap<String, ErrorStats>,
}

impl TaskStats {
    pub(crate) fn new() -> Result<Self, String> {
        Ok(Self {
            hist: new_histogram()?,
            ok: 0,
            errors: BTreeMap::new(),
        })
    }

    /// Records one request that took `us` µs: into the successes, or under its
    /// failure's key (the first message of a key is kept).
    pub(crate) fn record(&mut self, res: Result<(), Failure>, us: u64) -> Result<(), String> {
        let us = us.clamp(1, MAX_LATENCY_US);
        match res {
            Ok(()) => {
                self.ok += 1;
                self.hist.saturating_record(us);
            }
            Err(f) => {
                let e = match self.errors.entry(f.key) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => e.insert(ErrorStats::new(f.message)?),
                };
                e.count += 1;
                e.hist.saturating_record(us);
            }
        }
        Ok(())
    }
}

/// Every task's requests, and how long the run took.
pub(crate) struct Totals {
    pub(crate) hist: Histogram<u64>,
    pub(crate) ok: u64,
    pub(crate) errors: BTreeMap<String, ErrorStats>,
    pub(crate) elapsed: Duration,
}

impl Totals {
    pub(crate) fn new() -> Result<Self, String> {
        Ok(Self {
            hist: new_histogram()?,
            ok: 0,
            errors: BTreeMap::new(),
            elapsed: Duration::ZERO,
        })
    }

    pub(crate) fn error_count(&self) -> u64 {
        self.errors.values().map(|e| e.count).sum()
    }

    pub(crate) fn add(&mut self, s: TaskStats) -> Result<(), String> {
        self.ok += s.ok;
        self.hist
            .add(&s.hist)
            .map_err(|e| format!("histogram: {e}"))?;
        for (k, e) in s.errors {
            match self.errors.entry(k) {
                Entry::Occupied(mut t) => t.get_mut().merge(&e)?,
                Entry::Vacant(t) => {
                    t.insert(e);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_merge_into_totals() {
        let mut a = TaskStats::new().expect("histogram");
        a.record(Ok(()), 100).expect("recorded");
        a.record(Ok(()), 0).expect("recorded");
        a.record(Err(Failure::new("http 503", "first")), 7)
            .expect("recorded");
        let mut b = TaskStats::new().expect("histogram");
        b.record(Ok(()), u64::MAX).expect("recorded");
        b.record(Err(Failure::new("http 503", "second")), 9)
            .expect("recorded");
        b.record(Err(Failure::new("timeout", "late")), 30)
            .expect("recorded");
        let mut t = Totals::new().expect("histogram");
        t.add(a).expect("merged");
        t.add(b).expect("merged");
        assert_eq!((t.ok, t.error_count()), (3, 3));
        // Clamped into the histogram's range.
        assert_eq!(t.hist.min(), 1);
        assert!(
            t.hist.max() >= MAX_LATENCY_US && t.hist.max() <= MAX_LATENCY_US + MAX_LATENCY_US / 500
        );
        let shed = &t.errors["http 503"];
        assert_eq!(
            (shed.count, shed.first.as_str(), shed.hist.len()),
            (2, "first", 2)
        );
        assert_eq!(t.errors["timeout"].count, 1);
    }
}
