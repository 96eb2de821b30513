//! Commands of the `flapsweep` binary that need more than a screen: their I/O, progress and
//! reports, over the library's pure parts.

pub mod regress;
pub mod remote;
pub mod worker;
