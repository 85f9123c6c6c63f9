//! The module's constants and data types: `N`, `R`, the names, joint ranges and
//! resolutions, sensors and `OP_COUNTS`, then `Params`, `Pose`, `Joints` and `Readings`.

use super::{
    Context, joint_limits, optional_pair, param_tolerances, pose_ranges, positive_or_negative,
};
use pkm_dsl::ir::{ActuatorKind, Model, Param, ParamElement, PoseKind};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// The constants and the data types, in module order.
pub fn items(ctx: &Context<'_>) -> TokenStream {
    let (model, rt) = (ctx.model, &ctx.rt);
    let ops = ctx.plan.op_counts();
    let (n, r) = (model.pose.len(), model.sensors.len());
    let pose_names: Vec<&str> = model.pose.iter().map(|v| v.name.as_str()).collect();
    let joint_names: Vec<&str> = model.chains.iter().map(|c| c.joint_name.as_str()).collect();
    let limits: Vec<TokenStream> = joint_limits(model).into_iter().map(optional_pair).collect();
    let ranges: Vec<TokenStream> = pose_ranges(model).into_iter().map(optional_pair).collect();
    // Positive and finite (validated), so a plain literal.
    let resolutions = model.chains.iter().map(|c| match c.joint_resolution {
        Some(v) => {
            let v = Literal::f64_unsuffixed(v);
            quote!(Some(#v))
        }
        None => quote!(None),
    });
    let sensor_infos = model.sensors.iter().map(|s| {
        let (name, res, w, unit) = (
            &s.name,
            Literal::f64_unsuffixed(s.resolution),
            Literal::f64_unsuffixed(s.weight),
            s.dim.si_unit(),
        );
        let ratio = positive_or_negative(s.ratio, |l| quote!(#l));
        quote!(#rt::SensorInfo { name: #name, ratio: #ratio, resolution: #res, weight: #w, unit: #unit })
    });
    let counts = |c: &crate::graph::schedule::OpCount| {
        let (a, m, d, f) = (c.adds, c.muls, c.divs, c.calls);
        quote!([#a, #m, #d, #f])
    };
    let op_names = ops.iter().map(|f| f.name);
    let op_after = ops.iter().map(|f| counts(&f.after));
    let op_before = ops.iter().map(|f| counts(&f.before));
    let op_len = ops.len();
    let params = params_struct(model, rt);
    let pose = pose_struct(model);
    let joints = joints_struct(model);
    let readings = readings_struct(model);
    quote! {
        /// Degrees of freedom: pose variables, chains and actuated joints.
        pub const N: usize = #n;
        /// Redundant sensors.
        pub const R: usize = #r;
        /// Pose variable names, in vector order.
        pub const POSE_NAMES: [&str; N] = [#(#pose_names),*];
        /// Declared physical pose ranges (SI: m, rad), in [`POSE_NAMES`] order, `None` where
        /// the model declares none; the IKM returns `OutOfRange` for a pose outside them and
        /// the FKM `OtherAssemblyMode` for a solution outside them.
        pub const POSE_RANGES: [Option<(f64, f64)>; N] = [#(#ranges),*];
        /// Joint names, in vector order.
        pub const JOINT_NAMES: [&str; N] = [#(#joint_names),*];
        /// Declared joint ranges (SI), in [`JOINT_NAMES`] order; the IKM returns
        /// `Unreachable` for poses needing a joint outside its range.
        pub const JOINT_LIMITS: [Option<(f64, f64)>; N] = [#(#limits),*];
        /// Declared encoder resolutions: one count of each joint (SI: rad for a revolute
        /// joint, m for a prismatic one), in [`JOINT_NAMES`] order, `None` where the model
        /// declares none. The kinematics do not use them; the workspace analysis turns them
        /// into the tool pose error per count.
        pub const JOINT_RESOLUTIONS: [Option<f64>; N] = [#(#resolutions),*];
        /// The redundant sensors.
        pub const SENSORS: [#rt::SensorInfo; R] = [#(#sensor_infos),*];
        /// Operation counts of each generated function: (name, after CSE, before CSE), each
        /// [additions, multiplications, divisions, calls]. `control_step` counts what it
        /// computes after the IKM (the `ikm` row); its small solve runs in `pkm::step`.
        pub const OP_COUNTS: [(&str, [u64; 4], [u64; 4]); #op_len] = [
            #( (#op_names, #op_after, #op_before), )*
        ];

        #params
        #pose
        #joints
        #readings
    }
}

/// An `N`-vector type with named fields, `new`, `to_vector`, `from_vector` and the `From`
/// conversions (the pose and the joints). `text` is its name, its doc, the doc of `new`, the
/// names const and the `From` argument; `fields` the field names with their docs.
fn vector_type(text: [&str; 5], fields: Vec<(String, String)>) -> TokenStream {
    let [name, doc, new_doc, names_const, from_arg] = text;
    let (name, from_arg) = (format_ident!("{name}"), format_ident!("{from_arg}"));
    let (fields, field_docs): (Vec<syn::Ident>, Vec<String>) = fields
        .into_iter()
        .map(|(f, d)| (format_ident!("{f}"), d))
        .unzip();
    let to_doc = format!(" As a column vector (N x 1), in [`{names_const}`] order.");
    let from_doc = format!(" From a column vector (N x 1), in [`{names_const}`] order.");
    let idx = 0..fields.len();
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #name<T> {
            #( #[doc = #field_docs] pub #fields: T, )*
        }

        impl<T: RealField + Copy> #name<T> {
            #[doc = #new_doc]
            #[allow(clippy::too_many_arguments)]
            pub fn new(#(#fields: T),*) -> Self {
                #name { #(#fields),* }
            }
            #[doc = #to_doc]
            pub fn to_vector(&self) -> SVector<T, N> {
                SVector::<T, N>::from([#(self.#fields),*])
            }
            #[doc = #from_doc]
            pub fn from_vector(v: &SVector<T, N>) -> Self {
                #name { #(#fields: v[#idx]),* }
            }
        }

        impl<T: RealField + Copy> From<SVector<T, N>> for #name<T> {
            fn from(v: SVector<T, N>) -> Self { #name::from_vector(&v) }
        }
        impl<T: RealField + Copy> From<#name<T>> for SVector<T, N> {
            fn from(#from_arg: #name<T>) -> Self { #from_arg.to_vector() }
        }
    }
}

fn pose_struct(model: &Model) -> TokenStream {
    let fields = model.pose.iter().map(|v| {
        let kind = match v.kind {
            PoseKind::Length => "translation (m)",
            PoseKind::Angle => "rotation (rad)",
        };
        (v.name.clone(), format!("`{}`: {kind}.", v.name))
    });
    let text = [
        "Pose",
        " Platform pose x (SI: m and rad).",
        " A pose from its components (m, rad).",
        "POSE_NAMES",
        "p",
    ];
    vector_type(text, fields.collect())
}

fn joints_struct(model: &Model) -> TokenStream {
    let fields = model.chains.iter().map(|c| {
        let (kind, unit) = match c.actuator {
            ActuatorKind::Revolute => ("revolute", "rad"),
            ActuatorKind::Prismatic => ("prismatic", "m"),
        };
        let doc = format!(
            "`{}`: {kind} actuator of chain {} ({unit}).",
            c.joint_name, c.number
        );
        (c.joint_name.clone(), doc)
    });
    let text = [
        "Joints",
        " Actuated joint positions q (rad for revolute, m for prismatic).",
        " Joint positions from their values.",
        "JOINT_NAMES",
        "q",
    ];
    vector_type(text, fields.collect())
}

fn readings_struct(model: &Model) -> TokenStream {
    let fields: Vec<syn::Ident> = model
        .sensors
        .iter()
        .map(|s| format_ident!("{}", s.name))
        .collect();
    let docs = model.sensors.iter().map(|s| {
        let unit = s.dim.si_unit();
        let mut d = s.doc.join(" ");
        if !d.is_empty() {
            d.push(' ');
        }
        format!(
            "{d}Reading = {} x measured ({}); resolution {:e} {unit}, weight {}.",
            s.ratio,
            if unit.is_empty() { "-" } else { &unit },
            s.resolution,
            s.weight
        )
    });
    let ridx = 0..fields.len();
    quote! {
        /// Redundant sensor readings r (each in its reading's unit: ratio x measured quantity).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Readings<T> {
            #( #[doc = #docs] pub #fields: T, )*
            #[doc(hidden)]
            pub _scalar: ::core::marker::PhantomData<T>,
        }

        impl<T: RealField + Copy> Readings<T> {
            /// As a column vector (R x 1), in [`SENSORS`] order.
            pub fn to_vector(&self) -> SVector<T, R> {
                SVector::<T, R>::from([#(self.#fields),*])
            }
            /// From a column vector (R x 1), in [`SENSORS`] order.
            #[allow(unused_variables)]
            pub fn from_vector(v: &SVector<T, R>) -> Self {
                Readings { #(#fields: v[#ridx],)* _scalar: ::core::marker::PhantomData }
            }
        }
    }
}
fn params_struct(model: &Model, rt: &TokenStream) -> TokenStream {
    let mut fields = Vec::new();
    let mut nominal = Vec::new();
    let mut to_slots = Vec::new();
    let mut from_slots = Vec::new();
    let mut names = Vec::new();
    for p in &model.params {
        let f = format_ident!("{}", p.name);
        let lits: Vec<TokenStream> = p
            .nominal
            .iter()
            .map(|v| {
                let l = Literal::f64_unsuffixed(v.abs());
                if *v < 0.0 {
                    quote!(-#rt::lit::<T>(#l))
                } else {
                    quote!(#rt::lit::<T>(#l))
                }
            })
            .collect();
        let doc = param_doc(p);
        let (ty, value) = param_field(p, &lits);
        fields.push(quote!(#[doc = #doc] pub #f: #ty,));
        nominal.push(quote!(#f: #value,));
        for k in 0..p.nominal.len() {
            let index = match p.slot_position(k) {
                (Some(e), Some(c)) => quote!([#e][#c]),
                (Some(e), None) | (None, Some(e)) => quote!([#e]),
                (None, None) => quote!(),
            };
            to_slots.push(quote!(self.#f #index));
            from_slots.push((f.clone(), index, p.first_slot + k));
            names.push(p.slot_name(k));
        }
    }
    let slots = model.param_slots;
    let tolerances = param_tolerances(model).into_iter().map(optional_pair);
    // The point wording only where there are points: the other robots' docs stay as they were.
    let has_points = model
        .params
        .iter()
        .any(|p| p.element == ParamElement::Point);
    let (slots_doc, names_doc) = if has_points {
        (
            " Number of scalar parameter slots (arrays count one per element, points one per coordinate).",
            " Names of the parameter slots, in [`Params::to_array`] order (arrays 1-based, point coordinates `.x`, `.y`, `.z`).",
        )
    } else {
        (
            " Number of scalar parameter slots (arrays count one per element).",
            " Names of the parameter slots, in [`Params::to_array`] order (arrays 1-based).",
        )
    };
    let mut assign = Vec::new();
    for (f, index, s) in from_slots {
        assign.push(quote!(p.#f #index = v[#s];));
    }
    // A model without parameters still has a `Params<T>`: the scalar type is then only marked.
    if model.params.is_empty() {
        fields.push(quote!(#[doc(hidden)] pub _scalar: ::core::marker::PhantomData<T>,));
        nominal.push(quote!(_scalar: ::core::marker::PhantomData,));
    }
    // One branch-free pass over all slots (see `__private::all_finite_array`).
    let finite = quote!(#rt::all_finite_array(&self.to_array()));
    quote! {
        /// Calibratable geometry (SI). Structural constants of the model file are folded into
        /// the generated code; these are runtime values, so a calibration can change them.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params<T> {
            #(#fields)*
        }

        #[doc = #slots_doc]
        pub const PARAM_SLOTS: usize = #slots;
        #[doc = #names_doc]
        pub const PARAM_NAMES: [&str; PARAM_SLOTS] = [#(#names),*];
        /// Declared tolerances of the parameter slots, in [`PARAM_NAMES`] order: `Some((lo,
        /// hi))`, the offsets from the nominal value (SI: m, rad; `lo < hi`) within which the
        /// real value is expected, `None` where the model declares none. Calibration reads
        /// them as priors; the simulation draws geometric errors in them.
        pub const PARAM_TOLERANCES: [Option<(f64, f64)>; PARAM_SLOTS] = [#(#tolerances),*];

        impl<T: RealField + Copy> Params<T> {
            /// The nominal values of the model file.
            pub fn nominal() -> Self {
                Params { #(#nominal)* }
            }
            /// Whether every parameter is finite.
            pub fn is_finite(&self) -> bool {
                #finite
            }
            /// All slots as one array, in [`PARAM_NAMES`] order.
            pub fn to_array(&self) -> [T; PARAM_SLOTS] {
                [#(#to_slots),*]
            }
            /// From all slots, in [`PARAM_NAMES`] order.
            #[allow(unused_mut, unused_variables)]
            pub fn from_array(v: &[T; PARAM_SLOTS]) -> Self {
                let mut p = Self::nominal();
                #(#assign)*
                p
            }
        }

        impl<T: RealField + Copy> Default for Params<T> {
            fn default() -> Self { Self::nominal() }
        }
    }
}

/// The rustdoc of a parameter's field: its doc lines, its shape and its unit.
fn param_doc(p: &Param) -> String {
    let unit = p.dim.si_unit();
    let unit = if unit.is_empty() { "-" } else { &unit };
    let mut doc = p.doc.join(" ");
    if doc.is_empty() {
        doc = format!("Parameter `{}`.", p.name);
    }
    match (p.len, p.element) {
        (Some(k), ParamElement::Scalar) => format!("{doc} One value per chain ({k}), in {unit}."),
        (None, ParamElement::Scalar) => format!("{doc} In {unit}."),
        (Some(k), ParamElement::Point) => {
            format!(
                "{doc} {k} points, each `[x, y, z]` in {unit} (`p.{}[0]` is point 1).",
                p.name
            )
        }
        (None, ParamElement::Point) => format!("{doc} A point `[x, y, z]`, in {unit}."),
    }
}

/// A parameter's field type (`T`, `[T; n]`, `[T; 3]` for a point, `[[T; 3]; n]` for `n`
/// points) and its nominal value from the slots' literals.
fn param_field(p: &Param, lits: &[TokenStream]) -> (TokenStream, TokenStream) {
    let points = || lits.chunks(3).map(|c| quote!([#(#c),*]));
    match (p.len, p.element) {
        (Some(k), ParamElement::Scalar) => (quote!([T; #k]), quote!([#(#lits),*])),
        (None, ParamElement::Scalar) => (quote!(T), quote!(#(#lits)*)),
        (Some(k), ParamElement::Point) => {
            let each = points();
            (quote!([[T; 3]; #k]), quote!([#(#each),*]))
        }
        (None, ParamElement::Point) => (quote!([T; 3]), quote!([#(#lits),*])),
    }
}
