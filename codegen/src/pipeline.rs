//! The compiler's driver, as its list of stages. Each stage is one module; the types between
//! them are:
//!
//! ```text
//! model text --parse, lower, validate (pkm_dsl)--> ir::Model
//!   --implicit--> the implicit unknowns' equations (derivative rules, Newton solve)
//!   --closures--> Graph + closure constraint f_i    (per chain, then
//!   --ikm-------> ChainSolution                      its IKM shape)
//!   --branch_choice----> the root of each `branch where` (fixed, or at run time)
//!   --differentiate--> Kinematics (Jacobians, sensors, their Jacobians)
//!   --reference_check::check_references--> the `check ikm` cases pass
//!   --dynamics--> the dynamics' terms in Kinematics (if the model has inertial data)
//!   --sphere_fkm--> the closures as spheres in the pose (translational platforms)
//!   --rewrite (fuse)--> Rewritten (sin q, cos q as leaves)
//!   --plan------> Plan (each function: outputs, program, op counts)
//!   --emit------> TokenStream (the robot's module)
//! ```

use crate::emit;
use crate::graph::expr::Graph;
use crate::passes::closures::{self, IrNodes};
use crate::passes::differentiate::{self, Kinematics};
use crate::passes::dynamics;
use crate::passes::ikm::{self, ChainSolution};
use crate::passes::implicit;
use crate::passes::plan::Plan;
use crate::passes::rewrite::{self, Rewritten};
use crate::passes::{branch_choice, reference_check, sphere_fkm};
use pkm_dsl::Diagnostic;
use pkm_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::quote;
use syn::{Ident, Visibility};

/// Compile model text to the module tokens, or the rendered diagnostics (without the leading
/// `error: `, which rustc prints before a `compile_error!` message).
///
/// # Errors
/// The rendered diagnostics of the first stage that fails.
pub fn compile_source(
    source: &str,
    display: &str,
    vis: &Visibility,
    name: &Ident,
    anchor: Option<&str>,
) -> Result<TokenStream, String> {
    let strip = |s: String| s.strip_prefix("error: ").map(str::to_string).unwrap_or(s);
    let (model, kin) = front_end(source, display).map_err(strip)?;
    let plan = plan(&model, &kin);
    let vis = quote!(#vis);
    Ok(emit::module(&model, &kin, &plan, &vis, name, anchor))
}

/// The stages up to the derived kinematics, with the diagnostics rendered against `display`.
///
/// # Errors
/// The rendered diagnostics.
pub fn front_end(source: &str, display: &str) -> Result<(Model, Kinematics), String> {
    // Parse, lower (names, templates, units) and validate.
    let model = pkm_dsl::compile(source).map_err(|d| d.render(display, source))?;
    let kin = kinematics(&model).map_err(|d| {
        let mut d = pkm_dsl::Diagnostics(d);
        d.normalise();
        d.render(display, source)
    })?;
    Ok((model, kin))
}

/// Derive the closures, solve the IKM, decide the `branch where` roots, differentiate and run
/// the `check ikm` cases. IKM shapes the solver cannot handle are reported, one diagnostic per
/// chain, the copies of one template line merged into one.
///
/// # Errors
/// The chains whose closure has no closed-form solve, then the branch conditions that do not
/// choose one root, then the failing reference cases.
pub fn kinematics(model: &Model) -> Result<Kinematics, Vec<Diagnostic>> {
    let mut graph = Graph::new();
    let mut nodes = IrNodes::new();
    // First, so that every derivative taken after sees the unknowns' rules.
    let system = implicit::build(&mut graph, model);
    let mut constraints = Vec::with_capacity(model.chains.len());
    let mut solutions: Vec<ChainSolution> = Vec::with_capacity(model.chains.len());
    let mut errors = Vec::new();
    // Chain by chain: the IKM's coefficient nodes follow their closure's, which fixes the
    // graph's numbering and so the generated names.
    for (k, chain) in model.chains.iter().enumerate() {
        let f = closures::constraint(&mut graph, &mut nodes, chain);
        constraints.push(f);
        match ikm::solve(&mut graph, model, k, f) {
            Ok(s) => solutions.push(s),
            Err(d) => errors.push((k, d)),
        }
    }
    if !errors.is_empty() {
        return Err(once_per_template_line(model, errors));
    }
    // `branch where`: the root each condition selects, decided before anything reads it.
    branch_choice::resolve_branches(&mut graph, &mut nodes, (model, &system), &mut solutions)?;
    let mut kin = differentiate::differentiate(graph, &mut nodes, model, constraints, solutions);
    kin.implicit = system;
    // `check ikm`: the model's reference cases, on the IKM as it will be generated.
    reference_check::check_references(&kin.graph, (model, &kin.implicit), &kin.ikm)?;
    // On a copy of the graph, so that the kinematic functions keep their node numbers.
    kin.dynamics = dynamics::derive(kin.graph.clone(), &mut nodes, model, &kin.constraints);
    // The closed-form FKM of the translational platforms (on its own copy too).
    kin.spheres = sphere_fkm::recognise(&kin.graph, &mut nodes, model, (&kin.ikm, &kin.sensors));
    Ok(kin)
}

/// The chains' IKM errors with the copies of one template line merged: the first chain's
/// diagnostic, naming the others (`chain i in 1..3` fails the same way in every copy).
fn once_per_template_line(model: &Model, errors: Vec<(usize, Diagnostic)>) -> Vec<Diagnostic> {
    let mut merged: Vec<(Diagnostic, Vec<usize>)> = Vec::new();
    for (k, d) in errors {
        let number = model.chains.get(k).map_or(0, |c| c.number);
        match merged
            .iter_mut()
            .find(|(first, _)| first.span == d.span && first.hint == d.hint)
        {
            Some((_, others)) => others.push(number),
            None => merged.push((d, Vec::new())),
        }
    }
    merged
        .into_iter()
        .map(|(mut d, others)| {
            if let Some((last, rest)) = others.split_last() {
                let list = if rest.is_empty() {
                    format!("chain {last}")
                } else {
                    let rest: Vec<String> = rest.iter().map(usize::to_string).collect();
                    format!("chains {} and {last}", rest.join(", "))
                };
                d.message = format!(
                    "{} (the same in {list}: copies of one template line)",
                    d.message
                );
            }
            d
        })
        .collect()
}

/// The fuse stage: the constraint Jacobians with sin q / cos q of each revolute chain as leaves.
pub fn fuse(kin: &Kinematics) -> Rewritten {
    let revolute = crate::passes::plan::revolute_chains(&kin.ikm);
    rewrite::substitute_joint_trig(&kin.graph, &kin.constraint_jacobian_outputs(), &revolute)
}

/// Fuse, then plan every generated function.
pub fn plan(model: &Model, kin: &Kinematics) -> Plan {
    Plan::build(model, kin, fuse(kin))
}
