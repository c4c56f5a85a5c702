//! The `meshlam` subcommands, one module each. Every `run` returns a [`CliError`] instead of
//! panicking; `main` prints it to stderr and exits non-zero.

pub mod avatar;
pub mod bench;
pub mod closest;
pub mod convert_model;
pub mod correct;
pub mod demo;
pub mod inspect;
pub mod operator;
pub mod pose;
pub mod rasterize;
pub mod remesh;
pub mod repair;
pub mod rerig;
mod shared;
#[cfg(test)]
mod test_support;
pub mod texture;
pub mod transfer;

/// Prints one line to standard output, as `println!` would, but returns a [`CliError`] instead
/// of panicking when the output cannot be written ([`CliError::ClosedOutput`] for a closed pipe).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_line(format_args!($($arg)*))
    };
}
pub(crate) use out;

/// What [`out!`] runs.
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
pub enum CliError {
    /// Standard output was closed by the reader (a pipe into `head`): the command stops
    /// quietly.
    #[error("standard output was closed")]
    ClosedOutput,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The arguments or the input are not usable; the message says why.
    #[error("{0}")]
    Invalid(String),
    /// Any other error, with its message.
    #[error(transparent)]
    Other(#[from] Box<dyn std::error::Error + Send + Sync>),
}

impl CliError {
    /// Wraps any error.
    pub fn other<E: std::error::Error + Send + Sync + 'static>(e: E) -> Self {
        CliError::Other(Box::new(e))
    }
}
