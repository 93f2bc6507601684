//! Progress on stderr for long stages; silent when stderr is not a terminal or with `--quiet`,
//! and with `--timings` one plain line per stage with its duration (and its parts), for logs and
//! benchmarks.

use indicatif::{HumanCount, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy)]
pub struct Progress {
    visible: bool,
    /// Print each finished stage as a line, terminal or not.
    timings: bool,
}

impl Progress {
    pub fn new(quiet: bool) -> Self {
        Progress {
            visible: !quiet && std::io::stderr().is_terminal(),
            timings: false,
        }
    }

    /// [`Progress::new`], and with `timings` a line per finished stage whatever stderr is.
    pub fn with_timings(quiet: bool, timings: bool) -> Self {
        Progress {
            timings,
            ..Progress::new(quiet && !timings)
        }
    }

    pub fn hidden() -> Self {
        Progress {
            visible: false,
            timings: false,
        }
    }

    /// Runs `work` under a spinner labelled `label`, then leaves a line with its duration.
    pub fn stage<T>(&self, label: &str, work: impl FnOnce() -> T) -> T {
        self.stage_with_parts(label, |_| work())
    }

    /// [`Progress::stage`] for reading `bytes`: on a terminal a bar of the bytes the work has
    /// read so far (it advances the [`Meter`] it is given) with the rate; the line ends with the
    /// rate.
    pub fn stage_reading<T>(&self, label: &str, bytes: u64, work: impl FnOnce(&Meter) -> T) -> T {
        let start = Instant::now();
        let bar = self.bar(label, bytes);
        let result = work(&Meter::on(&bar, label));
        let seconds = start.elapsed().as_secs_f64();
        let rate = bytes as f64 / seconds.max(1e-9) / 1e6;
        self.finish(bar, format!("{label} ({seconds:.2} s, {rate:.0} MB/s)"));
        result
    }

    /// [`Progress::stage`] whose work times its parts on the [`Parts`] it is given (summed over
    /// the meshes of a model): the line lists them after the total.
    pub fn stage_with_parts<T>(&self, label: &str, work: impl FnOnce(&Parts) -> T) -> T {
        let start = Instant::now();
        let bar = self.spinner(label);
        let parts = Parts {
            meter: Meter::on(&bar, label),
            ..Parts::default()
        };
        let result = work(&parts);
        let seconds = start.elapsed().as_secs_f64();
        self.finish(bar, format!("{label} ({seconds:.2} s{})", parts.summary()));
        result
    }

    fn spinner(&self, label: &str) -> ProgressBar {
        let bar = if self.visible {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.set_message(label.to_owned());
        bar.enable_steady_tick(Duration::from_millis(100));
        bar
    }

    /// A bar of `total` bytes, with the rate and what is left.
    fn bar(&self, label: &str, total: u64) -> ProgressBar {
        let bar = if self.visible {
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:30}] {bytes}/{total_bytes} ({bytes_per_sec}, {eta} left)",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(label.to_owned());
        bar.enable_steady_tick(Duration::from_millis(100));
        bar
    }

    fn finish(&self, bar: ProgressBar, line: String) {
        match (self.visible, self.timings) {
            (true, _) => {
                // The finished line is the label and the figures, without the bar.
                if let Ok(style) = ProgressStyle::with_template("  {msg}") {
                    bar.set_style(style);
                }
                bar.finish_with_message(line)
            }
            (false, true) => eprintln!("{line}"),
            (false, false) => {}
        }
    }
}

/// What a stage's work reports as it goes: how much it has done of the stage's bar and what it
/// is doing now (shown after the stage's label). Shared by the threads of the work; does nothing
/// where the progress is not shown.
#[derive(Debug, Clone, Default)]
pub struct Meter {
    bar: Option<ProgressBar>,
    label: String,
}

impl Meter {
    /// The meter of the stage labelled `label`, shown on `bar`.
    fn on(bar: &ProgressBar, label: &str) -> Self {
        Meter {
            bar: Some(bar.clone()),
            label: label.to_owned(),
        }
    }

    /// A meter that shows nothing.
    pub fn hidden() -> Self {
        Meter::default()
    }

    /// A meter that shows nothing but counts what it is advanced by (see [`Meter::done`]).
    pub fn counting() -> Self {
        Meter {
            bar: Some(ProgressBar::hidden()),
            label: String::new(),
        }
    }

