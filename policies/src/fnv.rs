//! A stable 64-bit hash for fingerprints of models and catalogs.

/// 64-bit FNV-1a (bytes, or whole 64-bit words): tiny, stable across platforms and
/// releases (unlike `DefaultHasher`).
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds a u64 as one word (FNV-1a over 64-bit words: 8 times fewer steps than
    /// bytes, which matters for a model of 30,000 counts hashed every generation).
    pub fn write_u64(&mut self, value: u64) {
        self.0 ^= value;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }

    /// The hash so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}
