//! The closed-form IKM (`ikm_vector`) and the fused IKM + constraint Jacobians
//! (`ikm_constraint_jacobians_vector`): the coefficient program, then each chain's solve as the
//! token backend of [`closed_form`] writes it.

use super::{Context, Leaves, emit_function, joint_limits, matrix, pose_ranges};
use crate::emit::program;
use crate::graph::expr::{NodeId, Var};
use crate::graph::schedule;
use crate::passes::closed_form::{self, Backend, HalfAngle};
use crate::passes::differentiate::Kinematics;
use crate::passes::ikm::ChainSolution;
use crate::passes::plan::Function;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::convert::Infallible;

/// How tightly a token expression binds, to parenthesise exactly where needed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Precedence {
    /// Any expression from elsewhere: always parenthesised as an operand.
    Opaque,
    /// `a + b`, `a - b`.
    Sum,
    /// `a * b`, `a / b`.
    Product,
    /// `-a`.
    Negation,
    /// A name, literal or call.
    Atom,
}

/// A token expression and its precedence.
#[derive(Clone, Debug)]
pub struct Tokens {
    tokens: TokenStream,
    precedence: Precedence,
}

impl Tokens {
    fn new(tokens: TokenStream, precedence: Precedence) -> Self {
        Tokens { tokens, precedence }
    }

    /// An expression emitted elsewhere (a program output), parenthesised when used.
    pub fn opaque(tokens: TokenStream) -> Self {
        Self::new(tokens, Precedence::Opaque)
    }

    /// The tokens, parenthesised if they bind less tightly than `at_least`.
    fn operand(&self, at_least: Precedence) -> TokenStream {
        let t = &self.tokens;
        if self.precedence < at_least {
            quote!((#t))
        } else {
            t.clone()
        }
    }
}

/// The token backend: `let` statements in the scalar type `T`, appended to `statements`.
pub struct TokenBackend<'a> {
    rt: &'a TokenStream,
    /// The statements written so far.
    pub statements: TokenStream,
    /// The chain whose number suffixes every bound name but `joint`'s (`n2_1`, `y_1`, `x_1`
    /// for `x_`, ...), so that its values stay in scope past the next chain's solve.
    chain: usize,
    /// The joint's name (`q_1`), bound as it is.
    joint: String,
    /// When set, the joints' angle bindings ([`Backend::bind_angle`]), which the IKM emits
    /// after every chain's solve: the four `atan` calls of H4 then overlap instead of each
    /// waiting behind the next chain's square root (`ikm` 109 -> 102 ns, docs/performance.md).
    deferred: Option<TokenStream>,
}

impl<'a> TokenBackend<'a> {
    /// The backend of chain `chain`'s solve of `joint` (`rt` the runtime path): an empty
    /// statement list, the other names suffixed `_chain`, the angle binding kept apart in
    /// `deferred` when `defer_angle`.
    pub fn for_chain(rt: &'a TokenStream, chain: usize, joint: &str, defer_angle: bool) -> Self {
        TokenBackend {
            rt,
            statements: TokenStream::new(),
            chain,
            joint: joint.to_string(),
            deferred: defer_angle.then(TokenStream::new),
        }
    }