    /// The work done so far (0 for a [`Meter::hidden`]).
    pub fn done(&self) -> u64 {
        self.bar.as_ref().map_or(0, ProgressBar::position)
    }

    /// Adds `amount` (bytes, for a reading stage) to the work done.
    pub fn advance(&self, amount: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(amount);
        }
    }

    /// Says what the work is doing now.
    pub fn note(&self, doing: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{}: {doing}", self.label));
        }
    }
}

/// Items of a known total done so far, shown on a meter with the rate since the count began:
/// "curvature: 412,288 of 1,000,000 vertices (1,204,511 vertices/s)".
pub struct Counter<'a> {
    meter: &'a Meter,
    doing: &'a str,
    unit: &'a str,
    total: usize,
    done: AtomicUsize,
    /// The count the meter's message shows. Threads that finish together could otherwise set
    /// their messages out of order and leave an earlier count showing, even at the end.
    shown: Mutex<usize>,
    start: Instant,
}

impl<'a> Counter<'a> {
    pub fn new(meter: &'a Meter, doing: &'a str, unit: &'a str, total: usize) -> Self {
        Counter {
            meter,
            doing,
            unit,
            total,
            done: AtomicUsize::new(0),
            shown: Mutex::new(0),
            start: Instant::now(),
        }
    }

    /// Counts `amount` more items done (from any thread), advancing the meter by as many.
    pub fn add(&self, amount: usize) {
        let done = self.done.fetch_add(amount, Ordering::Relaxed) + amount;
        self.meter.advance(amount as u64);
        if self.meter.bar.is_none() {
            return;
        }
        let mut shown = self.shown.lock().unwrap_or_else(|e| e.into_inner());
        if done <= *shown {
            return;
        }
        *shown = done;
        let rate = done as f64 / self.start.elapsed().as_secs_f64().max(1e-6);
        let unit = self.unit;
        self.meter.note(&format!(
            "{}: {} of {} {unit} ({} {unit}/s)",
            self.doing,
            HumanCount(done as u64),
            HumanCount(self.total as u64),
            HumanCount(rate as u64)
        ));
    }
}

/// The durations of a stage's named parts, added up as they finish (from any thread).
#[derive(Default)]
pub struct Parts {
    spent: Mutex<Vec<(&'static str, Duration)>>,
    meter: Meter,
}

impl Parts {
    /// What the part running now reports (see [`Meter::note`]).
    pub fn meter(&self) -> &Meter {
        &self.meter
    }

    /// Runs `work`, adding its duration to part `name` (which the stage's spinner shows).
    pub fn time<T>(&self, name: &'static str, work: impl FnOnce() -> T) -> T {
        self.meter.note(name);
        let start = Instant::now();
        let result = work();
        let elapsed = start.elapsed();
        let mut spent = self.spent.lock().unwrap_or_else(|e| e.into_inner());
        match spent.iter_mut().find(|(n, _)| *n == name) {
            Some((_, total)) => *total += elapsed,
            None => spent.push((name, elapsed)),
        }
        result
    }

    /// ": name 1.23 s, other 0.45 s", or nothing when no part was timed.
    fn summary(&self) -> String {
        let spent = self.spent.lock().unwrap_or_else(|e| e.into_inner());
        if spent.is_empty() {
            return String::new();
        }
        let parts: Vec<String> = spent
            .iter()
            .map(|(name, d)| format!("{name} {:.2} s", d.as_secs_f64()))
            .collect();
        format!(": {}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_counter_counts_from_every_thread_and_says_the_rate() {
        use rayon::prelude::*;
        let meter = Meter::counting();
        let counter = Counter::new(&meter, "curvature", "vertices", 40_000);
        (0..10).into_par_iter().for_each(|_| counter.add(4_000));
        assert_eq!(meter.done(), 40_000);
        let message = meter.bar.as_ref().unwrap().message();
        assert!(
            message.starts_with(": curvature: 40,000 of 40,000 vertices (")
                && message.ends_with(" vertices/s)"),
            "{message}"
        );
    }

    #[test]
    fn parts_add_up_by_name_in_the_order_first_seen() {
        let parts = Parts::default();
        for _ in 0..2 {
            parts.time("curvature", || std::thread::sleep(Duration::from_millis(2)));
            parts.time("field", || ());
        }
        let summary = parts.summary();
        assert!(summary.starts_with(": curvature 0.0"), "{summary}");
        assert!(summary.contains(", field 0.00 s"), "{summary}");
        assert_eq!(Parts::default().summary(), "");
    }
}
