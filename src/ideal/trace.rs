//! The trace file: the answers of a record run (the paper's array A_S),
//! one entry per query, each with the fingerprint of its query.
//!
//! Layout (little-endian), format version 1 (read, no longer written):
//!
//! ```text
//! header   "RSATRACE"  version u32  flags u32  scene_hash u64  n_obj u64
//!          queries u64  blocks u32  block_entries u32  accel_len u32
//!          accel (UTF-8, accel_len bytes)  header_sum u64
//! block    "BLK1"  count u32  count x (fingerprint u64, id u32, t f32)
//!          block_sum u64
//! trailer  "END1"  queries u64  chain u64
//! ```
//!
//! Format version 2 is version 1 with `extra u32` after `block_entries`
//! in the header and `extra` more bytes after each entry's `t`: the
//! answer as the RSA gave it when an id and a distance are not enough to
//! give it back (the Embree 3 shim's passthrough mode records Embree's
//! whole hit record, so that a replayed program sees the same bits).
//!
//! Format version 3, the one written, is version 2 with `threads u32`
//! after `extra` (which may be 0): how many threads asked the queries
//! recorded. Threads interleave their queries differently in every run,
//! so a trace recorded by more than one is replayed by fingerprint,
//! never in order. A reader of versions 1 and 2 refuses a version 3
//! trace by its version rather than replaying it in the wrong order;
//! all three versions are read here (a version 1 or 2 trace does not
//! know its threads: 0).
//!
//! `header_sum` is the XXH3 of the header bytes before it, `block_sum` the
//! XXH3 of the block's count and entries, and `chain` the XXH3 of all the
//! block sums in order: a truncated or corrupted file is detected wherever
//! it was cut or changed. `id` is the object answered (`RSA_NO_HIT` for a
//! miss; for an any-hit query, an object that blocks the ray) and `t` its
//! distance (NaN when unknown), which lets verify tell a tie (another
//! object at the same distance) from a difference.
//!
//! A trace is written by blocks to a temporary name beside the final one,
//! and the header (with the query count and the complete flag) rewritten
//! and the file renamed only when the trace is closed: a file with the
//! final name is always complete, and a trace that fails leaves no file
//! at all ([`crate::files`]). It is read whole, before the timed phase,
//! and only from a regular file.

use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use xxhash_rust::xxh3::{xxh3_64, Xxh3};

use crate::error::{try_vec, Error, Result, Status};
use crate::files::Staged;
use crate::geometry::NO_HIT;

/// The version of the format this library writes (and reads).
pub const FORMAT_VERSION: u32 = 3;
/// The version of an older trace with extra bytes per entry (read).
pub const FORMAT_VERSION_EXTRA: u32 = 2;
/// The version of an older trace without extra bytes (read).
pub const FORMAT_VERSION_PLAIN: u32 = 1;
/// At most this many extra bytes per entry.
pub const MAX_EXTRA: u32 = 256;

const MAGIC: &[u8; 8] = b"RSATRACE";
const BLOCK: &[u8; 4] = b"BLK1";
const END: &[u8; 4] = b"END1";
const FLAG_COMPLETE: u32 = 1;
/// Entries per block when writing.
pub const BLOCK_ENTRIES: u32 = 1 << 16;
const ENTRY_BYTES: usize = 16;

/// One recorded answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// Fingerprint of the query ([`super::fingerprint`]).
    pub fp: u64,
    /// The object answered, or `NO_HIT`.
    pub id: u32,
    /// Its distance (NaN when not known).
    pub t: f32,
}

/// What a trace says of itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    pub version: u32,
    /// [`crate::scene::Scene::hash`] of the scene recorded on (0 for a
    /// probe, which has no scene).
    pub scene_hash: u64,
    /// Objects in that scene.
    pub n_obj: u64,
    /// Queries recorded.
    pub queries: u64,
    /// The RSA that answered, with its options.
    pub accel: String,
    /// Extra bytes after each entry (0 in a version 1 trace).
    pub extra: u32,
    /// Threads that asked the queries recorded (0: not known, in a trace
    /// of version 1 or 2).
    pub threads: u32,
}

