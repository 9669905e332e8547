//! The progress bar of `rayshoot profile` and `rayshoot table`.

use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use rsa::profile::table::TableProgress;
use rsa::profile::Progress;
use rsa::report::row::Row;

/// A progress bar naming the run under way (on standard error; when that
/// is not a terminal, one line per finished profile instead).
pub struct Bar {
    pb: ProgressBar,
    started: Instant,
    tty: bool,
}

impl Bar {
    pub fn new(total: u64) -> Bar {
        let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
        let pb = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} runs, eta {eta}  {msg}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        Bar {
            pb,
            started: Instant::now(),
            tty,
        }
    }

    pub fn finish(&self) {
        self.pb.finish_and_clear();
    }

    fn line(&self, text: &str) {
        if self.tty {
            self.pb.println(text);
        } else {
            eprintln!("{text}");
        }
    }
}

impl Progress for Bar {
    fn begin(&mut self, what: &str) {
        self.pb.set_message(what.to_string());
    }
    fn end(&mut self) {
        self.pb.inc(1);
    }
    fn more(&mut self, n: u64) {
        self.pb.inc_length(n);
    }
    fn fewer(&mut self, n: u64) {
        let len = self.pb.length().unwrap_or(0);
        self.pb.set_length(len.saturating_sub(n));
    }
}

impl TableProgress for Bar {
    fn run_begins(&mut self, what: &str) {
        self.pb.set_message(what.to_string());
    }
    fn run_ends(&mut self) {
        self.pb.inc(1);
    }
    fn more_runs(&mut self, n: u64) {
        self.pb.inc_length(n);
    }
    fn note(&mut self, what: &str) {
        self.pb.set_message(what.to_string());
    }
    fn row_done(&mut self, r: &Row) {
        self.line(&format!(
            "[{:>6.1} s] {} {}: Theta_IT+Theta_TS {:.2}, predict_error {:.1} %, T_R {:.3} s",
            self.started.elapsed().as_secs_f64(),
            r.scene,
            r.accel_name(),
            r.theta_rsa(),
            r.predict_error * 100.0,
            r.params.t_r
        ));
    }
}
