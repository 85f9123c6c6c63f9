//! The C99 back end: the same plan (same programs, same CSE and schedule) printed as a header
//! `NAME.h` and a source `NAME.c` instead of Rust tokens. The math of every function is the
//! graph the Rust module is printed from; what the Rust runtime adds around it (the checked
//! solves, `J`, `H`, the TEJ, Newton's FKM) is one static C runtime (`runtime.c`, the same
//! text for every robot) placed in the source after the robot's sizes and scalar type, and
//! `runtime_root.c` after it in the files of models with a chain solved numerically.
//!
//! - [`expr`]: the operations and scheduled programs as C statements;
//! - [`solve`]: the closed-form joint solves (a [`crate::passes::closed_form::Backend`] printing C)
//!   and the numeric ones (the runtime's root search driven by the residual printed inline);
//! - [`header`]: the public declarations (types, tables, prototypes with their docs);
//! - [`functions`]: the function bodies, with [`body`] (what they are assembled from),
//!   [`dynamics`] (the mass matrix and the inverse dynamics) and [`closed_fkm`] (the FKM of
//!   the translational platforms);
//! - [`tables`]: the definitions of the name, range and sensor tables and of the parameters.
//!
//! The output is C99 and C++ (`extern "C"`), uses only `<math.h>`, `<stdint.h>`,
//! `<stddef.h>`, `<stdbool.h>`, allocates nothing, has no mutable global state and no
//! variable-length array, and depends only on the model (the same bytes for the same model).

pub mod body;
pub mod closed_fkm;
pub mod dynamics;
pub mod expr;
pub mod functions;
pub mod header;
pub mod implicit;
pub mod solve;
pub mod tables;

use crate::passes::differentiate::Kinematics;
use crate::passes::ikm::ChainSolution;
use crate::passes::plan::Plan;
use pkm_dsl::ir::Model;
use pkm_dsl::op::Op;

/// The runtime, placed in every source after the robot's definitions.
pub const RUNTIME: &str = include_str!("runtime.c");

/// The root search of the chains without a closed form, appended to [`RUNTIME`] only in the
/// files of models that have one (the others' C is unchanged by it).
pub const RUNTIME_ROOT: &str = include_str!("runtime_root.c");

/// The block solve of the implicit unknowns, appended only in the files of models with them.
pub const RUNTIME_IMPLICIT: &str = include_str!("runtime_implicit.c");

/// The C scalar type of the emitted functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// `double` (the Rust `f64` instantiation).
    Double,
    /// `float` (the Rust `f32` instantiation).
    Float,
}

impl Scalar {
    /// The C type name.
    pub fn c_type(self) -> &'static str {
        match self {
            Scalar::Double => "double",
            Scalar::Float => "float",
        }
    }
}

/// What `pkmc emit-c` was asked for.
#[derive(Clone, Debug)]
pub struct Options {
    /// The prefix of every public name (`NAME_ikm`, `NAME.h`); a C identifier.
    pub prefix: String,
    /// The scalar type.
    pub scalar: Scalar,
    /// The model file's name, quoted in the files' first comment.
    pub source_name: String,
}

/// The two emitted files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CFiles {
    /// `NAME.h`.
    pub header: String,
    /// `NAME.c`.
    pub source: String,
}

/// Whether `name` can prefix C identifiers (a C identifier, not a reserved `_X` or `__`).
pub fn valid_prefix(name: &str) -> bool {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    first_ok
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !name.starts_with("__")
        && !(name.starts_with('_') && name.chars().nth(1).is_some_and(|c| c.is_ascii_uppercase()))
}

/// What every part of the output is printed from.
pub struct Context<'a> {
    /// The IR.
    pub model: &'a Model,
    /// The derived kinematics.
    pub kin: &'a Kinematics,
    /// The planned functions.
    pub plan: &'a Plan,
    /// The options.
    pub options: &'a Options,
}

