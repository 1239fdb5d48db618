//! Per-tick timing statistics over a bounded ring buffer, without allocating after
//! construction.

/// Median and maximum of the last (at most `capacity`) tick durations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingStats {
    /// Number of ticks in the window.
    pub count: usize,
    /// Seconds.
    pub median: f64,
    pub max: f64,
    pub last: f64,
}

/// Ring buffer of tick durations in seconds.
#[derive(Debug, Clone)]
pub struct TickTimer {
    samples: Vec<f64>,
    scratch: Vec<f64>,
    next: usize,
    count: usize,
    last: f64,
}

impl TickTimer {
    /// A window of `capacity` ticks (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            samples: vec![0.0; capacity],
            scratch: vec![0.0; capacity],
            next: 0,
            count: 0,
            last: 0.0,
        }
    }

    pub fn record(&mut self, seconds: f64) {
        self.samples[self.next] = seconds;
        self.next = (self.next + 1) % self.samples.len();
        self.count = (self.count + 1).min(self.samples.len());
        self.last = seconds;
    }

    /// Median (the upper one for an even count) and maximum of the window.
    pub fn stats(&mut self) -> TimingStats {
        let n = self.count;
        if n == 0 {
            return TimingStats::default();
        }
        let s = &mut self.scratch[..n];
        s.copy_from_slice(&self.samples[..n]);
        let (_, median, _) = s.select_nth_unstable_by(n / 2, f64::total_cmp);
        let median = *median;
        let max = self.samples[..n].iter().copied().fold(f64::MIN, f64::max);
        TimingStats {
            count: n,
            median,
            max,
            last: self.last,
        }
    }
}
