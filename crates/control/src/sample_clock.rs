//! The sample instants of a digital controller, `t_k = t_0 + k·Ts`, counted with an integer
//! so that they never drift, and which of them a communication step `[t, t + h)` takes
//! (docs/sample-clock.md).

/// The most samples one step may take: bounds the work of one call.
pub const MAX_SAMPLES_PER_STEP: u64 = 10_000_000;

/// The largest sample counter: every counter below it is exact as an `f64` (`2^53`).
const MAX_COUNTER: u64 = 1 << 53;

/// A sample instant this close to a communication point, relative to the shorter of the step
/// and the sample period, is at that point. A host that accumulates `t += h` drifts from
/// `j·h` by up to 0.16 % of `h` over 10⁷ steps (measured at h = 0.1, 1, 2.5 and 10 ms); 1 %
/// keeps such a host's samples on its communication points, and moves a sample by at most
/// 1 % of the sample period.
pub const SNAP: f64 = 1e-2;

/// Counts the samples of period `period` from the first step's start `t_0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleClock {
    period: f64,
    /// The longest step within [`MAX_SAMPLES_PER_STEP`]: `MAX_SAMPLES_PER_STEP·period`.
    longest_step: f64,
    /// `t_0`, known from the first step on.
    start: Option<f64>,
    /// The counter `k` of the next sample to take.
    next: u64,
    /// The next sample lies at the current communication point (within the tolerance of the
    /// step that ended there): the next step takes it first. True before the first step.
    due: bool,
}

/// The samples one communication step takes ([`SampleClock::plan`]), and the clock after it.
/// The default commits a clock that has not started (for callers that carry one value
/// whether or not they have a clock).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClockStep {
    start: f64,
    next: u64,
    due: bool,
    /// How many samples the step takes.
    pub taken: u64,
}

/// A step that would take more than [`MAX_SAMPLES_PER_STEP`] samples (or run the counter
/// past the range where it is exact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooManySamples {
    pub h: f64,
    pub period: f64,
    /// The clock's next sample lies more than that many samples before the step's start:
    /// a clock restored from an FMU state that belongs to another time.
    pub behind: bool,
}

impl std::fmt::Display for TooManySamples {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.behind {
            return write!(
                f,
                "the sample clock's next sample lies more than {:e} samples of {:e} s before the step's start (was the FMU state set from another run?)",
                MAX_SAMPLES_PER_STEP as f64, self.period
            );
        }
        write!(
            f,
            "a communication step of {:e} s spans {:e} samples of {:e} s, more than the {:e} one call may take (use shorter steps or a longer sample_period)",
            self.h,
            self.h / self.period,
            self.period,
            MAX_SAMPLES_PER_STEP as f64
        )
    }
}

impl std::error::Error for TooManySamples {}

impl TooManySamples {
    /// Cold, so that a step the clock accepts falls through past the refusals.
    #[cold]
    #[inline(never)]
    fn new(h: f64, period: f64, behind: bool) -> TooManySamples {
        TooManySamples { h, period, behind }
    }
}

impl SampleClock {
    /// A clock of period `period` (> 0, finite) before its first step.
    pub fn new(period: f64) -> SampleClock {
        debug_assert!(period > 0.0 && period.is_finite(), "period {period}");
        SampleClock {
            period,
            longest_step: MAX_SAMPLES_PER_STEP as f64 * period,
            start: None,
            next: 0,
            due: true,
        }
    }

    #[inline]
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Is the next sample at the current communication point? Then the outputs there are
    /// that sample's, computed from the inputs as set now; otherwise they are held.
    #[inline]
    pub fn due(&self) -> bool {
        self.due
    }

    /// The counter of the next sample.
    pub fn next(&self) -> u64 {
        self.next
    }

    /// `t_k` (the start is `t_0` once the first step began, else `t`). `k < 2^53`, so it
    /// converts as a signed integer: one instruction, where `u64` needs a fix-up.
    #[inline]
    fn instant(start: f64, period: f64, k: u64) -> f64 {
        start + (k as i64) as f64 * period
    }

