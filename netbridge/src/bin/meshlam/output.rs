//! What every subcommand prints through: `out!` for standard output, [`CliError`] for what goes
//! to standard error, and the report line of `correct` and `remesh`.

use netbridge::pipeline;
use serde_json::Value;
use std::path::Path;

/// Prints one line to standard output, as `println!` would, but returns a [`CliError`] instead
/// of panicking when the output cannot be written ([`CliError::ClosedOutput`] for a closed pipe).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::write_line(format_args!($($arg)*))
    };
}

/// What `out!` runs.
pub(crate) fn write_line(args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|_| o.write_all(b"\n"))
        .and_then(|_| o.flush())
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::BrokenPipe {
                CliError::ClosedOutput
            } else {
                CliError::Io {
                    path: "standard output".into(),
                    source,
                }
            }
        })
}

/// An error of a subcommand, printed to stderr by `main`.
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// Standard output was closed by the reader (a pipe into `head`): the command stops
    /// quietly.
    #[error("standard output was closed")]
    ClosedOutput,
    /// Standard output could not be written.
    #[error("{path}: {source}")]
    Io {
        /// What was written.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The arguments are not usable; the message says why.
    #[error("{0}")]
    Invalid(String),
    /// The operation failed.
    #[error(transparent)]
    Pipeline(#[from] pipeline::Error),
    /// A report could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Prints `value` as one JSON line.
pub(crate) fn print_json<T: serde::Serialize>(value: &T) -> Result<(), CliError> {
    out!("{}", serde_json::to_string(value)?)
}

/// Prints the report `v` of a run that wrote `output` from `input`: one JSON line with `json`,
/// else `INPUT -> OUTPUT: SUMMARY (SECONDS s)`, the seconds taken from the report, plus what the
/// import repair did when it dropped or re-wound faces.
pub(crate) fn print_report(
    json: bool,
    v: &Value,
    input: &Path,
    output: &Path,
    summary: &str,
) -> Result<(), CliError> {
    if json {
        print_json(v)?;
    } else {
        let count = |key: &str| v[key].as_u64().unwrap_or(0);
        let (dropped, rewound) = (count("import_dropped_faces"), count("import_rewound_faces"));
        let import = if dropped + rewound > 0 {
            format!("; the import repair dropped {dropped} faces and re-wound {rewound}")
        } else {
            String::new()
        };
        out!(
            "{} -> {}: {summary}{import} ({:.3} s)",
            input.display(),
            output.display(),
            v["seconds"].as_f64().unwrap_or(f64::NAN),
        )?;
    }
    Ok(())
}
