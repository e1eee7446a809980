//! The library's error type: every variant names the file, line, key or marker a user
//! needs to find the problem.

use std::path::PathBuf;

/// A stage's own typed error (`clean::CleanError`, `solve::SolveError`, …) carried as the
/// source of an [`Error`]: its message is the stage's, and `source()` reaches it. Boxed
/// because this layer sits below the stages that define them.
pub type StageError = Box<dyn std::error::Error + Send + Sync>;

/// Errors of every stage. `main` prints them with `{}` and picks the exit code from
/// [`Error::is_usage`].
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The recipe does not parse or does not validate (exit code 2).
    #[error("{}{}: {message}", path.display(), location(*line, *column))]
    Recipe {
        path: PathBuf,
        line: Option<usize>,
        column: Option<usize>,
        message: String,
    },

    /// A command-line request that cannot be carried out as asked (exit code 2).
    #[error("{0}")]
    Usage(String),

    /// A key of the recipe names something invalid (a missing file, an unknown marker...).
    /// `key` is a path such as `characters[0].mesh` (exit code 2).
    #[error("{}: {key}: {message}", path.display())]
    RecipeKey {
        path: PathBuf,
        key: String,
        message: String,
    },

    /// A mocap file could not be read.
    #[error("{}{}: {message}", path.display(), location(*line, *column))]
    Mocap {
        path: PathBuf,
        line: Option<usize>,
        column: Option<usize>,
        message: String,
    },

    /// A target mesh could not be read or used.
    #[error("{}{}: {message}", path.display(), location(*line, None))]
    Mesh {
        path: PathBuf,
        line: Option<usize>,
        message: String,
    },

    /// A marker could not be mapped or is missing from a clip.
    #[error("character `{character}`, marker `{marker}`: {message}")]
    Marker {
        character: String,
        marker: String,
        message: String,
    },

    /// Cleaning a clip failed (gaps that cannot be filled, a degenerate stabilization...):
    /// the clean stage's error, with the clip's file and recipe key.
    #[error("clip `{clip}`: {source} (file {}, recipe key {key})", file.display())]
    Clean {
        clip: String,
        file: PathBuf,
        key: String,
        #[source]
        source: StageError,
    },

    /// The deformation system could not be built or factored, or the solved targets could
    /// not be formed: the stage's error (a `SolveError`, an RBF or basis error...).
    #[error("character `{character}`: {source}")]
    Solve {
        character: String,
        #[source]
        source: StageError,
    },

    /// Several problems, each on its own line (what `check` and a bake list at once).
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Many(Vec<Error>),

    /// `facebake verify` found this many stale outputs (already listed on stdout).
    #[error("{0} stale output(s)")]
    Stale(usize),

    /// An input's content changed between the moment the bake read it and the moment
    /// it would have written its outputs: nothing was written for that character.
    #[error(
        "{}: changed while the bake of `{character}` was reading it; nothing was written for `{character}` (bake again)",
        path.display()
    )]
    InputChanged { path: PathBuf, character: String },

    /// Writing an output failed; the previous file (if any) is untouched.
    #[error("{}: cannot write it: {source}{}; nothing was replaced", path.display(), write_hint(source))]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// True for errors in what the user asked for (bad recipe): exit code 2.
    pub fn is_usage(&self) -> bool {
        match self {
            Error::Many(all) => all.iter().all(Error::is_usage),
            e => matches!(
                e,
                Error::Recipe { .. } | Error::RecipeKey { .. } | Error::Usage(_)
            ),
        }
    }

    /// One error, or all of them.
    pub fn from_many(mut all: Vec<Error>) -> Error {
        if all.len() == 1 {
            all.remove(0)
        } else {
            Error::Many(all)
        }
    }

    /// A stage's error (or message) while solving `character`.
    pub fn solve(character: &str, source: impl Into<StageError>) -> Self {
        Error::Solve {
            character: character.to_string(),
            source: source.into(),
        }
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// What to look at for the write errors people meet in asset builds.
fn write_hint(e: &std::io::Error) -> &'static str {
    use std::io::ErrorKind as K;
    match e.kind() {
        K::StorageFull | K::QuotaExceeded | K::FileTooLarge => {
            " (the disk is full, or a quota or file-size limit was reached)"
        }
        K::PermissionDenied | K::ReadOnlyFilesystem => " (the output folder is not writable)",
        K::NotADirectory => " (a part of the output path is a file, not a folder)",
        _ => "",
    }
}

fn location(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
