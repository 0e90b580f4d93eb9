//! Loop statistics without allocation on the tick: fixed-bin histograms of durations
//! (0.25 us bins up to 10 ms, one overflow bin; the exact maximum is kept separately), from
//! which p50/p99/p99.9 are read. Percentiles are upper bin edges (conservative by at most
//! 0.25 us).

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
