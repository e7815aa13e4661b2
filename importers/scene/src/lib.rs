//! The reyes scene description: what every importer produces and the renderer consumes.
//!
//! This is plain data in the world frame (right-handed, +Y up, metres — glTF's frame) with all
//! references resolved: geometry arrays are loaded from their buffers, materials are indices into
//! [`SceneDescription::materials`], transforms are matrices. File formats (the native JSON scene
//! format, glTF, OBJ, USD output) differ only in how they fill it in; the renderer never sees a
//! file. Every time-varying quantity is a list of [`TimeSample`]s so motion blur needs no new
//! data model; a static value is a list of one sample.
//!
//! Besides the types ([`description`], re-exported here), the crate holds the rules both sides
//! must agree on: the cubic bases and patch-mesh layout ([`basis`]), what a valid deformation
//! is ([`deformation`]), the limits on options, the work budgets and the bounded reading of
//! untrusted files ([`limits`]) and the frame rate and time
//! interpolation ([`time`]). It depends on glam only, so the renderer and the
//! readers share it without depending on each other.

#![warn(missing_docs)]

pub mod basis;
pub mod crop;
pub mod deformation;
pub mod description;
pub mod limits;
pub mod time;

pub use basis::Basis;
pub use description::*;
