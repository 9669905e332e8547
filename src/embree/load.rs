//! The one place in the workspace that opens Debian's Embree 3 and finds
//! its functions: librsa's own binding ([`super::sys::Api`]) and the
//! Embree shim (`rsa_embree3`, whose passthrough and fallback call every
//! `rtc*` function of the real library) both resolve their tables here,
//! from one handle kept open to the end of the process.
//!
//! Keeping it open is what lets a table be plain function pointers with
//! no library beside them: a pointer resolved from the handle stays valid
//! as long as the process runs.

use std::sync::OnceLock;

use libloading::Library;

/// The soname Debian's `libembree3-3` installs.
pub const LIBRARY: &str = "libembree3.so.3";

/// An opened Embree library.
pub struct Embree {
    name: String,
    lib: Library,
}

/// Open `library` (normally [`LIBRARY`], which [`embree`] keeps open for
/// the process), or say why it could not be.
pub fn open(library: &str) -> Result<Embree, String> {
    // SAFETY: loading a shared library runs its initialisers. This is only
    // ever asked for LIBRARY, Debian's Embree, whose initialisers are the
    // usual C++ static constructors (ISA detection, the tasking system's
    // globals) with no preconditions on the caller (and, in a unit test,
    // for a name that does not exist, which loads nothing).
    let lib = unsafe { Library::new(library) }.map_err(|e| e.to_string())?;
    Ok(Embree {
        name: library.to_string(),
        lib,
    })
}

static EMBREE: OnceLock<Embree> = OnceLock::new();

/// Debian's Embree, opened at the first call and kept open to the end of
/// the process. A failure is not remembered: a later call (after
/// `apt-get install libembree-dev`, say) tries again. (A preloaded
/// library's own `rtc*` symbols do not hide the real ones: they are
/// looked up on this handle.)
pub fn embree() -> Result<&'static Embree, String> {
    if let Some(e) = EMBREE.get() {
        return Ok(e);
    }
    let e = open(LIBRARY)?;
    // Two threads may open it at once: the second handle is closed again,
    // which only lowers the library's reference count.
    Ok(EMBREE.get_or_init(|| e))
}

impl Embree {
    /// The function `name` of the library, as a pointer of type `F`.
    ///
    /// # Safety
    /// `F` is a function pointer type with the exact prototype of `name`
    /// in `/usr/include/embree3` (Embree 3.13), and the pointer is used
    /// only while this library is open (for the handle of [`embree`], to
    /// the end of the process).
    pub unsafe fn function<F: Copy>(&self, name: &str) -> Result<F, String> {
        let symbol = format!("{name}\0");
        // SAFETY: the caller's contract: `F` is the symbol's type, and the
        // pointer copied out is used only while the library is open.
        let f = unsafe { self.lib.get::<F>(symbol.as_bytes()) }
            .map_err(|e| format!("{} has no usable {name}: {e}", self.name))?;
        Ok(*f)
    }
}
