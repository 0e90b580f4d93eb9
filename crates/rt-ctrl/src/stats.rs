//! Loop statistics without allocation on the tick: fixed-bin histograms of durations
//! (0.25 us bins up to 10 ms, one overflow bin; the exact maximum is kept separately), from
//! which p50/p99/p99.9 are read. Percentiles are upper bin edges (conservative by at most
//! 0.25 us).

use crate::logger::LoopStatsSample;

/// Bin width [ns].
pub const BIN_NS: u64 = 250;
/// Number of regular bins (covers 0..10 ms).
pub const N_BINS: usize = 40_000;

/// A histogram of durations in nanoseconds.
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Vec<u32>,
    overflow: u64,
    count: u64,
    max_ns: u64,
    sum_ns: u128,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

/// Percentiles of a [`Histogram`] in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    /// Samples.
    pub count: u64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Maximum (exact).
    pub max_us: f64,
    /// Mean (exact).
    pub mean_us: f64,
}

impl Histogram {
    /// Allocates the bins (once).
    pub fn new() -> Self {
        Self {
            bins: vec![0; N_BINS],
            overflow: 0,
            count: 0,
            max_ns: 0,
            sum_ns: 0,
        }
    }

    /// Adds one duration. Allocation-free.
    pub fn record(&mut self, ns: u64) {
        let b = (ns / BIN_NS) as usize;
        if b < N_BINS {
            self.bins[b] += 1;
        } else {
            self.overflow += 1;
        }
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += ns as u128;
    }

    /// Clears all counts (keeps the allocation).
    pub fn reset(&mut self) {
        self.bins.fill(0);
        self.overflow = 0;
        self.count = 0;
        self.max_ns = 0;
        self.sum_ns = 0;
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The `p`-quantile (0..1) in nanoseconds (upper bin edge; the maximum beyond 10 ms).
    pub fn quantile_ns(&self, p: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut acc = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            acc += n as u64;
            if acc >= rank {
                return ((i as u64 + 1) * BIN_NS).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// p50 / p99 / p99.9 / max / mean.
    pub fn summary(&self) -> Summary {
        Summary {
            count: self.count,
            p50_us: self.quantile_ns(0.5) as f64 / 1e3,
            p99_us: self.quantile_ns(0.99) as f64 / 1e3,
            p999_us: self.quantile_ns(0.999) as f64 / 1e3,
            max_us: self.max_ns as f64 / 1e3,
            mean_us: if self.count > 0 {
                self.sum_ns as f64 / self.count as f64 / 1e3
            } else {
                0.0
            },
        }
    }
}

impl Summary {
    /// `{"count":..,"p50_us":..,...}`
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "count": self.count,
            "p50_us": self.p50_us,
            "p99_us": self.p99_us,
            "p999_us": self.p999_us,
            "max_us": self.max_us,
            "mean_us": self.mean_us,
        })
    }
}

/// The loop's timing and tracking figures: run totals and the window of one `/pbd/loop_stats`
/// record, the absolute deadlines of the paced loop and its missed ones. Allocates only in
/// [`LoopMeter::new`].
#[derive(Debug, Clone)]
pub struct LoopMeter {
    period_ns: u64,
    deadline: u64,
    compute: Histogram,
    compute_win: Histogram,
    jitter: Histogram,
    jitter_win: Histogram,
    overruns: u64,
    overruns_win: u64,
    overrun_run: u64,
    overrun_run_max: u64,
    err_sq: f64,
    err_n: u64,
    err_max: f64,
}

impl LoopMeter {
    /// A meter for ticks of `period_ns`; the first deadline is one period from now.
    pub fn new(period_ns: u64) -> Self {
        LoopMeter {
            period_ns,
            deadline: crate::pacing::now_ns() + period_ns,
            compute: Histogram::new(),
            compute_win: Histogram::new(),
            jitter: Histogram::new(),
            jitter_win: Histogram::new(),
            overruns: 0,
            overruns_win: 0,
            overrun_run: 0,
            overrun_run_max: 0,
            err_sq: 0.0,
            err_n: 0,
            err_max: 0.0,
        }
    }

