//! `rayshoot`: the command line of the library.
//!
//! - `rayshoot trace SCENE`: run the SPD testing procedure once and print
//!   the single-run report (the minimum testing output and Havran's ray
//!   invariants).
//! - `rayshoot spd NAME SIZE`: write a generated SPD scene as NFF.
//! - `rayshoot mesh KIND --out FILE`: write a generated benchmark mesh as
//!   PLY or OBJ.
//! - `rayshoot accels`: list the ray shooting algorithms.
//! - `rayshoot bench`: every RSA against Debian's Embree 3 on the same rays,
//!   in interleaved rounds; prints medians, spreads and ratios.
//! - `rayshoot profile -- COMMAND`: multiple run profiling of a program
//!   that uses librsa.
//! - `rayshoot table`: the paper's Table 1 by multiple run profiling of
//!   the SPD testing procedure.
//! - `rayshoot compare FILES`: section 7 of the paper over saved outputs
//!   of `table` and `profile`.
//!
//! A file a subcommand; `profiling` holds what `profile` and `table`
//! share. Errors print `rayshoot: <message>` on stderr and exit with 2 for
//! bad usage, 1 for a failure.

mod accels;
mod bench;
mod compare;
mod mesh;
mod profile;
mod profiling;
mod progress;
mod spd;
mod table;
mod trace;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "rayshoot",
    version,
    about = "Ray shooting algorithms measured with Havran & Purgathofer's comparison methodology",
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the SPD testing procedure once on a scene and print the single-run report
    Trace(trace::TraceArgs),
    /// Write a generated SPD scene as NFF
    Spd(spd::SpdArgs),
    /// Write a generated benchmark mesh (sphere, soup, heightfield, hair, stadium, copies) as PLY or OBJ
    Mesh(mesh::MeshArgs),
    /// List the known ray shooting algorithms
    Accels,
    /// Benchmark every RSA against Debian's Embree 3 on the same rays (ratios, not a timed test)
    Bench(bench::BenchArgs),
    /// Multiple run profiling of any program that uses librsa: the thirteen parameters, the costs, the checks
    Profile(profile::ProfileArgs),
    /// The paper's Table 1 by multiple run profiling of the SPD testing procedure, per RSA
    Table(table::TableArgs),
    /// Section 7 of the paper over saved outputs of `table --json` and `profile --json`: the measures per scene, their ratios to a baseline RSA, statistics over the scenes
    Compare(compare::CompareArgs),
    /// The worker process of `table`: the timed runs of one round, asked on standard input
    #[command(hide = true)]
    TableWorker,
}

/// A failure, with the exit code it gives.
struct Fail {
    code: u8,
    message: String,
}

impl Fail {
    fn usage(message: impl Into<String>) -> Fail {
        Fail {
            code: 2,
            message: message.into(),
        }
    }
    fn failure(message: impl Into<String>) -> Fail {
        Fail {
            code: 1,
            message: message.into(),
        }
    }
}

impl From<rsa::Error> for Fail {
    fn from(e: rsa::Error) -> Fail {
        Fail::failure(e.message)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let code = if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    2
                } else {
                    0
                };
                let _ = e.print();
                return ExitCode::from(code);
            }
            let text = e.render().to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text);
            eprint!("rayshoot: {text}");
            if !text.ends_with('\n') {
                eprintln!();
            }
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Trace(a) => trace::run(a),
        Command::Spd(a) => spd::run(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Accels => accels::run(),
        Command::Bench(a) => bench::run(a),
        Command::Profile(a) => profile::run(a),
        Command::Table(a) => table::run(a),
        Command::Compare(a) => compare::run(a),
        Command::TableWorker => table::worker(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("rayshoot: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// Fails early, before a long run, when `path` cannot be created because
/// its folder does not exist, or would not be replaced because it is not
/// a regular file (a device, a FIFO, a directory).
fn check_writable(path: &Path) -> Result<(), Fail> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => Err(Fail::failure(format!(
            "cannot write '{}': there is no folder '{}'",
            path.display(),
            dir.display()
        ))),
        _ => match rsa::files::write_target(path) {
            Ok(_) => Ok(()),
            Err(e) => Err(Fail::failure(format!(
                "cannot write '{}': {e}",
                path.display()
            ))),
        },
    }
}

/// Writes `text` to `path`, or to standard output when there is none.
fn write_out(path: Option<&Path>, text: &str) -> Result<(), Fail> {
    match path {
        Some(p) => Ok(rsa::report::write_whole(p, text.as_bytes())?),
        None => print_whole(text, "the output"),
    }
}

/// Writes `text` to standard output and flushes it; `what` names the text
/// in the error, for a closed pipe or a full disk.
fn print_whole(text: &str, what: &str) -> Result<(), Fail> {
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|_| stdout.flush())
        .map_err(|e| Fail::failure(format!("cannot write {what}: {e}")))
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::Cli;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    /// The options `profile` and `table` share keep each one's place,
    /// words and defaults in its help.
    #[test]
    fn the_estimator_options_keep_each_help() {
        let mut cli = Cli::command();
        let mut help = |sub: &str| {
            cli.find_subcommand_mut(sub)
                .expect("a subcommand")
                .render_help()
                .to_string()
        };
        let at = |text: &str, what: &str| text.find(what).expect(what);
        let profile = help("profile");
        assert!(at(&profile, "--check-k") < at(&profile, "--accel"));
        assert!(at(&profile, "--accel") < at(&profile, "--r-corr"));
        assert!(profile.contains("(paper section 6.2.2)"));
        assert!(profile.contains("at most this share of it (0: none) [default: 0]"));
        let table = help("table");
        assert!(at(&table, "--accel") < at(&table, "--runs"));
        assert!(table.contains("Corrected measuring: r_corr_rep"));
        assert!(table.contains("at most this share of it (0: none) [default: 0.025]"));
        assert!(table.contains("such runs per RSA [default: 4]"));
    }
}
