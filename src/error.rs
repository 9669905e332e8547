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
