//! A coverage-blind mutator: byte-level mutations for every format, and
//! token-level ones for the text formats, stacked a few at a time on a
//! corpus entry, sometimes spliced with another entry.
//!
//! Without coverage feedback the mutator has to know where readers break:
//! numbers that overflow `f32` but not `f64`, NaN and infinities spelt the
//! ways `str::parse` accepts, counts that do not fit memory, and the
//! keywords of the format swapped for one another. Binary formats get the
//! integers around their size and sign boundaries written over 4 or 8
//! bytes.

/// xorshift64*: small, fast and deterministic for a given seed.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        // splitmix64 of the seed, so that nearby seeds give unrelated streams
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        Rng((z ^ (z >> 31)) | 1)
    }

    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next() >> 11) % n as u64) as usize
    }

    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// How the input of a target is laid out.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Text of tokens: token-level mutations besides the byte-level ones.
    Text,
    /// Bytes only.
    Binary,
}

/// Numbers that break readers: out of `f32`'s range but inside `f64`'s,
/// out of both, NaN and infinities as `str::parse` spells them, negative
/// zero, subnormals, and counts around every integer width.
pub const NASTY_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "+Infinity",
    "1e39",
    "-1e39",
    "3.5e38",
    "1e308",
    "1e309",
    "1e999",
    "-1e999",
    "1e-45",
    "1e-46",
    "4.9e-324",
    "1e-400",
    "-0",
    "-0.0",
    "0",
    "0.0",
    "1",
    "-1",
    "2",
    "3",
    "3.5",
    "127",
    "128",
    "255",
    "256",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "999999999999",
    "-999999999999",
    "1e9",
    "1e12",
    "0x10",
    "1_000",
    ".",
    "-",
    "+",
    "e5",
    "1e",
    "1e+",
    "..1",
    "",
];

/// Integers written over 4 or 8 bytes of a binary input.
const NASTY_INTS: &[u64] = &[
    0,
    1,
    2,
    3,
    0x7f,
    0x80,
    0xff,
    0x100,
    0xffff,
    0x1_0000,
    0x1_0001,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_fffe,
    0xffff_ffff,
    0x1_0000_0000,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
    u64::MAX - 1,
    // f32 NaN, infinity and -0 as bits
    0x7fc0_0000,
    0x7f80_0000,
    0x8000_0000,
];

const JUNK_BYTES: &[u8] = b" \n\t\r#-+.eE0123456789;:,=xp\0\x7f\x80\xff";

/// Mutates corpus entries for one target.
pub struct Mutator {
    pub layout: Layout,
    /// The keywords of the format, swapped in for tokens.
    pub keywords: &'static [&'static str],
    /// Bytes that separate tokens (besides white space).
    pub separators: &'static [u8],
    /// Inputs longer than this are cut back.
    pub max_len: usize,
}

impl Mutator {
    /// A mutant of `corpus[base]`: 1 to 8 stacked mutations, maybe a
    /// splice with another entry.
    pub fn mutate(&self, rng: &mut Rng, corpus: &[Vec<u8>], base: usize) -> Vec<u8> {
        let mut data = corpus[base].clone();
        let n = 1 + rng.below(8).min(rng.below(8));
        for _ in 0..n {
            let r = rng.below(if self.layout == Layout::Text { 20 } else { 13 });
            match r {
                0..=12 => self.byte_mutation(rng, &mut data, corpus),
                _ => self.token_mutation(rng, &mut data, corpus),
            }
        }
        if data.len() > self.max_len {
            data.truncate(self.max_len);
        }
        data
    }

    fn byte_mutation(&self, rng: &mut Rng, data: &mut Vec<u8>, corpus: &[Vec<u8>]) {
        let len = data.len();
        match rng.below(13) {
            // flip a bit
            0 | 1 if len > 0 => {
                let i = rng.below(len);
                data[i] ^= 1 << rng.below(8);
            }
            // a random byte, or one that means something to text readers
            2 if len > 0 => {
                let i = rng.below(len);
                data[i] = rng.next() as u8;
            }
            3 if len > 0 => {
                let i = rng.below(len);
                data[i] = *rng.pick(JUNK_BYTES);
            }
            // insert a few bytes
            4 => {
                let i = rng.below(len + 1);
                let k = 1 + rng.below(4);
                for _ in 0..k {
                    let b = if rng.chance(2) {
                        *rng.pick(JUNK_BYTES)
                    } else {
                        rng.next() as u8
                    };
                    data.insert(i, b);
                }
            }
            // delete a range
            5 | 6 if len > 0 => {
                let i = rng.below(len);
                let most = if rng.chance(4) { len } else { 16 };
                let k = 1 + rng.below((len - i).min(most));
                data.drain(i..i + k);
            }
            // duplicate a range in place
            7 if len > 0 => {
                let i = rng.below(len);
                let k = 1 + rng.below((len - i).min(64));
                let chunk: Vec<u8> = data[i..i + k].to_vec();
                let at = rng.below(data.len() + 1);
                data.splice(at..at, chunk);
            }
            // an integer of a nasty value over 4 or 8 bytes
            8 | 9 if len >= 4 => {
                let v = *rng.pick(NASTY_INTS);
                let v = if rng.chance(4) {
                    v.wrapping_add(rng.below(5) as u64).wrapping_sub(2)
                } else {
                    v
                };
                let w = if len >= 8 && rng.chance(2) { 8 } else { 4 };
                let i = rng.below(len - w + 1);
                data[i..i + w].copy_from_slice(&v.to_le_bytes()[..w]);
            }
            // truncate
            10 if len > 0 => data.truncate(rng.below(len)),
            // splice: a prefix of this entry and a suffix of another
            11 | 12 if !corpus.is_empty() => {
                let other = rng.pick(corpus);
                let cut = rng.below(data.len() + 1);
                let from = rng.below(other.len() + 1);
                data.truncate(cut);
                data.extend_from_slice(&other[from..]);
            }
            _ => {
                let i = rng.below(len + 1);
                data.insert(i, rng.next() as u8);
            }
        }
    }

