//! Fixed-seed mutation of text and bytes for the stable fuzzing passes (tests/gltf_loading_fuzz.rs,
//! tests/manifest_fuzz.rs): deterministic, so a failure is reproducible from its numbers.

/// xorshift64*: a deterministic stream.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that break assumptions: sizes at and past type limits, negatives, floats that overflow f32
/// or print long, strings with an escape sequence or a bidirectional override.
pub const INTERESTING: [&str; 18] = [
    "0",
    "-1",
    "1",
    "3",
    "255",
    "65536",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e39",
    "-1e39",
    "1e-45",
    "0.5",
    "[]",
    "{}",
    "-1e-300",
    "\"\\u001b[2J\"",
    "\"\\u202e\"",
];

/// One mutation of `input`: byte-level (flip, insert, delete, duplicate a span) or textual (a
/// number replaced by an interesting value, a span of another seed spliced in).
pub fn mutate(input: &[u8], other: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = out.len();
        match rng.below(6) {
            0 if len > 0 => {
                let i = rng.below(len);
                out[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(len + 1);
                out.insert(i, rng.next() as u8);
            }
            2 if len > 1 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                out.drain(i..i + n);
            }
            3 if len > 1 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                let span = out[i..i + n].to_vec();
                let at = rng.below(len + 1);
                out.splice(at..at, span);
            }
            4 => {
                // Replace the digits of a number that starts at or after a random point.
                let from = rng.below(len + 1);
                if let Some(start) = out[from..].iter().position(u8::is_ascii_digit).map(|p| p + from) {
                    let end = out[start..]
                        .iter()
                        .position(|b| !(b.is_ascii_digit() || b".eE+-".contains(b)))
                        .map_or(len, |p| p + start);
                    let value = INTERESTING[rng.below(INTERESTING.len())].as_bytes();
                    out.splice(start..end, value.iter().copied());
                }
            }
            _ if !other.is_empty() => {
                let i = rng.below(other.len());
                let n = 1 + rng.below((other.len() - i).min(256));
                let at = rng.below(len + 1);
                out.splice(at..at, other[i..i + n].iter().copied());
            }
            _ => {}
        }
    }
    out
}