impl Header {
    fn encode(&self, complete: bool, blocks: u32) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + self.accel.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        let flags = if complete { FLAG_COMPLETE } else { 0 };
        b.extend_from_slice(&flags.to_le_bytes());
        b.extend_from_slice(&self.scene_hash.to_le_bytes());
        b.extend_from_slice(&self.n_obj.to_le_bytes());
        b.extend_from_slice(&self.queries.to_le_bytes());
        b.extend_from_slice(&blocks.to_le_bytes());
        b.extend_from_slice(&BLOCK_ENTRIES.to_le_bytes());
        b.extend_from_slice(&self.extra.to_le_bytes());
        b.extend_from_slice(&self.threads.to_le_bytes());
        b.extend_from_slice(&(self.accel.len() as u32).to_le_bytes());
        b.extend_from_slice(self.accel.as_bytes());
        let sum = xxh3_64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }
}

fn io_error(path: &Path, what: &str, e: std::io::Error) -> Error {
    Error::new(
        Status::ErrIo,
        format!("cannot {what} trace '{}': {e}", path.display()),
    )
}

/// A trace being written. Nothing appears under the final name until
/// [`TraceWriter::finish`]; dropped unfinished, or when finishing fails,
/// the temporary file is removed.
pub struct TraceWriter {
    path: PathBuf,
    file: Option<BufWriter<Staged>>,
    header: Header,
    blocks: u32,
    chain: Xxh3,
}

impl TraceWriter {
    /// Start a trace at `path` (written to a temporary name beside it).
    /// A `path` that exists and is not a regular file (a device, a FIFO,
    /// a directory) is refused, before anything is written.
    pub fn create(path: &Path, header: Header) -> Result<TraceWriter> {
        if header.extra > MAX_EXTRA {
            return Err(Error::invalid(format!(
                "trace '{}': {} extra bytes per entry (at most {MAX_EXTRA})",
                path.display(),
                header.extra
            )));
        }
        let file = Staged::create(path).map_err(|e| io_error(path, "create", e))?;
        let mut w = TraceWriter {
            path: path.to_path_buf(),
            file: Some(BufWriter::with_capacity(1 << 20, file)),
            header: Header {
                queries: 0,
                ..header
            },
            blocks: 0,
            chain: Xxh3::new(),
        };
        let bytes = w.header.encode(false, 0);
        w.write(&bytes)?;
        Ok(w)
    }

    /// The final path of the trace.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Queries written so far.
    pub fn queries(&self) -> u64 {
        self.header.queries
    }

    /// Note how many threads asked the queries (written by
    /// [`TraceWriter::finish`]).
    pub fn set_threads(&mut self, threads: u32) {
        self.header.threads = threads;
    }

    fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let path = &self.path;
        match &mut self.file {
            Some(f) => f.write_all(bytes).map_err(|e| io_error(path, "write", e)),
            None => Err(Error::new(
                Status::ErrState,
                format!("trace '{}' is already closed", path.display()),
            )),
        }
    }

    /// Append a block of entries (at most [`BLOCK_ENTRIES`]; longer slices
    /// are split), in a trace without extra bytes.
    pub fn write_block(&mut self, entries: &[Entry]) -> Result<()> {
        self.write_block_extra(entries, &[])
    }

    /// Append a block of entries with their extra bytes (`extra` holds
    /// the header's `extra` bytes for each entry, in order).
    pub fn write_block_extra(&mut self, entries: &[Entry], extra: &[u8]) -> Result<()> {
        let x = self.header.extra as usize;
        if extra.len() != entries.len() * x {
            return Err(Error::new(
                Status::ErrState,
                format!(
                    "trace '{}': {} extra bytes for {} entries of {x}",
                    self.path.display(),
                    extra.len(),
                    entries.len()
                ),
            ));
        }
        for (n, chunk) in entries.chunks(BLOCK_ENTRIES as usize).enumerate() {
            let first = n * BLOCK_ENTRIES as usize;
            let mut body = Vec::with_capacity(4 + chunk.len() * (ENTRY_BYTES + x));
            body.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
            for (i, e) in chunk.iter().enumerate() {
                body.extend_from_slice(&e.fp.to_le_bytes());
                body.extend_from_slice(&e.id.to_le_bytes());
                body.extend_from_slice(&e.t.to_bits().to_le_bytes());
                body.extend_from_slice(&extra[(first + i) * x..(first + i + 1) * x]);
            }
            let sum = xxh3_64(&body);
            self.write(BLOCK)?;
            self.write(&body)?;
            self.write(&sum.to_le_bytes())?;
            self.chain.update(&sum.to_le_bytes());
            self.blocks += 1;
            self.header.queries += chunk.len() as u64;
        }
        Ok(())
    }

    /// Write the trailer and the final header, and rename the file to its
    /// final name. Returns the number of queries written. On failure the
    /// temporary file is gone and nothing is under the final name.
    pub fn finish(mut self) -> Result<u64> {
        let mut trailer = Vec::with_capacity(20);
        trailer.extend_from_slice(END);
        trailer.extend_from_slice(&self.header.queries.to_le_bytes());
        trailer.extend_from_slice(&self.chain.digest().to_le_bytes());
        self.write(&trailer)?;
        let header = self.header.encode(true, self.blocks);
        let path = self.path.clone();
        let file = self.file.take().expect("finish runs once");
        let mut f = file
            .into_inner()
            .map_err(|e| io_error(&path, "write", e.into_error()))?;
        f.seek(SeekFrom::Start(0))
            .and_then(|_| f.write_all(&header))
            .map_err(|e| io_error(&path, "write", e))?;
        f.commit().map_err(|e| io_error(&path, "close", e))?;
        Ok(self.header.queries)
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        // What is buffered is dropped unwritten: the temporary file goes
        // with the `Staged` it belongs to.
        if let Some(f) = self.file.take() {
            drop(f.into_parts());
        }
    }
}

