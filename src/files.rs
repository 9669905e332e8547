//! Files written whole or not at all, and files read with bounds.
//!
//! A trace or a report is written to a temporary file beside its target
//! and renamed over the target when complete, so that nothing under the
//! final name is ever half written. The temporary file belongs to a
//! [`Staged`], which removes it on every path that does not end in the
//! rename: a write that fails (a full disk, a file too large), a failed
//! sync or rename, or a writer dropped unfinished.
//!
//! The target is checked before anything is written: renaming over a
//! device, a FIFO or a socket would replace it with a regular file (as
//! root, recording to `/dev/full` would turn the device node into a file),
//! so only a regular file, or nothing, is replaced. A symbolic link to a
//! regular file is followed: the file it names is replaced and the link
//! stays a link, as a shell's `>` would leave it.
//!
//! A file is read only when it is a regular file, and only up to the length
//! it has when opened: a device such as `/dev/zero` never ends, and a FIFO
//! with no writer would block the open forever (the open does not block,
//! and a FIFO is refused). Text that a program may pipe in (an NFF scene
//! from `/dev/stdin` or a FIFO) is read from whatever the path names, but
//! only up to a limit ([`read_bounded`]), so that an endless source is an
//! error rather than a process that grows until it is killed.

use std::fs::{Metadata, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

/// What a file that is not a regular file is, for messages.
fn kind(m: &Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

fn refuse(m: &Metadata, what: &str) -> io::Error {
    let k = kind(m);
    let io_kind = if m.is_dir() {
        io::ErrorKind::IsADirectory
    } else {
        io::ErrorKind::InvalidInput
    };
    if k == "not a regular file" {
        io::Error::new(io_kind, format!("it is not a regular file{what}"))
    } else {
        io::Error::new(io_kind, format!("it is {k}, not a regular file{what}"))
    }
}

/// The file a write to `path` replaces: `path` itself when it does not
/// exist or is a regular file, the regular file a symbolic link at `path`
/// names. Anything else is refused.
pub fn write_target(path: &Path) -> io::Result<PathBuf> {
    let never = " (only a regular file is replaced)";
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(path.to_path_buf()),
        Err(e) => Err(e),
        Ok(m) if m.is_file() => Ok(path.to_path_buf()),
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(real) => match std::fs::metadata(&real) {
                Ok(m) if m.is_file() => Ok(real),
                Ok(m) => Err(refuse(
                    &m,
                    &format!(" (a symbolic link to '{}'{never})", real.display()),
                )),
                Err(e) => Err(e),
            },
            Err(e) if e.kind() == io::ErrorKind::NotFound => Err(io::Error::new(
                io::ErrorKind::NotFound,
                "it is a symbolic link to a file that does not exist",
            )),
            Err(e) => Err(e),
        },
        Ok(m) => Err(refuse(&m, never)),
    }
}

/// A file being written under a temporary name beside its target
/// (`.NAME.tmp.XXXXXX`). [`Staged::commit`] renames it over the target;
/// dropped uncommitted, or when the commit fails, the temporary file is
/// removed.
pub struct Staged {
    file: NamedTempFile,
    target: PathBuf,
}

impl Staged {
    /// Start writing the file that will replace `path` ([`write_target`]).
    pub fn create(path: &Path) -> io::Result<Staged> {
        let target = write_target(path)?;
        let name = target
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "it is not a file path"))?;
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let prefix = format!(".{}.tmp.", name.to_string_lossy());
        // The mode a plain create gives (the umask applies), not the
        // owner-only mode of a temporary file: the file is the user's.
        let file = tempfile::Builder::new()
            .prefix(&prefix)
            .permissions(std::fs::Permissions::from_mode(0o666))
            .tempfile_in(&dir)?;
        Ok(Staged { file, target })
    }

    /// The temporary file's path.
    pub fn temp_path(&self) -> &Path {
        self.file.path()
    }

    /// Flush to the disk and rename over the target. The target is checked
    /// again, in case something other than a regular file took its place
    /// during the write.
    pub fn commit(self) -> io::Result<()> {
        self.file.as_file().sync_all()?;
        let target = write_target(&self.target)?;
        self.file.persist(&target).map(drop).map_err(|e| e.error)
    }
}

