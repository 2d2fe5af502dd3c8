//! Campaign progress: on a terminal, an indicatif bar with done / failed / total and an ETA; without
//! one (Slurm logs, CI), a plain line at most every few seconds. Per-job lines go to stderr either way.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Plain progress lines are at least this far apart.
const PLAIN_INTERVAL: Duration = Duration::from_secs(5);

pub struct Progress {
    bar: Option<ProgressBar>,
    total: usize,
    started: Instant,
    state: Mutex<(usize, usize, Instant)>, // (done, failed, last plain line)
}

impl Progress {
    pub fn new(total: usize) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} jobs ({msg}) {elapsed} elapsed, ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        let now = Instant::now();
        Progress { bar, total, started: now, state: Mutex::new((0, 0, now)) }
    }

    /// Logs a finished job's line and advances the count.
    pub fn finished(&self, line: &str, failed: bool) {
        let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
        state.0 += 1;
        state.1 += usize::from(failed);
        let (done, failures) = (state.0, state.1);
        match &self.bar {
            Some(bar) => {
                super::log::line_to_file(line);
                bar.println(line);
                bar.set_message(format!("{failures} failed"));
                bar.set_position(done as u64);
            }
            None => {
                super::log::line(line);
                let now = Instant::now();
                if now.duration_since(state.2) >= PLAIN_INTERVAL || done == self.total {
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
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