    /// Token spans of `data`: maximal runs of bytes that are neither white
    /// space nor a separator.
    fn tokens(&self, data: &[u8]) -> Vec<(usize, usize)> {
        let sep = |b: u8| b.is_ascii_whitespace() || self.separators.contains(&b);
        let mut spans = Vec::new();
        let mut i = 0;
        while i < data.len() {
            if sep(data[i]) {
                i += 1;
                continue;
            }
            let start = i;
            while i < data.len() && !sep(data[i]) {
                i += 1;
            }
            spans.push((start, i));
        }
        spans
    }

    fn token_mutation(&self, rng: &mut Rng, data: &mut Vec<u8>, corpus: &[Vec<u8>]) {
        let spans = self.tokens(data);
        if spans.is_empty() {
            data.extend_from_slice(rng.pick(self.keywords).as_bytes());
            return;
        }
        let (s, e) = *rng.pick(&spans);
        match rng.below(9) {
            // a nasty number for a token (numbers most often)
            0..=2 => {
                let numeric = spans
                    .iter()
                    .filter(|(s, e)| {
                        std::str::from_utf8(&data[*s..*e]).is_ok_and(|t| t.parse::<f64>().is_ok())
                    })
                    .copied()
                    .collect::<Vec<_>>();
                let (s, e) = if numeric.is_empty() {
                    (s, e)
                } else {
                    *rng.pick(&numeric)
                };
                data.splice(s..e, rng.pick(NASTY_NUMBERS).bytes());
            }
            // a keyword for a token
            3 | 4 => {
                data.splice(s..e, rng.pick(self.keywords).bytes());
            }
            // delete a token
            5 => {
                data.drain(s..e);
            }
            // duplicate a token (with a blank)
            6 => {
                let mut t = data[s..e].to_vec();
                t.push(b' ');
                data.splice(s..s, t);
            }
            // swap two tokens
            7 => {
                let (s2, e2) = *rng.pick(&spans);
                if s2 != s {
                    let (a, b) = if s < s2 {
                        ((s, e), (s2, e2))
                    } else {
                        ((s2, e2), (s, e))
                    };
                    let ta = data[a.0..a.1].to_vec();
                    let tb = data[b.0..b.1].to_vec();
                    data.splice(b.0..b.1, ta);
                    data.splice(a.0..a.1, tb);
                }
            }
            // a token of another entry
            _ => {
                let other = rng.pick(corpus);
                let ospans = self.tokens(other);
                if !ospans.is_empty() {
                    let (os, oe) = *rng.pick(&ospans);
                    let t = other[os..oe].to_vec();
                    data.splice(s..e, t);
                }
            }
        }
    }
}

/// Shrinks `input` while `fails` holds: removes chunks of halving size,
/// then tries to simplify single bytes, within a bounded number of tries.
pub fn minimise(input: &[u8], fails: &mut dyn FnMut(&[u8]) -> bool) -> Vec<u8> {
    let mut best = input.to_vec();
    let mut tries = 0usize;
    const MAX_TRIES: usize = 4000;
    let mut chunk = best.len().max(1).next_power_of_two();
    while chunk >= 1 && tries < MAX_TRIES {
        let mut i = 0;
        let mut shrunk = false;
        while i < best.len() && tries < MAX_TRIES {
            let end = (i + chunk).min(best.len());
            let mut cand = best[..i].to_vec();
            cand.extend_from_slice(&best[end..]);
            tries += 1;
            if fails(&cand) {
                best = cand;
                shrunk = true;
            } else {
                i += chunk;
            }
        }
        if !shrunk {
            chunk /= 2;
        }
    }
    best
}

/// `bytes` as a Rust byte-string literal, for failure messages.
pub fn escape(bytes: &[u8]) -> String {
    let mut s = String::from("b\"");
    for &b in bytes {
        s.extend(std::ascii::escape_default(b).map(char::from));
    }
    s.push('"');
    s
}
