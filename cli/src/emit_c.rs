//! `pkmc emit-c`: a model file printed as C99 (`NAME.h`, `NAME.c`) by the C back end
//! ([`pkm_codegen::emit::c`]), from the same plan the Rust module is printed from.

use std::path::{Path, PathBuf};

use pkm_codegen::emit::c::{self, CFiles, Options, Scalar};

use crate::model::Source;

/// The scalar type from its `--scalar` spelling.
///
/// # Errors
/// A one-line message for anything but `double` and `float`.
pub fn parse_scalar(s: &str) -> Result<Scalar, String> {
    match s {
        "double" => Ok(Scalar::Double),
        "float" => Ok(Scalar::Float),
        other => Err(format!(
            "--scalar must be `double` or `float`, not `{other}`"
        )),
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
/// The rendered diagnostics of a broken model, or a bad prefix.
pub fn emit(
    src: &Source,
    scalar: Scalar,
    prefix: Option<&str>,
) -> Result<(String, CFiles), String> {
    src.tokens().map_err(|d| format!("error: {d}"))?;
    let (model, kin) = src.compile().map_err(|d| format!("error: {d}"))?;
    let prefix = prefix.map_or_else(|| default_prefix(&model.name, src), str::to_owned);
    if !c::valid_prefix(&prefix) {
        return Err(format!(
            "error: --prefix `{prefix}` is not a C identifier prefix"
        ));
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
/// One line naming the path that could not be written.
pub fn write(dir: &Path, prefix: &str, files: &CFiles) -> Result<[PathBuf; 2], String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("error: cannot create `{}`: {e}", dir.display()))?;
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
        if let Err(e) = std::fs::write(&tmp, text) {
            let _ = std::fs::remove_file(&tmp);
            for t in &written {
                let _ = std::fs::remove_file(t);
            }
            return Err(format!("error: cannot write `{}`: {e}", path.display()));
        }
        written.push(tmp);
    }
    for ((path, _), tmp) in targets.iter().zip(&written) {
        std::fs::rename(tmp, path)
            .map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))?;
    }
    Ok([targets[0].0.clone(), targets[1].0.clone()])
}