    fn infix(
        a: &Tokens,
        op: TokenStream,
        b: &Tokens,
        precedence: Precedence,
        right: Precedence,
    ) -> Tokens {
        let (a, b) = (a.operand(precedence), b.operand(right));
        Tokens::new(quote!(#a #op #b), precedence)
    }
}

impl Backend for TokenBackend<'_> {
    type Value = Tokens;
    type Error = Infallible;
    fn lit(&mut self, v: f64) -> Tokens {
        let (rt, l) = (self.rt, Literal::f64_unsuffixed(v));
        Tokens::new(quote!(#rt::lit::<T>(#l)), Precedence::Atom)
    }
    fn neg(&mut self, a: Tokens) -> Tokens {
        let a = a.operand(Precedence::Negation);
        Tokens::new(quote!(-#a), Precedence::Negation)
    }
    fn add(&mut self, a: Tokens, b: Tokens) -> Tokens {
        Self::infix(&a, quote!(+), &b, Precedence::Sum, Precedence::Product)
    }
    fn sub(&mut self, a: Tokens, b: Tokens) -> Tokens {
        Self::infix(&a, quote!(-), &b, Precedence::Sum, Precedence::Product)
    }
    fn mul(&mut self, a: Tokens, b: Tokens) -> Tokens {
        Self::infix(&a, quote!(*), &b, Precedence::Product, Precedence::Negation)
    }
    fn div(&mut self, a: Tokens, b: Tokens) -> Tokens {
        Self::infix(&a, quote!(/), &b, Precedence::Product, Precedence::Negation)
    }
    fn bind<const K: usize>(
        &mut self,
        names: [&str; K],
        values: [Tokens; K],
        typed: bool,
    ) -> [Tokens; K] {
        let idents = names.map(|n| match n == self.joint {
            true => format_ident!("{}", n),
            false => format_ident!("{}_{}", n.trim_end_matches('_'), self.chain),
        });
        let values = values.map(|v| v.tokens);
        let statement = match (K, typed) {
            (1, true) => quote!(let #(#idents)*: T = #(#values)*;),
            (1, false) => quote!(let #(#idents)* = #(#values)*;),
            (_, true) => {
                let types = idents.iter().map(|_| quote!(T));
                quote!(let (#(#idents),*): (#(#types),*) = (#(#values),*);)
            }
            (_, false) => quote!(let (#(#idents),*) = (#(#values),*);),
        };
        self.statements.extend(statement);
        idents.map(|i| Tokens::new(quote!(#i), Precedence::Atom))
    }
    fn sqrt_discriminant(
        &mut self,
        chain: usize,
        plus: Tokens,
        minus: Tokens,
    ) -> Result<Tokens, Infallible> {
        let (rt, plus, minus) = (self.rt, plus.tokens, minus.tokens);
        Ok(Tokens::new(
            quote!(#rt::sqrt_discriminant(#chain, #plus, #minus)?),
            Precedence::Atom,
        ))
    }
    fn revolute_angle(&mut self, y: Tokens, x: Tokens, r: Tokens) -> Tokens {
        let (rt, y, x, r) = (self.rt, y.tokens, x.tokens, r.tokens);
        Tokens::new(quote!(#rt::revolute_angle(#y, #x, #r)), Precedence::Atom)
    }
    fn bind_angle(&mut self, name: &str, y: Tokens, x: Tokens, r: Tokens) -> Tokens {
        let (ident, q) = (
            format_ident!("{}", name),
            self.revolute_angle(y, x, r).tokens,
        );
        let statement = quote!(let #ident = #q;);
        self.deferred
            .as_mut()
            .unwrap_or(&mut self.statements)
            .extend(statement);
        Tokens::new(quote!(#ident), Precedence::Atom)
    }
    fn sign(&mut self, v: Tokens) -> Tokens {
        let v = v.operand(Precedence::Atom);
        Tokens::new(
            quote!(if #v > T::zero() { T::one() } else { -T::one() }),
            Precedence::Opaque,
        )
    }
}

/// The solve statements of every chain, plain and for the fused function (which also binds
/// `sq_k`, `cq_k`: sin q and cos q of each revolute chain from its solve), and the joint names.
struct Solves {
    plain: TokenStream,
    fused: TokenStream,
    joints: Vec<syn::Ident>,
}

fn solves(
    kin: &Kinematics,
    coefficients: &[TokenStream],
    leaves: &Leaves<'_>,
    rt: &TokenStream,
) -> Solves {
    let mut coefficients = coefficients.iter();
    let mut out = Solves {
        plain: TokenStream::new(),
        fused: TokenStream::new(),
        joints: Vec::new(),
    };
    // The angles of the chains whose root is fixed, bound after every solve.
    let mut angles = TokenStream::new();
    for (k, solution) in kin.ikm.iter().enumerate() {
        let chain = k + 1;
        let q = format_ident!("q_{}", chain);
        if let Some(statement) = numeric_solve(kin, leaves, rt, k, &q) {
            out.plain.extend(statement.clone());
            out.fused.extend(statement);
            out.joints.push(q);
            continue;
        }
        let mine: Vec<TokenStream> = solution
            .coefficients()
            .iter()
            .map(|_| {
                coefficients
                    .next()
                    .cloned()
                    .unwrap_or_else(|| quote!(T::zero()))
            })
            .collect();
        // A root selected at run time reads its angle in the condition: not deferred.
        let selected = matches!(solution.branch(), Some((_, Some(_))));
        let (statements, angle, half_angle) =
            solve_tokens(rt, chain, solution, (&mine, !selected), &q);
        angles.extend(angle);
        let (plain, fused) = match solution.branch() {
            Some((first, Some(condition))) => {
                let select = Selection {
                    kin,
                    leaves,
                    rt,
                    chain,
                    condition,
                    q: &q,
                };
                let other = solution.with_branch(ChainSolution::other_root(first), None);
                let (second, _, _) = solve_tokens(rt, chain, &other, (&mine, false), &q);
                let bound = |with_half_angle: bool| match (&half_angle, with_half_angle) {
                    (Some(HalfAngle { y, x, r }), true) => {
                        let (y, x, r) = (&y.tokens, &x.tokens, &r.tokens);
                        quote!((#r, #y, #x, #q))
                    }
                    _ => quote!(#q),
                };
                (
                    select.tokens(&statements, &second, &bound(false)),
                    select.tokens(&statements, &second, &bound(true)),
                )
            }
            _ => (statements.clone(), statements),
        };
        out.plain.extend(plain);
        out.fused.extend(fused);
        if let Some(HalfAngle { y, x, r }) = half_angle {
            let (y, x, r) = (y.tokens, x.tokens, r.tokens);
            // x^2 + y^2 = r^2, so (sin q, cos q) = (y, x) / r needs no further call. The solve
            // refused an r below the normal range, so 1 / r is finite and |y|, |x| <= r; the
            // other branch (never taken) recomputes the angle, which may not be bound yet.
            let (sq, cq) = (format_ident!("sq_{}", chain), format_ident!("cq_{}", chain));
            out.fused.extend(quote! {
                let (#sq, #cq): (T, T) = if #r > T::zero() {
                    let inv = T::one() / #r;
                    (#y * inv, #x * inv)
                } else {
                    let angle = #rt::revolute_angle(#y, #x, #r);
                    (<T as #rt::ComplexField>::sin(angle), <T as #rt::ComplexField>::cos(angle))
                };
            });
        }
        out.joints.push(q);
    }
    out.plain.extend(angles.clone());
    out.fused.extend(angles);
    out
}

/// `let q_k: T = solve_in_range(...)?;` for a chain without a closed form (`None` for the
/// others): the residual and its slope as a closure of the joint, the scan and the
/// safeguarded Newton in the runtime (`pkm::__private::solve_in_range`).
fn numeric_solve(
    kin: &Kinematics,
    leaves: &Leaves<'_>,
    rt: &TokenStream,
    k: usize,
    q: &syn::Ident,
) -> Option<TokenStream> {
    let solve = kin.ikm.get(k)?.numeric()?;
    let chain = k + 1;
    let leaf = |v: Var| match v {
        Var::Joint(j) if usize::from(j) == k => quote!(#q),
        v => leaves.tokens(v),
    };
    let graph = &kin.graph;
    let program = schedule::schedule(graph, &solve.outputs);
    let emitted = program::emit(graph, &program, &leaf, rt);
    let statements = &emitted.statements;
    let (f, df) = (emitted.outputs.first()?, emitted.outputs.get(1)?);
    let side = match solve.side {
        pkm_runtime::__private::RootSide::Highest => quote!(Highest),
        pkm_runtime::__private::RootSide::Lowest => quote!(Lowest),
    };
    let (lo, hi) = (
        Literal::f64_unsuffixed(solve.range.0),
        Literal::f64_unsuffixed(solve.range.1),
    );
    Some(quote! {
        // No closed form: the root of the closure in the joint's range, numerically.
        let #q: T = #rt::solve_in_range(
            #chain,
            (#rt::lit::<T>(#lo), #rt::lit::<T>(#hi)),
            #rt::RootSide::#side,
            |#q: T| {
                #statements
                (#f, #df)
            },
        )?;
    })
}

/// The statements of one chain's solve (binding `q`, in the second stream when `defer_angle`
/// and the chain is revolute) from its coefficient tokens, and the names of its half-angle
/// values (revolute).
fn solve_tokens(
    rt: &TokenStream,
    chain: usize,
    solution: &ChainSolution,
    (coefficients, defer_angle): (&[TokenStream], bool),
    q: &syn::Ident,
) -> (TokenStream, TokenStream, Option<HalfAngle<Tokens>>) {
    let mut coefficients = coefficients.iter();
    let mut next = || {
        Tokens::opaque(
            coefficients
                .next()
                .cloned()
                .unwrap_or_else(|| quote!(T::zero())),
        )
    };
    let mut backend = TokenBackend::for_chain(rt, chain, &q.to_string(), defer_angle);
    let solved = closed_form::solve(&mut backend, chain, solution, &mut next, &q.to_string());
    let Ok(solved) = solved;
    let deferred = backend.deferred.unwrap_or_default();
    (backend.statements, deferred, solved.half_angle)
}

/// A `branch where` chain whose root is selected at run time (`crate::passes::branch_choice`).
struct Selection<'a> {
    kin: &'a Kinematics,
    leaves: &'a Leaves<'a>,
    rt: &'a TokenStream,
    chain: usize,
    condition: NodeId,
    q: &'a syn::Ident,
}

impl Selection<'_> {
    /// `{ ...; value > 0 }`: whether the condition holds at the joint bound to `q`.
    fn holds(&self) -> TokenStream {
        let (k, q) = (self.chain - 1, self.q);
        let leaf = |v: Var| match v {
            Var::Joint(j) if usize::from(j) == k => quote!(#q),
            v => self.leaves.tokens(v),
        };
        let graph = &self.kin.graph;
        let program = schedule::schedule(graph, &[self.condition]);
        let emitted = program::emit(graph, &program, &leaf, self.rt);
        let (statements, value) = (&emitted.statements, emitted.outputs.first());
        quote!({ #statements #value > T::zero() })
    }

    /// The first root's statements; then, unless the condition holds there, the other root's,
    /// and the typed error when it does not hold there either. `bound` names what the rest of
    /// the function reads of the solve (`q`, and the half-angle values of the fused function).
    fn tokens(
        &self,
        first: &TokenStream,
        second: &TokenStream,
        bound: &TokenStream,
    ) -> TokenStream {
        let (rt, chain, holds) = (self.rt, self.chain, self.holds());
        quote! {
            #first
            let holds: bool = #holds;
            let #bound = if holds {
                #bound
            } else {
                #second
                let holds: bool = #holds;
                if !holds {
                    return Err(#rt::Error::BranchCondition { chain: #chain });
                }
                #bound
            };
        }
    }
}

/// The parts every function that starts with the IKM shares: the input checks and the
/// coefficients, each chain's solve (plain and fused), and the checks of the joints `q`.
struct IkmParts {
    inputs_and_coefficients: TokenStream,
    solves: Solves,
    joints_checked: TokenStream,
}

fn ikm_parts(ctx: &Context<'_>) -> IkmParts {
    let Context {
        model,
        kin,
        plan,
        leaves,
        rt,
        ..
    } = ctx;
    let leaf = |v: Var| leaves.tokens(v);
    let ikm = emit_function(plan, Function::Ikm, &leaf, rt);
    let solves = solves(kin, &ikm.outputs, leaves, rt);
    // Declared joint ranges: a pose needing a joint outside its range is unreachable.
    let limit_checks = joint_limits(model).into_iter().enumerate().map(|(k, l)| {
        let chain = k + 1;
        l.map(|(lo, hi)| quote!(#rt::check_joint_range(#chain, q[#k], #lo, #hi)?;))
    });
    let limit_checks: TokenStream = limit_checks.flatten().collect();
    // Declared pose ranges: a pose outside them is refused before any solve.
    let range_checks = pose_ranges(model).into_iter().zip(&model.pose).enumerate();
    let range_checks: TokenStream = range_checks
        .filter_map(|(k, (r, v))| {
            let name = &v.name;
            r.map(|(lo, hi)| quote!(#rt::check_pose_range(#name, x[#k], #lo, #hi)?;))
        })
        .collect();
    let ikm_stmts = &ikm.statements;
    let qs = &solves.joints;
    // Both functions start with the checks, the coefficients and the solves, and end the IKM
    // with the result checks.
    let unknowns = super::implicit::checked_prelude(model);
    let inputs_and_coefficients = quote! {
        #rt::check_finite("pose", x)?;
        #range_checks
        if !p.is_finite() {
            return Err(#rt::Error::NonFinite { what: "params" });
        }
        #unknowns
        #ikm_stmts
    };
    let joints_checked = quote! {
        let q = SVector::<T, N>::from([#(#qs),*]);
        #rt::check_finite("result", &q)?;
        #limit_checks
    };
    IkmParts {
        inputs_and_coefficients,
        solves,
        joints_checked,
    }
}

/// The statements of the IKM at `x` with the fused solves: they bind `q` (checked) and, for
/// each revolute chain, `sq_k` / `cq_k` (sin q_k, cos q_k from its solve).
pub fn fused_prologue(ctx: &Context<'_>) -> TokenStream {
    let parts = ikm_parts(ctx);
    let (a, b, c) = (
        &parts.inputs_and_coefficients,
        &parts.solves.fused,
        &parts.joints_checked,
    );
    quote!(#a #b #c)
}

/// The tokens of a fused-graph leaf: sin q_k and cos q_k of a revolute chain (the leaves of
/// the fuse stage) are the solve's sq_k / cq_k; the other leaves as in `leaves`.
pub fn fused_leaf(leaves: &Leaves<'_>, n: usize, v: Var) -> TokenStream {
    match v {
        Var::Joint(i) if usize::from(i) >= n => {
            let i = usize::from(i);
            let name = if i < 2 * n {
                format_ident!("sq_{}", i - n + 1)
            } else {
                format_ident!("cq_{}", i - 2 * n + 1)
            };
            quote!(#name)
        }
        v => leaves.tokens(v),
    }
}

/// `ikm_vector` and `ikm_constraint_jacobians_vector`.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let Context {
        kin,
        plan,
        leaves,
        docs,
        rt,
        ..
    } = ctx;
    let n = kin.n;
    let IkmParts {
        inputs_and_coefficients,
        solves,
        joints_checked,
    } = ikm_parts(ctx);

    // The Jacobians at q = IKM(x): sin q_k and cos q_k of a revolute chain are the leaves of the
    // fuse stage, bound to the solve's sq_k / cq_k.
    let fused_leaf = |v: Var| fused_leaf(leaves, n, v);
    let fused = emit_function(plan, Function::IkmConstraintJacobians, &fused_leaf, rt);
    let fused_stmts = &fused.statements;
    let fused_jx = matrix(fused.outputs.get(..n * n).unwrap_or_default(), n, n);
    let fused_jq = matrix(fused.outputs.get(n * n..).unwrap_or_default(), n, n);
    let (ikm_doc, solve, solve_fused) = (&docs.ikm, &solves.plain, &solves.fused);
    // An `Ok` of the fused function carries finite Jacobians, like its q.
    let jacobians_checked = quote! {
        #rt::check_finite("jacobian", &jx)?;
        #rt::check_finite("jacobian", &jq)?;
    };
    quote! {
        #[doc = #ikm_doc]
        fn ikm_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> #rt::Result<SVector<T, N>> {
            #inputs_and_coefficients
            #solve
            #joints_checked
            Ok(q)
        }

        /// The IKM and the constraint Jacobians at (x, IKM(x)) in one function: the
        /// Jacobians reuse the IKM's intermediate values, and sin q / cos q of each revolute
        /// chain come from its closed-form solve instead of libm calls.
        #[allow(clippy::type_complexity)]
        fn ikm_constraint_jacobians_vector<T: RealField + Copy>(p: &Params<T>, x: &SVector<T, N>) -> #rt::Result<(SVector<T, N>, SMatrix<T, N, N>, SMatrix<T, N, N>)> {
            #inputs_and_coefficients
            #solve_fused
            #joints_checked
            #fused_stmts
            let (jx, jq) = (#fused_jx, #fused_jq);
            #jacobians_checked
            Ok((q, jx, jq))
        }
    }
}
