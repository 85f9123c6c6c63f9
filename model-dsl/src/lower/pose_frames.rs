//! The bodies the pose describes: each top-level `body NAME = frame(origin, rotation)` whose
//! rotation depends on the pose (an angle pose variable, or lengths only: a tool that tilts
//! as the platform translates) is kept in the IR (`Model::pose_frames`) with its rotation
//! still factored, so code generation derives the orientation R(x) and the Euler-rate map
//! E(x) from the rotation exactly as written.

use super::Lowerer;
use super::values::Value;
use crate::ast;
use crate::ir::PoseFrame;

impl Lowerer<'_> {
    /// Records `body name = value` (evaluated to `v`) if it is a pose frame.
    pub(super) fn record_pose_frame(&mut self, name: &ast::Ident, value: &ast::Expr, v: &Value) {
        let is_frame_call = matches!(&value.kind, ast::ExprKind::Call(f, _) if f.name == "frame");
        let Value::Frame { origin, rot, .. } = v else {
            return;
        };
        if self.locals.is_some() || !is_frame_call {
            return;
        }
        // Whatever the pose's kinds: a rotation of lengths alone is an orientation too, and so
        // is one of passive joints or dependent coordinates (functions of the pose).
        if !rot.0.iter().any(|(_, angle)| angle.moves_with_pose()) {
            return;
        }
        self.model.pose_frames.push(PoseFrame {
            body: name.name.clone(),
            origin: origin.clone(),
            factors: rot.0.clone(),
            span: value.span,
        });
    }
}
