//! `pkmc emit-c`: a model file printed as C99 (`NAME.h`, `NAME.c`) by the C back end
//! ([`pkm_codegen::emit::c`]), from the same plan the Rust module is printed from.

use std::path::{Path, PathBuf};

use pkm_codegen::emit::c::{self, CFiles, Options, Scalar};

use crate::model::{Source, SourceError};

/// Why `pkmc emit-c` wrote nothing; each prints as one line (the diagnostics of a broken model
/// as `pkmc check` prints them), behind `error: `.
#[derive(Debug, thiserror::Error)]
pub enum EmitCError {
    /// `--scalar` is neither `double` nor `float`.
    #[error("error: --scalar must be `double` or `float`, not `{0}`")]
    Scalar(String),
    /// The model does not compile (its rendered diagnostics).
    #[error("error: {0}")]
    Model(#[source] SourceError),
    /// `--prefix` is not a C identifier prefix.
    #[error("error: --prefix `{0}` is not a C identifier prefix")]
    Prefix(String),
    /// The output folder cannot be created.
    #[error("error: cannot create `{}`: {source}", path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file cannot be written (or moved into place).
    #[error("error: cannot write `{}`: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The scalar type from its `--scalar` spelling.
///
/// # Errors
/// [`EmitCError::Scalar`] for anything but `double` and `float`.
pub fn parse_scalar(s: &str) -> Result<Scalar, EmitCError> {
    match s {
        "double" => Ok(Scalar::Double),
        "float" => Ok(Scalar::Float),
        other => Err(EmitCError::Scalar(other.to_owned())),
    }
}

/// The default prefix: the model's name when it is a valid C prefix, else the file stem.
pub fn default_prefix(model_name: &str, src: &Source) -> String {
    if c::valid_prefix(model_name) {
        model_name.to_owned()
    } else {
        src.module.to_string()
    }
}

/// The prefix and the two files of `src`, or the diagnostics `pkmc check` prints (with its `error: `).
///
/// # Errors
/// [`EmitCError::Model`] with the rendered diagnostics of a broken model, or
/// [`EmitCError::Prefix`].
pub fn emit(
    src: &Source,
    scalar: Scalar,
    prefix: Option<&str>,
) -> Result<(String, CFiles), EmitCError> {
    src.tokens().map_err(EmitCError::Model)?;
    let (model, kin) = src.compile().map_err(EmitCError::Model)?;
    let prefix = prefix.map_or_else(|| default_prefix(&model.name, src), str::to_owned);
    if !c::valid_prefix(&prefix) {
        return Err(EmitCError::Prefix(prefix));
    }
    let plan = pkm_codegen::pipeline::plan(&model, &kin);
    let source_name = Path::new(&src.display)
        .file_name()
        .map_or_else(|| src.display.clone(), |f| f.to_string_lossy().into_owned());
    let options = Options {
        prefix,
        scalar,
        source_name,
    };
    let files = c::emit(&model, &kin, &plan, &options);
    Ok((options.prefix, files))
}

/// Writes `NAME.h` and `NAME.c` into `dir` (created if missing): both through temporary
/// files, renamed only once both are written, so a failure leaves neither.
///
/// # Errors
/// [`EmitCError::CreateDir`] or [`EmitCError::Write`], naming the path.
pub fn write(dir: &Path, prefix: &str, files: &CFiles) -> Result<[PathBuf; 2], EmitCError> {
    std::fs::create_dir_all(dir).map_err(|source| EmitCError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    let targets = [
        (dir.join(format!("{prefix}.h")), &files.header),
        (dir.join(format!("{prefix}.c")), &files.source),
    ];
    let mut written = Vec::new();
    for (path, text) in &targets {
        let tmp = path.with_extension(format!(
            "{}.tmp",
            path.extension()
                .map_or(String::new(), |e| e.to_string_lossy().into_owned())
        ));
        if let Err(source) = std::fs::write(&tmp, text) {
            let _ = std::fs::remove_file(&tmp);
            for t in &written {
                let _ = std::fs::remove_file(t);
            }
            return Err(EmitCError::Write {
                path: path.clone(),
                source,
            });
        }
        written.push(tmp);
    }
    for ((path, _), tmp) in targets.iter().zip(&written) {
        std::fs::rename(tmp, path).map_err(|source| EmitCError::Write {
            path: path.clone(),
            source,
        })?;
    }
    Ok([targets[0].0.clone(), targets[1].0.clone()])
}
