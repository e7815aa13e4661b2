//! Dicing: the split-or-dice decision, kept apart from splitting and dicing themselves.
//!
//! Interface: [`decide`] looks at a primitive and says cull, split (which way, and whether it is
//! an eye split) or dice (at which rates). It only reads the primitive, so the same decision
//! holds for every motion key and every bucket. Doing it is the primitive's
//! ([`crate::primitives::Primitive::split`] and [`crate::primitives::Primitive::dice`], which
//! makes a [`crate::grid::Grid`]).

mod decision;

pub use decision::{decide, Decision, DiceSettings, MAX_SPLIT_DEPTH};
