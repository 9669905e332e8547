//! `rayshoot compare`: section 7 of the paper over saved outputs of
//! `table --json` and `profile --json`.

use std::path::PathBuf;

use clap::Args;

use crate::{check_writable, write_out, Fail};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// Outputs of `rayshoot table --json` or `rayshoot profile --json`
    #[arg(required = true, num_args = 1.., value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The RSA the ratios are to (default: the first RSA of the first input)
    #[arg(long, value_name = "RSA")]
    baseline: Option<String>,
    /// Output format
    #[arg(long, value_enum, default_value_t = CompareFormat::Md)]
    format: CompareFormat,
    /// Write the comparison to this file (default: standard output)
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CompareFormat {
    Md,
    Csv,
    Latex,
    Json,
    /// One self-contained page: the Markdown's content with a chart per measure
    Html,
}

pub(crate) fn run(a: CompareArgs) -> Result<(), Fail> {
    use rsa::compare::{self, format, load};
    if let Some(p) = &a.output {
        check_writable(p)?;
    }
    let inputs = a
        .files
        .iter()
        .map(|f| load::load(f))
        .collect::<Result<Vec<_>, _>>()?;
    let c = compare::compare(&inputs, a.baseline.as_deref()).map_err(|e| Fail::usage(e.message))?;
    for d in &c.disagreements {
        eprintln!(
            "rayshoot: DISAGREEMENT: {} on {}: {} differs between inputs {} and {} ({:?} and {:?}); Sigma and Delta must not depend on the machine",
            d.rsa, d.scene, d.key, d.inputs[0] + 1, d.inputs[1] + 1, d.values[0], d.values[1]
        );
    }
    for (scene, series) in &c.missing {
        eprintln!("rayshoot: missing: {series} on {scene}");
    }
    let text = match a.format {
        CompareFormat::Md => format::markdown(&inputs, &c),
        CompareFormat::Csv => format::csv(&c)?,
        CompareFormat::Latex => format::latex(&c),
        CompareFormat::Json => format::json(&inputs, &c),
        CompareFormat::Html => rsa::compare::html::html(&inputs, &c)?,
    };
    write_out(a.output.as_deref(), &text)
}
