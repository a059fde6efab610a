//! Progress on stderr: indicatif's bars on a terminal, or plain lines (`--progress plain`),
//! one when a phase starts and then at most one a second, for logs, CI and scripts that wait
//! for a phase; or nothing.

use std::io::Write;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle, TermLike};

/// How progress is shown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum ProgressMode {
    /// Bars and spinners when stderr is a terminal, nothing otherwise.
    #[default]
    Auto,
    /// Plain lines on stderr, at most one a second, terminal or not.
    Plain,
    /// Nothing.
    None,
}

static MODE: OnceLock<ProgressMode> = OnceLock::new();

/// Sets the mode for the rest of the run (the first call wins).
pub fn set_mode(mode: ProgressMode) {
    let _ = MODE.set(mode);
}

fn mode() -> ProgressMode {
    MODE.get().copied().unwrap_or_default()
}

/// A terminal stand-in that turns a redraw into one line on stderr (indicatif writes a
/// redraw as `\r`, the text and padding, then flushes): the first redraw, a redraw whose
/// first word differs from the last line's (a new phase), and otherwise at most one a
/// second, never the same line twice running.
#[derive(Debug, Default)]
struct Lines {
    pending: Mutex<String>,
    last: Mutex<Option<(Instant, String, String)>>,
}

impl TermLike for Lines {
    fn width(&self) -> u16 {
        200
    }

    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }

    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }

    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }

    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }

    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)?;
        self.flush()
    }

    fn write_str(&self, s: &str) -> std::io::Result<()> {
        let mut pending = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        pending.push_str(s.trim_start_matches('\r'));
        Ok(())
    }

    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }

    fn flush(&self) -> std::io::Result<()> {
        let mut pending = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        let line = pending.trim_end();
        let phase = line.split(' ').next().unwrap_or("").to_string();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let due = match &*last {
            None => true,
            Some((at, p, l)) => {
                l != line && (*p != phase || at.elapsed() >= Duration::from_secs(1))
            }
        };
        if !line.is_empty() && due {
            let mut err = std::io::stderr().lock();
            writeln!(err, "{line}")?;
            err.flush()?;
            *last = Some((Instant::now(), phase, line.to_string()));
        }
        pending.clear();
        Ok(())
    }
}

fn target() -> ProgressDrawTarget {
    match mode() {
        ProgressMode::Auto => ProgressDrawTarget::stderr(),
        ProgressMode::Plain => ProgressDrawTarget::term_like(Box::<Lines>::default()),
        ProgressMode::None => ProgressDrawTarget::hidden(),
    }
}

/// A spinner with a prefix (`solving paper with qmdp`) and a message the caller updates.
pub fn spinner(prefix: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, target());
    let template = match mode() {
        ProgressMode::Plain => "{prefix} {msg}",
        _ => "{spinner} {prefix} {msg}",
    };
    bar.set_style(ProgressStyle::with_template(template).expect("a valid template"));
    bar.set_prefix(prefix.to_string());
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

/// A bar of `n` episodes.
pub fn episodes_bar(n: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(n), target());
    let template = match mode() {
        ProgressMode::Plain => "{prefix} {pos}/{len} episodes {elapsed}",
        _ => "{prefix} [{bar:30}] {pos}/{len} episodes {elapsed}",
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(what.to_string());
    bar.tick();
    bar
}
