//! What both modes share: the ABI, the panic boundary and the handles, the
//! objects behind swap mode's handles (devices, buffers, geometries) with
//! the fallback that makes them in the real library, the table of the
//! real library's functions, the query kinds and the lanes of packets and
//! streams, the answer log, the countdown that draws the timed calls and
//! each thread's counts, and the exit.
//!
//! It imports neither mode: both import it.

pub mod abi;
pub mod answers;
pub mod boundary;
pub mod buffer;
pub mod countdown;
pub mod counts;
pub mod device;
pub mod exit;
pub mod fallback;
pub mod geometry;
pub mod guarded;
pub mod kind;
pub mod lanes;
pub mod mode;
pub mod real;