impl Write for Staged {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for Staged {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}

/// Write `bytes` to `path` whole or not at all.
pub fn write_whole(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut s = Staged::create(path)?;
    s.write_all(bytes)?;
    s.commit()
}

/// Read the regular file at `path` whole, no more than the length it has
/// when opened. Anything but a regular file (after symbolic links) is
/// refused before it is opened; the open does not block, so that a FIFO
/// put in place meanwhile is still refused, by the check of the open file.
pub fn read_regular(path: &Path) -> io::Result<Vec<u8>> {
    let m = std::fs::metadata(path)?;
    if !m.is_file() {
        return Err(refuse(&m, ""));
    }
    let f = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let m = f.metadata()?;
    if !m.is_file() {
        return Err(refuse(&m, ""));
    }
    let len = usize::try_from(m.len()).map_err(|_| io::Error::from(io::ErrorKind::OutOfMemory))?;
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(len)
        .map_err(|_| io::Error::from(io::ErrorKind::OutOfMemory))?;
    f.take(len as u64).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Read what `path` names (a regular file, a pipe, a device) to its end,
/// or fail once it holds more than `limit` bytes. A regular file longer
/// than that is refused before anything is read, and gets room for its
/// length at once; anything else grows by doubling with what was read
/// (the standard reader's growth, whose failed allocation is an
/// `OutOfMemory` error rather than an abort).
pub fn read_bounded(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let too_long = || {
        io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("it holds more than {limit} bytes, the most that is read from it"),
        )
    };
    let f = std::fs::File::open(path)?;
    let m = f.metadata()?;
    if m.is_file() && m.len() > limit {
        return Err(too_long());
    }
    let cap = limit.saturating_add(1);
    let mut bytes: Vec<u8> = Vec::new();
    if m.is_file() {
        bytes
            .try_reserve_exact(m.len() as usize + 1)
            .map_err(|_| io::Error::from(io::ErrorKind::OutOfMemory))?;
    }
    f.take(cap).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_long());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rsa-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_bounded_read_stops_at_its_limit() {
        let d = dir("bounded");
        let p = d.join("five");
        std::fs::write(&p, b"12345").unwrap();
        assert_eq!(read_bounded(&p, 5).unwrap(), b"12345");
        assert_eq!(
            read_bounded(&p, 4).unwrap_err().kind(),
            io::ErrorKind::FileTooLarge
        );
        let e = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::FileTooLarge);
        assert!(e.to_string().contains("more than 1048576 bytes"), "{e}");
        assert!(read_bounded(Path::new("/dev/null"), 0).unwrap().is_empty());
    }

    #[test]
    fn a_write_replaces_a_regular_file_and_leaves_nothing_else() {
        let d = dir("plain");
        let p = d.join("out.json");
        write_whole(&p, b"one").unwrap();
        write_whole(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(names(&d), ["out.json"]);
    }

    #[test]
    fn a_symbolic_link_is_followed_and_stays_a_link() {
        let d = dir("link");
        let real = d.join("real.json");
        std::fs::write(&real, b"old").unwrap();
        let link = d.join("link.json");
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        write_whole(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        let dangling = d.join("dangling.json");
        std::os::unix::fs::symlink("nowhere", &dangling).unwrap();
        let e = write_whole(&dangling, b"x").unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
        assert_eq!(names(&d), ["dangling.json", "link.json", "real.json"]);
    }

    #[test]
    fn directories_and_special_files_are_never_replaced() {
        let d = dir("special");
        let e = write_whole(&d, b"x").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let e = write_whole(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let fifo = d.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.unwrap().success());
        let e = write_whole(&fifo, b"x").unwrap_err();
        assert!(e.to_string().contains("a FIFO"), "{e}");
        let e = read_regular(&fifo).unwrap_err();
        assert!(e.to_string().contains("a FIFO"), "{e}");
        let e = read_regular(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let e = read_regular(&d).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let sock = d.join("sock");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        let e = write_whole(&sock, b"x").unwrap_err();
        assert!(e.to_string().contains("a socket"), "{e}");
        assert_eq!(names(&d), ["fifo", "sock"]);
    }

    #[test]
    fn a_failed_write_removes_its_temporary_file() {
        let d = dir("failed");
        let p = d.join("t.bin");
        let mut s = Staged::create(&p).unwrap();
        let tmp = s.temp_path().to_path_buf();
        assert!(tmp.exists());
        s.write_all(b"partial").unwrap();
        // The target turns into a directory before the rename.
        std::fs::create_dir(&p).unwrap();
        assert!(s.commit().is_err());
        assert!(!tmp.exists());
        assert_eq!(names(&d), ["t.bin"]);
        assert!(p.is_dir());
    }
}
