//! A progress bar on standard error, drawn only when it is a terminal.

use std::io::{IsTerminal, Write};

/// Draws `label [#####     ]  42 %` on one line of a terminal's standard error;
/// silent when standard error is not a terminal (pipes, files, CI logs).
pub struct Progress {
    label: String,
    shown: Option<usize>,
    enabled: bool,
}

const WIDTH: usize = 30;

impl Progress {
    /// A bar for the task `label`.
    pub fn new(label: &str) -> Self {
        Self {
            label: label.to_string(),
            shown: None,
            enabled: std::io::stderr().is_terminal(),
        }
    }

    /// Updates the bar to `fraction` (0 to 1); redraws only when the percentage moves.
    pub fn update(&mut self, fraction: f64) {
        let percent = (fraction.clamp(0.0, 1.0) * 100.0) as usize;
        if !self.enabled || self.shown == Some(percent) {
            return;
        }
        self.shown = Some(percent);
        let filled = percent * WIDTH / 100;
        let mut err = std::io::stderr().lock();
        // Drawing is best effort: a closed terminal must not stop the computation.
        let _ = write!(
            err,
            "\r{} [{}{}] {percent:3} %",
            self.label,
            "#".repeat(filled),
            " ".repeat(WIDTH - filled)
        );
        let _ = err.flush();
    }

    /// Clears the bar's line.
    pub fn finish(&mut self) {
        if self.enabled && self.shown.is_some() {
            let width = self.label.len() + WIDTH + 10;
            let _ = write!(std::io::stderr().lock(), "\r{}\r", " ".repeat(width));
        }
    }
}
