//! A progress line on standard error, redrawn in place, for the commands that take long.

/// A progress line on standard error, redrawn in place (`\r`). Disabled, it draws nothing; the
/// commands enable it only when standard error is a terminal.
pub(crate) struct ProgressLine {
    enabled: bool,
    drawn: bool,
    start: std::time::Instant,
}

impl ProgressLine {
    pub(crate) fn new(enabled: bool) -> Self {
        ProgressLine {
            enabled,
            drawn: false,
            start: std::time::Instant::now(),
        }
    }

    /// Seconds since the line was made.
    pub(crate) fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Replaces the line by `text`.
    pub(crate) fn show(&mut self, text: &str) {
        if self.enabled {
            // Carriage return, then erase to the end of the line.
            eprint!("\r{text}\x1b[K");
            self.drawn = true;
        }
    }

    /// Ends the line (a newline if anything was drawn).
    pub(crate) fn finish(&mut self) {
        if self.drawn {
            eprintln!();
            self.drawn = false;
        }
    }
}

/// A text bar of 20 cells for `done` of `total` steps: `[#####               ]`.
pub(crate) fn bar(done: usize, total: usize) -> String {
    const CELLS: usize = 20;
    let full = (done.min(total) * CELLS)
        .checked_div(total)
        .unwrap_or(CELLS);
    format!("[{}{}]", "#".repeat(full), " ".repeat(CELLS - full))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_fills_in_proportion_and_never_overflows() {
        assert_eq!(bar(0, 10), format!("[{}]", " ".repeat(20)));
        assert_eq!(
            bar(5, 10),
            format!("[{}{}]", "#".repeat(10), " ".repeat(10))
        );
        assert_eq!(bar(10, 10), format!("[{}]", "#".repeat(20)));
        assert_eq!(bar(1, 3), format!("[{}{}]", "#".repeat(6), " ".repeat(14)));
        // More steps than announced, or none announced: a full bar.
        assert_eq!(bar(12, 10), bar(10, 10));
        assert_eq!(bar(0, 0), bar(10, 10));
    }

    #[test]
    fn a_disabled_line_draws_nothing() {
        let mut line = ProgressLine::new(false);
        line.show("x");
        assert!(!line.drawn);
        line.finish();
        assert!(!line.drawn);
    }
}