impl Context<'_> {
    /// The public prefix, lower case as given (`h4`).
    pub fn prefix(&self) -> &str {
        &self.options.prefix
    }
    /// The prefix of macros and enumerators (`H4`).
    pub fn upper(&self) -> String {
        self.options.prefix.to_ascii_uppercase()
    }
    /// The scalar type.
    pub fn scalar(&self) -> Scalar {
        self.options.scalar
    }
    /// Whether the robot has the fused step (sensors and a diagonal `J_q`, as the Rust's).
    pub fn fused_step(&self) -> bool {
        self.kin.r > 0 && self.plan.jq_diagonal
    }
}

/// The header and the source of `model`'s planned functions.
pub fn emit(model: &Model, kin: &Kinematics, plan: &Plan, options: &Options) -> CFiles {
    let ctx = Context {
        model,
        kin,
        plan,
        options,
    };
    CFiles {
        header: header::header(&ctx),
        source: source(&ctx),
    }
}

/// `NAME.c`: the aliases the runtime is written against, the tables, the runtime, then the
/// robot's functions.
fn source(ctx: &Context<'_>) -> String {
    let (prefix, upper) = (ctx.prefix(), ctx.upper());
    let (n, r) = (ctx.kin.n, ctx.kin.r);
    let float = ctx.scalar() == Scalar::Float;
    let math = |name: &str| {
        let c = if float {
            format!("{name}f")
        } else {
            name.to_owned()
        };
        format!("#define PKM_{} {c}\n", name.to_ascii_uppercase())
    };
    let mut s = String::new();
    s.push_str(&format!(
        "/* {prefix}.c: generated by `pkmc emit-c` from `{}`. Do not edit: regenerate. */\n\n",
        ctx.options.source_name
    ));
    s.push_str(&format!("#include \"{prefix}.h\"\n\n#include <math.h>\n\n"));
    s.push_str("/* The names the runtime and the generated functions are written against. */\n");
    s.push_str(&format!(
        "typedef {prefix}_real pkm_real;\ntypedef {prefix}_status pkm_status;\ntypedef {prefix}_error pkm_error;\n"
    ));
    s.push_str(&format!(
        "#define PKM_N {n}\n#define PKM_R {r}\n#define PKM_R1 {}\n",
        r.max(1)
    ));
    let (eps, min_normal) = if float {
        ("1.1920928955078125e-07", "1.1754943508222875e-38")
    } else {
        ("2.220446049250313e-16", "2.2250738585072014e-308")
    };
    s.push_str(&format!(
        "#define PKM_EPS (({})({eps}))\n#define PKM_MIN_NORMAL (({})({min_normal}))\n",
        ctx.scalar().c_type(),
        ctx.scalar().c_type()
    ));
    // The operation table's calls (what `op_rules::c` prints), then what the runtime also uses.
    let calls = Op::ALL.iter().filter(|op| op.is_call()).map(|op| op.name());
    for f in calls.chain(["fabs"]) {
        s.push_str(&math(f));
    }
    for (status, _) in header::STATUSES {
        s.push_str(&format!("#define PKM_{status} {upper}_{status}\n"));
    }
    s.push('\n');
    s.push_str(&tables::definitions(ctx));
    s.push('\n');
    s.push_str(RUNTIME);
    s.push('\n');
    if ctx.kin.ikm.iter().any(ChainSolution::is_numeric) {
        s.push_str(RUNTIME_ROOT);
        s.push('\n');
    }
    if !ctx.kin.implicit.is_empty() {
        s.push_str(RUNTIME_IMPLICIT);
        s.push('\n');
        s.push_str(&implicit::definitions(ctx));
    }
    s.push_str(&header::status_name(ctx));
    s.push_str(&functions::definitions(ctx));
    s
}

/// The op-count sentence of `function`, as the Rust rustdoc says it.
pub fn ops(ctx: &Context<'_>, function: crate::passes::plan::Function) -> String {
    let ops = &ctx.plan.get(function).ops;
    format!(
        "Op count: {} (before common-subexpression elimination: {}).",
        ops.after, ops.before
    )
}