    /// The step `[t, t + h)` with the FMU's time tolerance `time_tolerance`: returns how many
    /// samples it takes (each with the inputs held at their values at `t`) and moves the
    /// counter past them. With `τ` the larger of `time_tolerance` and [`SNAP`] times the
    /// shorter of `h` and the period: a sample due at `t` is taken first; then every sample
    /// before `t + h − τ`; a sample within `τ` of `t + h` is left for the next step, and
    /// recorded as due there. Refuses (changing nothing) a step of more than
    /// [`MAX_SAMPLES_PER_STEP`] samples.
    #[inline]
    pub fn step(&mut self, t: f64, h: f64, time_tolerance: f64) -> Result<u64, TooManySamples> {
        let plan = self.plan(t, h, time_tolerance)?;
        self.commit(plan);
        Ok(plan.taken)
    }

    /// [`SampleClock::step`] without moving the clock: what the step would take, to be
    /// [`SampleClock::commit`]ted once the samples are accepted (a refused step then leaves
    /// the clock as it was, with nothing to save and put back).
    #[inline]
    pub fn plan(&self, t: f64, h: f64, time_tolerance: f64) -> Result<ClockStep, TooManySamples> {
        // Every sample of the step lies before t + h, so at most h/Ts + 2 of them.
        if h.is_nan() || h > self.longest_step {
            return Err(TooManySamples::new(h, self.period, false));
        }
        // Comparisons, not the NaN-aware `min`/`max` (h and the period are finite here).
        let shorter = if h < self.period { h } else { self.period };
        let snap = SNAP * shorter;
        let tolerance = if time_tolerance > snap {
            time_tolerance
        } else {
            snap
        };
        let start = self.start.unwrap_or(t);
        let end = t + h;
        let mut k = self.next + self.due as u64;
        let mut at = Self::instant(start, self.period, k);
        // A restored clock may lag the step arbitrarily far: bound the catch-up as well, so
        // that the loop below takes at most twice the samples of the longest step.
        if at < t - self.longest_step {
            return Err(TooManySamples::new(h, self.period, true));
        }
        while at < end - tolerance {
            k += 1;
            at = Self::instant(start, self.period, k);
        }
        // No check of k against 2^53 here: at most 10⁷ samples per call, 2^53 samples are
        // 285 years at 1 µs (a restored counter is checked in `from_state`).
        Ok(ClockStep {
            start,
            next: k,
            due: at <= end + tolerance,
            taken: k - self.next,
        })
    }

    /// Moves the clock past the samples of `step`, planned by [`SampleClock::plan`] on this
    /// clock as it is now.
    #[inline]
    pub fn commit(&mut self, step: ClockStep) {
        self.start = Some(step.start);
        self.next = step.next;
        self.due = step.due;
    }

    /// The clock as numbers, for FMU state snapshots: `[t_0 or NaN, next, due]`.
    pub fn state(&self) -> [f64; 3] {
        [
            self.start.unwrap_or(f64::NAN),
            self.next as f64,
            if self.due { 1.0 } else { 0.0 },
        ]
    }

    /// A clock of `period` from numbers written by [`SampleClock::state`], checked as strictly
    /// as a running clock: the counter a whole number in range, the start finite once a
    /// sample was counted, the flag 0 or 1.
    pub fn from_state(period: f64, state: [f64; 3]) -> Result<SampleClock, String> {
        let [start, next, due] = state;
        if !(next >= 0.0 && next < MAX_COUNTER as f64 && next.fract() == 0.0) {
            return Err(format!(
                "sample counter {next:e} is not a whole number in [0, 2^53)"
            ));
        }
        let start = if start.is_nan() {
            if next != 0.0 {
                return Err("a sample counter without a start time".into());
            }
            None
        } else if start.is_finite() {
            Some(start)
        } else {
            return Err(format!("sample clock start {start} is not finite"));
        };
        let due = match due {
            0.0 => false,
            1.0 => true,
            other => return Err(format!("sample clock flag {other} is neither 0 nor 1")),
        };
        if start.is_none() && !due {
            return Err("a sample clock before its first step has its first sample due".into());
        }
        Ok(SampleClock {
            start,
            next: next as u64,
            due,
            ..SampleClock::new(period)
        })
    }
}

