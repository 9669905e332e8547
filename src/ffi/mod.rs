//! The C ABI (API.md): handles, status codes, the last error, and a panic
//! boundary at every entry. No algorithm lives here.
