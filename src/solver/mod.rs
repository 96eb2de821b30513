//! The numerical core: flexible multibody dynamics of geometrically exact beams, rigid bodies and
//! joints. Pure library code: no I/O, no async, no global state; callers own parallelism.

pub mod analysis;
pub mod beam;
pub mod constraint;
pub mod error;
pub mod functions;
pub mod lie;
pub mod model;
pub mod sparse;
pub mod system;