/// A whole trace in memory, as the replay uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub header: Header,
    pub fps: Vec<u64>,
    pub ids: Vec<u32>,
    pub ts: Vec<f32>,
    /// `header.extra` bytes for each entry, in order (empty in a version 1
    /// trace).
    pub extra: Vec<u8>,
}

/// Reads little-endian fields off a byte slice, with the file's name for
/// messages.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    path: &'a str,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.bytes.len() - self.at < n {
            return Err(Error::new(
                Status::ErrParse,
                format!(
                    "trace '{}' is truncated: it ends at byte {} inside {what}",
                    self.path,
                    self.bytes.len()
                ),
            ));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
}

fn corrupt(path: &str, what: String) -> Error {
    Error::new(
        Status::ErrParse,
        format!("trace '{path}' is corrupted: {what}"),
    )
}

impl Trace {
    /// Read and check the whole trace at `path`, which must be a regular
    /// file (a device or a FIFO is refused before it is read).
    pub fn read(path: &Path) -> Result<Trace> {
        // A trace is as large as the run that recorded it: its buffer is
        // reserved fallibly, so that one too large is an error.
        let bytes = crate::files::read_regular(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::OutOfMemory {
                Error::new(
                    Status::ErrNoMemory,
                    format!("out of memory reading the trace '{}'", path.display()),
                )
            } else {
                io_error(path, "read", e)
            }
        })?;
        Trace::parse(&bytes, &path.display().to_string())
    }

    /// Parse a whole trace file; `path` names it in messages.
    pub fn parse(bytes: &[u8], path: &str) -> Result<Trace> {
        let mut r = Reader { bytes, at: 0, path };
        let magic = r.take(8, "the header")?;
        if magic != MAGIC {
            return Err(Error::new(
                Status::ErrParse,
                format!("'{path}' is not a trace file (it does not start with RSATRACE)"),
            ));
        }
        let version = r.u32("the header")?;
        if !(FORMAT_VERSION_PLAIN..=FORMAT_VERSION).contains(&version) {
            return Err(Error::new(
                Status::ErrParse,
                format!(
                    "trace '{path}' has format version {version}; this library reads versions {FORMAT_VERSION_PLAIN} to {FORMAT_VERSION}"
                ),
            ));
        }
        let flags = r.u32("the header")?;
        let scene_hash = r.u64("the header")?;
        let n_obj = r.u64("the header")?;
        let queries = r.u64("the header")?;
        let blocks = r.u32("the header")?;
        let block_entries = r.u32("the header")?;
        let extra = if version >= FORMAT_VERSION_EXTRA {
            r.u32("the header")?
        } else {
            0
        };
        let threads = if version >= FORMAT_VERSION {
            r.u32("the header")?
        } else {
            0
        };
        let accel_len = r.u32("the header")? as usize;
        if accel_len > 1 << 16 {
            return Err(corrupt(path, format!("accel name of {accel_len} bytes")));
        }
        let accel = r.take(accel_len, "the header")?;
        let header_end = r.at;
        let header_sum = r.u64("the header")?;
        if xxh3_64(&bytes[..header_end]) != header_sum {
            return Err(corrupt(path, "the header's checksum does not match".into()));
        }
        if flags & FLAG_COMPLETE == 0 {
            return Err(Error::new(
                Status::ErrParse,
                format!("trace '{path}' is incomplete (its recording was never closed)"),
            ));
        }
        let accel = String::from_utf8(accel.to_vec())
            .map_err(|_| corrupt(path, "the accel name is not UTF-8".into()))?;
        if extra > MAX_EXTRA || (version == FORMAT_VERSION_EXTRA && extra == 0) {
            return Err(corrupt(path, format!("{extra} extra bytes per entry")));
        }
        let header = Header {
            version,
            scene_hash,
            n_obj,
            queries,
            accel,
            extra,
            threads,
        };
        let x = extra as usize;
        let entry_bytes = ENTRY_BYTES + x;
        // The header's counts are checksummed, but a lie in a consistent
        // header must not allocate without bound: the file's size decides.
        let room = (bytes.len() - r.at) / entry_bytes;
        if queries as usize > room {
            return Err(Error::new(
                Status::ErrParse,
                format!(
                    "trace '{path}' is truncated: its header records {queries} queries, the file holds at most {room}"
                ),
            ));
        }
        let n = queries as usize;
        let (mut fps, mut ids, mut ts) = (
            try_vec(n, "the trace's fingerprints")?,
            try_vec(n, "the trace's answers")?,
            try_vec(n, "the trace's distances")?,
        );
        let mut extras = try_vec(n * x, "the trace's extra bytes")?;
        let mut chain = Xxh3::new();
        for b in 0..blocks {
            let what = format!("block {b} of {blocks}");
            let tag = r.take(4, &what)?;
            if tag != BLOCK {
                return Err(corrupt(path, format!("{what} does not start with BLK1")));
            }
            let start = r.at;
            let count = r.u32(&what)?;
            if count > block_entries || count as usize > n - fps.len() {
                return Err(corrupt(
                    path,
                    format!("{what} claims {count} entries (at most {block_entries} a block, {n} in all)"),
                ));
            }
            let body = r.take(count as usize * entry_bytes, &what)?;
            let sum = r.u64(&what)?;
            if xxh3_64(&bytes[start..start + 4 + body.len()]) != sum {
                return Err(corrupt(
                    path,
                    format!("the checksum of {what} does not match"),
                ));
            }
            chain.update(&sum.to_le_bytes());
            for e in body.chunks_exact(entry_bytes) {
                fps.push(u64::from_le_bytes(e[0..8].try_into().unwrap()));
                ids.push(u32::from_le_bytes(e[8..12].try_into().unwrap()));
                ts.push(f32::from_bits(u32::from_le_bytes(
                    e[12..16].try_into().unwrap(),
                )));
                extras.extend_from_slice(&e[ENTRY_BYTES..]);
            }
        }
        let tag = r.take(4, "the trailer")?;
        if tag != END {
            return Err(corrupt(path, "the trailer does not start with END1".into()));
        }
        let total = r.u64("the trailer")?;
        let sum = r.u64("the trailer")?;
        if total != queries || fps.len() as u64 != queries {
            return Err(corrupt(
                path,
                format!(
                    "the trailer counts {total} queries, the header {queries}, the blocks {}",
                    fps.len()
                ),
            ));
        }
        if sum != chain.digest() {
            return Err(corrupt(
                path,
                "the trailer's checksum does not match".into(),
            ));
        }
        if r.at != bytes.len() {
            return Err(corrupt(
                path,
                format!("{} bytes follow the trailer", bytes.len() - r.at),
            ));
        }
        // A probe's trace knows no scene (n_obj 0).
        if let Some(i) = ids
            .iter()
            .position(|&id| n_obj > 0 && id != NO_HIT && id as u64 >= n_obj)
        {
            return Err(corrupt(
                path,
                format!("query {i} answers object {} of a scene of {n_obj}", ids[i]),
            ));
        }
        Ok(Trace {
            header,
            fps,
            ids,
            ts,
            extra: extras,
        })
    }

    /// The extra bytes of entry `i`.
    pub fn extra_of(&self, i: usize) -> &[u8] {
        let x = self.header.extra as usize;
        &self.extra[i * x..(i + 1) * x]
    }

    pub fn len(&self) -> usize {
        self.fps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.fps.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::FileTypeExt;

    fn header() -> Header {
        Header {
            version: FORMAT_VERSION,
            scene_hash: 0x1234,
            n_obj: 10,
            queries: 0,
            accel: "grid:resolution=1".into(),
            extra: 0,
            threads: 0,
        }
    }

    fn entries(n: usize) -> Vec<Entry> {
        (0..n)
            .map(|i| Entry {
                fp: (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                id: if i % 3 == 0 { NO_HIT } else { (i % 10) as u32 },
                t: i as f32 * 0.5,
            })
            .collect()
    }

    fn write(dir: &Path, name: &str, e: &[Entry]) -> PathBuf {
        let p = dir.join(name);
        let mut w = TraceWriter::create(&p, header()).unwrap();
        let (a, b) = e.split_at(e.len() / 2);
        w.write_block(a).unwrap();
        w.write_block(b).unwrap();
        assert_eq!(w.finish().unwrap(), e.len() as u64);
        p
    }

    fn tmp() -> PathBuf {
        let d = std::env::temp_dir().join(format!("rsa-trace-unit-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn round_trip() {
        let e = entries(1000);
        let p = write(&tmp(), "rt.trace", &e);
        let t = Trace::read(&p).unwrap();
        assert_eq!(t.header.queries, 1000);
        assert_eq!(t.header.accel, "grid:resolution=1");
        assert_eq!(t.len(), 1000);
        for (i, x) in e.iter().enumerate() {
            assert_eq!((t.fps[i], t.ids[i], t.ts[i]), (x.fp, x.id, x.t));
        }
    }

    #[test]
    fn nothing_under_the_final_name_until_finished() {
        let d = tmp();
        let p = d.join("unfinished.trace");
        let _ = std::fs::remove_file(&p);
        let mut w = TraceWriter::create(&p, header()).unwrap();
        w.write_block(&entries(10)).unwrap();
        assert!(!p.exists());
        drop(w);
        assert!(!p.exists());
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains("unfinished"))
            .collect();
        assert!(left.is_empty(), "the temporary file is removed");
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_detected() {
        let p = write(&tmp(), "cut.trace", &entries(40));
        let bytes = std::fs::read(&p).unwrap();
        for cut in 0..bytes.len() {
            let e = Trace::parse(&bytes[..cut], "cut").unwrap_err();
            assert_eq!(e.status, Status::ErrParse, "cut at {cut}: {e}");
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(Trace::parse(&b, "flip").is_err(), "flipped byte {i}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(Trace::parse(&longer, "long").is_err());
    }

    #[test]
    fn extra_bytes_round_trip_as_version_2_and_are_checked() {
        let e = entries(300);
        let extra: Vec<u8> = (0..e.len() * 5).map(|i| (i * 7) as u8).collect();
        let p = tmp().join("extra.trace");
        let mut w = TraceWriter::create(
            &p,
            Header {
                extra: 5,
                ..header()
            },
        )
        .unwrap();
        assert!(w.write_block_extra(&e, &extra[1..]).is_err());
        w.write_block_extra(&e[..100], &extra[..500]).unwrap();
        w.write_block_extra(&e[100..], &extra[500..]).unwrap();
        w.finish().unwrap();
        let t = Trace::read(&p).unwrap();
        assert_eq!(t.header.version, FORMAT_VERSION);
        assert_eq!(t.header.extra, 5);
        assert_eq!(t.ids.len(), 300);
        assert_eq!(t.extra, extra);
        assert_eq!(t.extra_of(7), &extra[35..40]);
        let bytes = std::fs::read(&p).unwrap();
        for i in (0..bytes.len()).step_by(3) {
            let mut b = bytes.clone();
            b[i] ^= 0x04;
            assert!(Trace::parse(&b, "flip").is_err(), "flipped byte {i}");
        }
    }

    /// The bytes of the trace at `p` rewritten with the header of an older
    /// version (1 without extra bytes, 2 with them): the blocks and the
    /// trailer are the same in every version.
    fn as_older(p: &Path) -> Vec<u8> {
        let bytes = std::fs::read(p).unwrap();
        let t = Trace::parse(&bytes, "new").unwrap();
        let h = &t.header;
        let new_len = h.encode(true, 0).len();
        let version = if h.extra > 0 {
            FORMAT_VERSION_EXTRA
        } else {
            FORMAT_VERSION_PLAIN
        };
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&version.to_le_bytes());
        b.extend_from_slice(&bytes[12..48]);
        if h.extra > 0 {
            b.extend_from_slice(&h.extra.to_le_bytes());
        }
        b.extend_from_slice(&(h.accel.len() as u32).to_le_bytes());
        b.extend_from_slice(h.accel.as_bytes());
        let sum = xxh3_64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b.extend_from_slice(&bytes[new_len..]);
        b
    }

    #[test]
    fn threads_are_written_and_older_versions_still_read() {
        let p = tmp().join("threads.trace");
        let mut w = TraceWriter::create(&p, header()).unwrap();
        w.write_block(&entries(50)).unwrap();
        w.set_threads(3);
        w.finish().unwrap();
        let t = Trace::read(&p).unwrap();
        assert_eq!((t.header.version, t.header.threads), (FORMAT_VERSION, 3));

        let old = Trace::parse(&as_older(&p), "v1").unwrap();
        assert_eq!((old.header.version, old.header.threads), (1, 0));
        assert_eq!((old.fps, old.ids), (t.fps, t.ids));

        let p2 = tmp().join("threads-extra.trace");
        let mut w = TraceWriter::create(
            &p2,
            Header {
                extra: 2,
                ..header()
            },
        )
        .unwrap();
        w.write_block_extra(&entries(4), &[1, 2, 3, 4, 5, 6, 7, 8])
            .unwrap();
        w.finish().unwrap();
        let old = Trace::parse(&as_older(&p2), "v2").unwrap();
        assert_eq!((old.header.version, old.header.extra), (2, 2));
        assert_eq!(old.extra, [1, 2, 3, 4, 5, 6, 7, 8]);

        let mut future = std::fs::read(&p).unwrap();
        future[8] = 4;
        let e = Trace::parse(&future, "v4").unwrap_err();
        assert!(e.message.contains("format version 4"), "{e}");
    }

    /// A header that is consistent (its checksum matches) but claims more
    /// queries than the file can hold is refused before anything is
    /// allocated for them.
    #[test]
    fn a_header_claiming_more_than_the_file_holds_is_refused() {
        let h = Header {
            queries: 1_000_000_000_000,
            accel: "bvh".into(),
            ..header()
        };
        let mut bytes = h.encode(true, 1);
        bytes.extend_from_slice(BLOCK);
        bytes.extend_from_slice(&[0; 16]);
        assert!(bytes.len() <= 100, "{}", bytes.len());
        let e = Trace::parse(&bytes, "liar").unwrap_err();
        assert_eq!(e.status, Status::ErrParse);
        assert!(
            e.message
                .contains("records 1000000000000 queries, the file holds at most 1"),
            "{e}"
        );
    }

    #[test]
    fn special_files_are_neither_read_nor_replaced() {
        for dev in ["/dev/zero", "/dev/null", "/dev/full"] {
            let e = Trace::read(Path::new(dev)).unwrap_err();
            assert_eq!(e.status, Status::ErrIo);
            assert!(e.message.contains("character device"), "{e}");
            let e = TraceWriter::create(Path::new(dev), header()).err().unwrap();
            assert!(e.message.contains("character device"), "{e}");
        }
        let d = tmp().join("a-directory.trace");
        std::fs::create_dir_all(&d).unwrap();
        let e = TraceWriter::create(&d, header()).err().unwrap();
        assert!(e.message.contains("a directory"), "{e}");
        assert!(std::fs::metadata("/dev/full")
            .unwrap()
            .file_type()
            .is_char_device());
    }
}
