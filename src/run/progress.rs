//! Progress of long work: a campaign's jobs (done / failed / total and an ETA) and, within each running
//! job or a `simulate`, the run's simulated time against its end time, steps, rate and ETA. On a
//! terminal these are indicatif bars; without one (Slurm logs, CI) plain lines, at most every few
//! seconds (HETEROSPH_PROGRESS_S sets how many; 5 by default). Per-job lines go to stderr either way.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Plain progress lines are at least this far apart: HETEROSPH_PROGRESS_S seconds, 5 by default.
fn plain_interval() -> Duration {
    std::env::var("HETEROSPH_PROGRESS_S")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(Duration::from_secs(5), Duration::from_secs_f64)
}

pub struct Progress {
    /// The bars on a terminal: the jobs' count, and one per running job.
    bars: Option<(MultiProgress, ProgressBar)>,
    total: usize,
    started: Instant,
    state: Mutex<(usize, usize, Instant)>, // (done, failed, last plain line)
}

impl Progress {
    pub fn new(total: usize) -> Progress {
        let bars = std::io::stderr().is_terminal().then(|| {
            let multi = MultiProgress::new();
            let bar = multi.add(ProgressBar::new(total as u64));
            bar.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} jobs ({msg}) {elapsed} elapsed, ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            (multi, bar)
        });
        let now = Instant::now();
        Progress { bars, total, started: now, state: Mutex::new((0, 0, now)) }
    }

    /// The progress of one running job, `label` naming it: a bar below the count on a terminal.
    pub fn run(&self, label: String) -> RunProgress {
        RunProgress::new(label, self.bars.as_ref().map(|(multi, _)| multi.add(ProgressBar::new(RUN_TICKS))))
    }

    /// Logs a finished job's line and advances the count.
    pub fn finished(&self, line: &str, failed: bool) {
        let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
        state.0 += 1;
        state.1 += usize::from(failed);
        let (done, failures) = (state.0, state.1);
        match self.bars.as_ref().map(|(_, bar)| bar) {
            Some(bar) => {
                super::log::line_to_file(line);
                bar.println(line);
                bar.set_message(format!("{failures} failed"));
                bar.set_position(done as u64);
            }
            None => {
                super::log::line(line);
                let now = Instant::now();
                if now.duration_since(state.2) >= plain_interval() || done == self.total {
                    state.2 = now;
                    let elapsed = self.started.elapsed().as_secs_f64();
                    let eta = elapsed / done as f64 * (self.total - done) as f64;
                    super::log::line(&format!(
                        "progress: {done}/{} jobs, {failures} failed, {elapsed:.0} s elapsed, ETA {eta:.0} s",
                        self.total
                    ));
                }
            }
        }
    }

    pub fn finish(&self) {
        if let Some((_, bar)) = &self.bars {
            bar.finish();
        }
    }
}

/// A run's bar counts its simulated time in these parts of the end time.
const RUN_TICKS: u64 = 1000;

/// One run's progress: simulated time against the end time, steps, steps per second and an ETA.
pub struct RunProgress {
    label: String,
    bar: Option<ProgressBar>,
    started: Instant,
    interval: Duration,
    /// When the last plain line was written.
    last_line: Mutex<Instant>,
}

impl RunProgress {
    /// A bar of its own on a terminal (`simulate`), plain lines otherwise.
    pub fn standalone(label: String) -> RunProgress {
        RunProgress::new(label, std::io::stderr().is_terminal().then(|| ProgressBar::new(RUN_TICKS)))
    }

    fn new(label: String, bar: Option<ProgressBar>) -> RunProgress {
        if let Some(bar) = &bar {
            bar.set_style(
                ProgressStyle::with_template("{prefix} {bar:30} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_prefix(label.clone());
        }
        let now = Instant::now();
        RunProgress { label, bar, started: now, interval: plain_interval(), last_line: Mutex::new(now) }
    }

    /// After a step: the run is at simulated time `time_s` of `end_s` after `steps` steps.
    pub fn observe(&self, time_s: f64, end_s: f64, steps: u64) {
        let now = Instant::now();
        let mut last = self.last_line.lock().unwrap_or_else(|p| p.into_inner());
        // A bar's text need not be built every step; a plain line waits its interval.
        let wait = if self.bar.is_some() { Duration::from_millis(200) } else { self.interval };
        if now.duration_since(*last) < wait {
            return;
        }
        *last = now;
        let line = self.line(time_s, end_s, steps, now.duration_since(self.started).as_secs_f64());
        match &self.bar {
            Some(bar) => {
                bar.set_position((RUN_TICKS as f64 * (time_s / end_s).clamp(0.0, 1.0)) as u64);
                bar.set_message(line);
            }
            None => {
                let _ = writeln!(std::io::stderr().lock(), "{}: {line}", self.label);
            }
        }
    }

    /// "t = 12.3 of 50.0 us (24.6 %), 1234 steps, 215 steps/s, ETA 38 s".
    fn line(&self, time_s: f64, end_s: f64, steps: u64, elapsed_s: f64) -> String {
        let fraction = time_s / end_s;
        let eta = if fraction > 0.0 { format!("{:.0} s", elapsed_s * (1.0 - fraction) / fraction) } else { "-".into() };
        format!(
            "t = {:.1} of {:.1} us ({:.1} %), {steps} steps, {:.0} steps/s, ETA {eta}",
            1e6 * time_s,
            1e6 * end_s,
            100.0 * fraction,
            steps as f64 / elapsed_s.max(1e-9)
        )
    }
}

impl Drop for RunProgress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
