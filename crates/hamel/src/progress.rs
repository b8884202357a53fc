//! Progress reporting for long analyses (sweeps, charts).
//!
//! Library code that must not depend on indicatif (hamel-num) takes a plain callback,
//! [`ProgressFn`]: `Fn(done, total)` called with the number of finished work items and the
//! total, from any thread. [`ProgressBar::callback`] turns a bar into such a callback, and
//! [`Counter`] turns per-item ticks from rayon threads into `(done, total)` calls.
//!
//! The bar draws to stderr only when stderr is a terminal, not in CI (`CI` set to anything
//! but `false`/`0`) and not when quiet; otherwise it is silent and costs almost nothing.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Progress callback for library code: called as `f(done, total)` with the number of
/// completed work items and the total; may be called from several threads at once.
pub type ProgressFn<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// A callback that ignores progress, for callers that do not want any.
pub fn no_progress(_done: usize, _total: usize) {}

/// A cloneable progress bar on stderr; clones share one bar, so it can be moved into rayon
/// closures and advanced with [`inc`](Self::inc) from any thread.
#[derive(Debug, Clone)]
pub struct ProgressBar {
    bar: indicatif::ProgressBar,
}

/// Whether a progress bar should be drawn: stderr is a terminal, not CI, not quiet.
pub fn progress_visible(quiet: bool) -> bool {
    let in_ci = std::env::var("CI")
        .map(|v| !v.is_empty() && v != "false" && v != "0")
        .unwrap_or(false);
    !quiet && !in_ci && std::io::stderr().is_terminal()
}

impl ProgressBar {
    /// A bar for `total` work items labelled `message` (e.g. `"Floquet chart"`); hidden
    /// when `quiet`, in CI, or when stderr is not a terminal.
    pub fn new(total: usize, message: impl Into<String>, quiet: bool) -> Self {
        let visible = progress_visible(quiet);
        Self::with_visibility(total, message, visible)
    }

    /// A bar that never draws (for tests and `--quiet`), still counting.
    pub fn hidden(total: usize) -> Self {
        Self::with_visibility(total, "", false)
    }

    fn with_visibility(total: usize, message: impl Into<String>, visible: bool) -> Self {
        let target = if visible {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        };
        let bar = indicatif::ProgressBar::with_draw_target(Some(total as u64), target);
        let style = indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} ({elapsed_precise}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(message.into());
        if visible {
            bar.enable_steady_tick(Duration::from_millis(250));
        }
        Self { bar }
    }

    /// Advance by `n` work items (thread-safe).
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
    }

    /// Set the number of completed items and the total.
    pub fn set(&self, done: usize, total: usize) {
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
    }

    /// Change the message shown before the bar.
    pub fn set_message(&self, message: impl Into<String>) {
        self.bar.set_message(message.into());
    }

    /// Completed items so far.
    pub fn position(&self) -> u64 {
        self.bar.position()
    }

    /// The total number of items.
    pub fn length(&self) -> u64 {
        self.bar.length().unwrap_or(0)
    }

    /// Whether this bar draws anything.
    pub fn is_visible(&self) -> bool {
        !self.bar.is_hidden()
    }

    /// A `Fn(done, total)` callback that sets this bar's position, to pass to library code
    /// as a [`ProgressFn`]. Positions never go backwards, so out-of-order calls from
    /// several threads are harmless.
    pub fn callback(&self) -> impl Fn(usize, usize) + Send + Sync + Clone + 'static {
        let bar = self.bar.clone();
        move |done: usize, total: usize| {
            if bar.length() != Some(total as u64) {
                bar.set_length(total as u64);
            }
            if (done as u64) > bar.position() {
                bar.set_position(done as u64);
            }
        }
    }

    /// Finish the bar, leaving its final state on screen (if it was drawn).
    pub fn finish(&self) {
        self.bar.finish();
    }

    /// Remove the bar from the screen.
    pub fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

/// Turns "one more item done" ticks from any thread into `(done, total)` progress calls.
pub struct Counter<'a> {
    done: AtomicUsize,
    total: usize,
    report: ProgressFn<'a>,
}

impl<'a> Counter<'a> {
    /// A counter over `total` items reporting to `report`.
    pub fn new(total: usize, report: ProgressFn<'a>) -> Self {
        Self {
            done: AtomicUsize::new(0),
            total,
            report,
        }
    }

    /// Record one finished item and report the new count; returns it.
    pub fn tick(&self) -> usize {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.report)(done, self.total);
        done
    }

    /// Items finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn quiet_bar_is_hidden_and_counts_from_many_threads() {
        let bar = ProgressBar::new(400, "sweep", true);
        assert!(!bar.is_visible());
        std::thread::scope(|s| {
            for _ in 0..4 {
                let b = bar.clone();
                s.spawn(move || {
                    for _ in 0..100 {
                        b.inc(1);
                    }
                });
            }
        });
        assert_eq!(bar.position(), 400);
        assert_eq!(bar.length(), 400);
        bar.finish();
    }

    #[test]
    fn callback_and_counter_drive_the_bar() {
        let bar = ProgressBar::hidden(0);
        let cb = bar.callback();
        let counter = Counter::new(50, &cb);
        std::thread::scope(|s| {
            for _ in 0..5 {
                s.spawn(|| {
                    for _ in 0..10 {
                        counter.tick();
                    }
                });
            }
        });
        assert_eq!(counter.done(), 50);
        assert_eq!(bar.length(), 50);
        assert_eq!(bar.position(), 50);
        // Never goes backwards.
        cb(10, 50);
        assert_eq!(bar.position(), 50);

        let seen = Mutex::new(Vec::new());
        let record = |d: usize, t: usize| seen.lock().unwrap().push((d, t));
        let c = Counter::new(3, &record);
        c.tick();
        c.tick();
        c.tick();
        assert_eq!(*seen.lock().unwrap(), vec![(1, 3), (2, 3), (3, 3)]);
    }
}