impl SampleClock {
    /// Checks a restored clock against the times of the instance it is restored into: a clock
    /// that has not started belongs to an instance that has not stepped (`time ==
    /// start_time`); a started one began at the start time (within `tolerance`, the time
    /// tolerance of the steps), and its counter is the one the steps up to `time` leave: the
    /// next sample no more than a period after `time`, the last one taken before it, and the
    /// flag as a step ending at `time` sets it. A due sample lies at `time`, within the
    /// larger of `tolerance` and [`SNAP`] periods (the most a step's own tolerance can be:
    /// `tolerance` is at least the time tolerance of any step ending at `time`); a sample not
    /// due lies after `time`.
    pub fn check_times(&self, start_time: f64, time: f64, tolerance: f64) -> Result<(), String> {
        let Some(start) = self.start else {
            return if time == start_time {
                Ok(())
            } else {
                Err(format!(
                    "sample clock not started at time {time:e}, after the start time {start_time:e}"
                ))
            };
        };
        if time == start_time || (start - start_time).abs() > tolerance {
            return Err(format!(
                "sample clock started at {start:e}, but the instance started at {start_time:e} (time {time:e})"
            ));
        }
        let next = Self::instant(start, self.period, self.next);
        let last = Self::instant(start, self.period, self.next.saturating_sub(1));
        let snapped = tolerance.max(SNAP * self.period);
        let flag_fits = if self.due {
            (next - time).abs() <= snapped
        } else {
            next > time
        };
        let counted = self.next >= 1
            && next <= time + self.period + tolerance
            && last < time + tolerance
            && flag_fits;
        if !counted {
            return Err(format!(
                "sample counter {} (next sample at {next:e}, due: {}) does not belong to time {time:e}",
                self.next, self.due
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The time tolerance of the FMU layer (`fmi2::time::tolerance`), restated so that this
    /// module's tests stay within `control`.
    fn tolerance(t: f64, h: f64) -> f64 {
        let ulp =
            f64::from_bits((t.abs() + h.abs()).to_bits() & 0x7ff0_0000_0000_0000) * f64::EPSILON;
        1e-6 * h + 4.0 * ulp
    }

    /// The membership tolerance `step` uses.
    fn snapped(t: f64, h: f64, ts: f64) -> f64 {
        tolerance(t, h).max(SNAP * h.min(ts))
    }

    /// Runs `steps` communication steps of a host that passes `t_j` and `h_j` (from `grid`)
    /// and checks that every sample is taken exactly once, inside the step it belongs to.
    /// After each step the clock passes `check_times` at the step's end, and the same clock
    /// with its flag flipped does not wherever the times tell the flag: a due sample at or
    /// before the end, a sample not due more than [`SNAP`] periods after it (a forgery
    /// closer than that moves a sample by less than the snap).
    fn run(ts: f64, steps: u64, grid: impl Fn(u64) -> (f64, f64)) -> u64 {
        let mut clock = SampleClock::new(ts);
        let mut total = 0;
        let start = grid(0).0;
        for j in 0..steps {
            let (t, h) = grid(j);
            let before = clock.next();
            let was_due = clock.due();
            let n = clock.step(t, h, tolerance(t, h)).unwrap();
            assert_eq!(clock.next(), before + n);
            let end = t + h;
            let restore_tolerance = tolerance(start, end - start);
            if let Err(e) = clock.check_times(start, end, restore_tolerance) {
                panic!("step {j}: the clock after it fails its own check: {e}");
            }
            let flipped = SampleClock {
                due: !clock.due,
                ..clock
            };
            let next_at = SampleClock::instant(start, ts, clock.next);
            let told = if clock.due {
                next_at <= end
            } else {
                next_at - end > restore_tolerance.max(SNAP * ts)
            };
            if told {
                assert!(
                    flipped.check_times(start, end, restore_tolerance).is_err(),
                    "step {j}: the flag flipped to {} at {end:e} (next sample at {next_at:e}) passes",
                    flipped.due
                );
            }
            let tol = snapped(t, h, ts);
            // Each sample taken lies in [t - tol, t + h - tol), or is the one due at t.
            for k in before..before + n {
                let tk = k as f64 * ts;
                let first_due = was_due && k == before;
                assert!(
                    first_due || (tk >= t - tol && tk < t + h - tol),
                    "step {j}: sample {k} at {tk:e} outside [{t:e}, {:e})",
                    t + h
                );
            }
            total += n;
        }
        total
    }

    /// `plan` leaves the clock as it is; committing its plan is `step`, for the first step,
    /// a step that leaves a sample due at its end, one that takes none, and one of several.
    #[test]
    fn a_planned_step_committed_is_the_step() {
        let ts = 1e-3;
        let (mut stepped, mut planned) = (SampleClock::new(ts), SampleClock::new(ts));
        let mut t = 0.0;
        for h in [1e-3, 2.5e-4, 2.5e-4, 5e-4, 5e-3, 1e-3] {
            let before = planned;
            let plan = planned.plan(t, h, tolerance(t, h)).unwrap();
            assert_eq!(planned, before, "plan moved the clock at t = {t}");
            planned.commit(plan);
            let n = stepped.step(t, h, tolerance(t, h)).unwrap();
            assert_eq!(plan.taken, n, "t = {t}");
            assert_eq!(planned, stepped, "t = {t}");
            t += h;
        }
        let before = planned;
        assert!(planned.plan(t, 1e9, tolerance(t, 1e9)).is_err());
        assert_eq!(planned, before);
    }

    /// 10⁷ samples at h = Ts from hosts that compute t = j·h and that accumulate t += h: one
    /// sample per step, none lost, none twice (the accumulating host is 1.6 µs off `j·h` at
    /// the end).
    #[test]
    fn no_drift_over_ten_million_samples() {
        let ts = 1e-3;
        let n = 10_000_000;
        assert_eq!(run(ts, n, |j| (j as f64 * ts, ts)), n);
        // Accumulating host: t += h; its step is the same h every time.
        let mut clock = SampleClock::new(ts);
        let mut t = 0.0f64;
        for j in 0..n {
            let tol = tolerance(t, ts);
            assert_eq!(clock.step(t, ts, tol).unwrap(), 1, "step {j} at t = {t}");
            t += ts;
        }
        assert_eq!(clock.next(), n);
        // Jittered host: t_j = j·h, h_j = t_{j+1} − t_j as floating point gives it.
        let jittered = |j: u64| {
            let (a, b) = (j as f64 * ts, (j + 1) as f64 * ts);
            (a, b - a)
        };
        assert_eq!(run(ts, n, jittered), n);
    }

    /// Divisors, multiples and non-multiples of Ts: the count of samples is the count of
    /// instants in [0, T), each taken once.
    #[test]
    fn steps_finer_coarser_and_non_multiples() {
        let ts = 1e-3;
        for (h, steps, expected) in [
            (1e-4, 100_000, 10_000),
            (2.5e-4, 40_000, 10_000),
            (2.5e-3, 4_000, 10_000),
            (1e-2, 1_000, 10_000),
            (0.1, 100, 10_000),
            (3e-4, 10_000, 3_000),
        ] {
            let total = run(ts, steps, |j| {
                let (a, b) = (j as f64 * h, (j + 1) as f64 * h);
                (a, b - a)
            });
            assert_eq!(total, expected, "h = {h}");
        }
        // 2.5 ms against 1 ms: 3, 2, 3, 2, … samples.
        let mut clock = SampleClock::new(ts);
        let counts: Vec<u64> = (0..6)
            .map(|j| {
                let t = j as f64 * 2.5e-3;
                clock.step(t, 2.5e-3, tolerance(t, 2.5e-3)).unwrap()
            })
            .collect();
        assert_eq!(counts, [3, 2, 3, 2, 3, 2]);
    }

    /// Variable steps, with sample instants on and off the communication points.
    #[test]
    fn variable_steps_take_each_sample_once() {
        let ts = 1e-3;
        let mut clock = SampleClock::new(ts);
        let mut t = 0.0;
        let mut total = 0;
        let mut j = 0u64;
        let mut last_tolerance = 0.0;
        while t < 10.0 {
            // 0.1 ms to 3.7 ms in a repeating pattern.
            let h = [1e-4, 3.7e-3, 1e-3, 4e-4, 2e-3, 6e-4][(j % 6) as usize];
            last_tolerance = snapped(t, h, ts);
            total += clock.step(t, h, tolerance(t, h)).unwrap();
            t += h;
            j += 1;
        }
        // Exactly the instants before the last end (less its tolerance) were taken.
        let expected = (0u64..)
            .take_while(|&k| (k as f64 * ts) < t - last_tolerance)
            .count() as u64;
        assert_eq!(total, expected);
        assert_eq!(clock.next(), total);
    }

    #[test]
    fn due_flag_marks_sample_instants() {
        let ts = 1e-3;
        let mut clock = SampleClock::new(ts);
        assert!(clock.due(), "the first sample is due at the start");
        let h = 2.5e-4;
        let mut due = Vec::new();
        for j in 0..8 {
            let t = j as f64 * h;
            clock.step(t, h, tolerance(t, h)).unwrap();
            due.push(clock.due());
        }
        // Due at 1 ms and 2 ms (ends of steps 3 and 7).
        assert_eq!(due, [false, false, false, true, false, false, false, true]);
        // A step shorter than the gap to the next sample takes none.
        let t = 2e-3;
        assert_eq!(clock.step(t, h, tolerance(t, h)).unwrap(), 1);
        let t = t + h;
        assert_eq!(clock.step(t, 1e-5, tolerance(t, 1e-5)).unwrap(), 0);
    }

    #[test]
    fn a_start_other_than_zero_and_huge_steps() {
        let ts = 0.01;
        let mut clock = SampleClock::new(ts);
        let t0 = 1e6;
        assert_eq!(clock.step(t0, 0.05, tolerance(t0, 0.05)).unwrap(), 5);
        assert!(clock.due());
        let e = clock.step(t0 + 0.05, 1e9, 1e3).unwrap_err();
        assert!(e.to_string().contains("1e11 samples"), "{e}");
        assert_eq!(clock.next(), 5, "a refused step changes nothing");
        assert!(clock.step(t0 + 0.05, f64::NAN, 0.0).is_err());
    }

    #[test]
    fn a_clock_far_behind_the_step_is_refused_at_once() {
        // A finite start 10¹² samples before the step: a restored state may carry it.
        let mut clock = SampleClock::from_state(1e-3, [-1e9, 0.0, 1.0]).unwrap();
        let before = clock;
        let err = clock.step(0.0, 1e-3, 1e-9).unwrap_err();
        assert!(err.behind, "{err}");
        assert!(err.to_string().contains("before the step's start"), "{err}");
        assert_eq!(clock, before, "a refused step changes nothing");
        // Just within the bound it catches up (and terminates).
        let lag = MAX_SAMPLES_PER_STEP as f64 * 1e-3 * 0.5;
        let mut clock = SampleClock::from_state(1e-3, [-lag, 0.0, 1.0]).unwrap();
        let taken = clock.step(0.0, 1e-3, 1e-9).unwrap();
        assert!(taken as f64 >= lag / 1e-3, "{taken}");
    }

    #[test]
    fn state_round_trips_and_is_checked() {
        let mut clock = SampleClock::new(1e-3);
        assert_eq!(SampleClock::from_state(1e-3, clock.state()).unwrap(), clock);
        clock.step(0.0, 2.5e-3, tolerance(0.0, 2.5e-3)).unwrap();
        assert_eq!(SampleClock::from_state(1e-3, clock.state()).unwrap(), clock);
        for bad in [
            [0.0, -1.0, 1.0],
            [0.0, 0.5, 1.0],
            [0.0, 1e300, 1.0],
            [f64::NAN, 3.0, 1.0],
            [f64::INFINITY, 3.0, 1.0],
            [0.0, 3.0, 0.5],
            [f64::NAN, 0.0, 0.0],
        ] {
            assert!(SampleClock::from_state(1e-3, bad).is_err(), "{bad:?}");
        }
    }
}
