//! Old names kept so that code written against the former layout compiles: each is the one
//! implementation in hamel-sym. New code should call hamel-sym directly
//! ([`hamel_sym::DiffCache`], [`Context::subs_many`], [`Context::horner`]).

use hamel_sym::{Context, ExprId};

/// The derivative cache of hamel-sym (`diff`, `dt`).
pub use hamel_sym::DiffCache as Partials;

/// Replace symbols by expressions everywhere in `roots` (one simultaneous substitution,
/// [`Context::subs_many`]).
pub fn subs_all(ctx: &mut Context, roots: &[ExprId], map: &[(ExprId, ExprId)]) -> Vec<ExprId> {
    ctx.subs_many(roots, map)
}

/// Greedy multivariate Horner form for evaluation ([`Context::horner`]).
pub fn horner(ctx: &mut Context, e: ExprId) -> ExprId {
    ctx.horner(e)
}