    /// Paced: sleeps until the deadline and records the wake-up latency.
    pub fn sleep_to_deadline(&mut self) {
        crate::pacing::sleep_until(self.deadline);
        let lat = crate::pacing::now_ns().saturating_sub(self.deadline);
        self.jitter.record(lat);
        self.jitter_win.record(lat);
    }

    /// Deadlines start again one period from now (while waiting for a silent plant).
    pub fn restart_deadlines(&mut self) {
        self.deadline = crate::pacing::now_ns() + self.period_ns;
    }

    /// After the first state: deadlines start from now and the start-up wait is no jitter.
    pub fn first_state(&mut self) {
        self.restart_deadlines();
        self.jitter.reset();
        self.jitter_win.reset();
    }

    /// Paced, after a tick: the next deadline. A tick that ended after it skips the missed
    /// periods and counts them (`k` periods late misses `k`), and the run of consecutive misses.
    pub fn next_deadline(&mut self) {
        let now = crate::pacing::now_ns();
        self.deadline += self.period_ns;
        if now > self.deadline {
            while self.deadline < now {
                self.deadline += self.period_ns;
                self.overruns += 1;
                self.overruns_win += 1;
                self.overrun_run += 1;
            }
            self.overrun_run_max = self.overrun_run_max.max(self.overrun_run);
        } else {
            self.overrun_run = 0;
        }
    }

    /// One tick's compute time [ns].
    pub fn compute(&mut self, ns: u64) {
        self.compute.record(ns);
        self.compute_win.record(ns);
    }

    /// One tick's TCP tracking error [m].
    pub fn tracking(&mut self, e: f64) {
        self.err_sq += e * e;
        self.err_n += 1;
        self.err_max = self.err_max.max(e);
    }

    /// The window's record (and a new window).
    pub fn window(&mut self, seq: u64, sim_time: f64, ticks: u64) -> LoopStatsSample {
        let c = self.compute_win.summary();
        let j = self.jitter_win.summary();
        let sample = LoopStatsSample {
            seq,
            sim_time,
            ticks,
            overruns: self.overruns_win,
            compute_p50_us: c.p50_us,
            compute_p99_us: c.p99_us,
            compute_p999_us: c.p999_us,
            compute_max_us: c.max_us,
            jitter_p50_us: j.p50_us,
            jitter_p99_us: j.p99_us,
            jitter_p999_us: j.p999_us,
            jitter_max_us: j.max_us,
        };
        self.compute_win.reset();
        self.jitter_win.reset();
        self.overruns_win = 0;
        sample
    }

    /// Compute time of the whole run.
    pub fn compute_summary(&self) -> Summary {
        self.compute.summary()
    }
    /// Wake-up latency of the whole run (paced).
    pub fn jitter_summary(&self) -> Summary {
        self.jitter.summary()
    }
    /// Deadlines missed.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }
    /// The longest run of consecutive missed deadlines.
    pub fn overrun_run_max(&self) -> u64 {
        self.overrun_run_max
    }
    /// RMS and maximum of the recorded tracking errors [m] (0 without any).
    pub fn tracking_rms_max(&self) -> (f64, f64) {
        let rms = if self.err_n > 0 {
            (self.err_sq / self.err_n as f64).sqrt()
        } else {
            0.0
        };
        (rms, self.err_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_distribution() {
        let mut h = Histogram::new();
        for i in 1..=1000u64 {
            h.record(i * 1000); // 1..1000 us
        }
        let s = h.summary();
        assert!((s.p50_us - 500.0).abs() <= 0.25, "{s:?}");
        assert!((s.p99_us - 990.0).abs() <= 0.25, "{s:?}");
        assert!((s.p999_us - 999.0).abs() <= 0.25, "{s:?}");
        assert_eq!(s.max_us, 1000.0);
        h.record(50_000_000);
        assert_eq!(h.summary().max_us, 50_000.0);
        h.reset();
        assert_eq!(h.summary().count, 0);
    }
}
