//! Errors with the status codes of the C ABI, so that the skin only forwards.

use std::fmt;

/// The `rsa_status` codes of API.md, in their ABI order.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok = 0,
    ErrNull,
    ErrInvalidArgument,
    ErrUnknownAccel,
    ErrIo,
    ErrParse,
    ErrTraceMismatch,
    ErrState,
    ErrNoMemory,
    ErrUnavailable,
    ErrInternal,
}

/// A failure with the status it maps to and a message that names the value
/// that was wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    pub status: Status,
    pub message: String,
}

impl Error {
    pub fn new(status: Status, message: impl Into<String>) -> Self {
        Error {
            status,
            message: message.into(),
        }
    }
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(Status::ErrInvalidArgument, message)
    }
    pub fn null(message: impl Into<String>) -> Self {
        Self::new(Status::ErrNull, message)
    }
    /// The same error with `context: ` in front of its message.
    pub fn context(mut self, context: &str) -> Self {
        self.message = format!("{context}: {}", self.message);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// The error of an allocation of `n` elements of `T` for `what` that the
/// allocator refused.
pub fn no_memory<T>(n: usize, what: &str) -> Error {
    Error::new(
        Status::ErrNoMemory,
        format!(
            "cannot allocate {} bytes for {what} ({n} of {} bytes)",
            n.saturating_mul(std::mem::size_of::<T>()),
            std::mem::size_of::<T>()
        ),
    )
}

/// A vector with room for exactly `n` elements, or `ErrNoMemory` naming
/// `what`. Every allocation in proportion to the input goes through this
/// or [`try_reserve`]: the standard allocation calls abort the process
/// when memory runs out, and no entry point of the library may abort.
pub fn try_vec<T>(n: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| no_memory::<T>(n, what))?;
    Ok(v)
}

/// Room in `v` for `additional` more elements (growing by the usual
/// doubling when that fits, else exactly), or `ErrNoMemory` naming `what`.
pub fn try_reserve<T>(v: &mut Vec<T>, additional: usize, what: &str) -> Result<()> {
    if v.try_reserve(additional).is_ok() {
        return Ok(());
    }
    v.try_reserve_exact(additional)
        .map_err(|_| no_memory::<T>(v.len().saturating_add(additional), what))
}
