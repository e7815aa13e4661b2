//! Dicing: the split-or-dice decision and the grids dicing makes.
//!
//! Interface: [`decide`] looks at a primitive and says cull, split (which way, and whether it is
//! an eye split) or dice (at which rates). It only reads the primitive, so the same decision
//! holds for every motion key and every bucket. [`Grid`] is what dicing produces.

mod decision;
mod grid;

pub use decision::{decide, Decision, DiceSettings, MAX_SPLIT_DEPTH};
pub use grid::{DicedSurface, Grid};
