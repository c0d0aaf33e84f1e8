//! GIF's LZW compression of a frame's palette indices, with a table indexed
//! directly by (code, next index).
//!
//! The `gif` crate compresses through `weezl`, whose dictionary is a tree
//! searched entry by entry; on the frames rprkin writes that was 12 % of a
//! default run's CPU (`docs/benchmarks-history.md`, ninth session). Here
//! the code of "the string of `code`, then index `b`" is one load from a
//! 4096 × 256 table (2 MiB), and a clear code resets only the entries set
//! since the last one. A frame's indices are mostly long runs (the pixels
//! unchanged from the frame before, the background), and LZW walks a run one
//! index at a time through codes that are each one longer; the codes of runs
//! are kept by length, so a run is stepped over at once to the longest
//! known one it holds. The output is the same as walking it.
//!
//! The code widths and the points where the table is cleared are `weezl`
//! 0.1's (as `gif` 0.14 drives it, `Frame::make_lzw_pre_encoded`): widths
//! grow from `min + 1` bits by one each time the next code to assign would
//! not fit, up to 12; when code 4096 would be assigned, a clear code is sent.
//! Codes are packed least significant bit first, as GIF requires. The one
//! difference from `weezl` is a string it leaves out of its table (see
//! [`Lzw::records`]); the tests leave it out too and compare byte for byte.

/// The largest code width GIF allows.
const MAX_BITS: u32 = 12;
/// The number of codes GIF allows.
const MAX_CODES: usize = 1 << MAX_BITS;

/// An LZW compressor for GIF frames; holds its table between frames.
pub(crate) struct Lzw {
    /// `next[code * 256 + b]`: the code of the string of `code` followed by
    /// `b`, or 0 for none (no assigned code is 0: they start at 6).
    next: Vec<u16>,
    /// The slots of `next` set since the last clear.
    used: Vec<u32>,
    /// `runs[b][j]`: the code of `b` repeated `j + 2` times, for every such
    /// run in the table (LZW adds a run one index longer than the longest
    /// known each time it meets a longer one, so the lengths have no gaps).
    runs: Vec<Vec<u16>>,
    /// `run_of[code]`: for a code whose string is one index repeated, that
    /// index and how many times (0 for other codes).
    run_of: Vec<(u8, u16)>,
    /// For the tests: how many strings extend each code, when set to
    /// leave out the 17th as `weezl` does (see [`Lzw::records`]).
    #[cfg(test)]
    weezl_children: Option<Vec<u16>>,
}

/// Codes packed into bytes, least significant bit first.
struct Bits<'a> {
    out: &'a mut Vec<u8>,
    acc: u64,
    count: u32,
}

impl Bits<'_> {
    #[inline(always)]
    fn put(&mut self, code: u16, width: u32) {
        self.acc |= u64::from(code) << self.count;
        self.count += width;
        if self.count >= 32 {
            self.out.extend_from_slice(&(self.acc as u32).to_le_bytes());
            self.acc >>= 32;
            self.count -= 32;
        }
    }

    /// Writes what is left, the last byte padded with zero bits.
    fn finish(self) {
        let bytes = self.count.div_ceil(8) as usize;
        self.out.extend_from_slice(&self.acc.to_le_bytes()[..bytes]);
    }
}

impl Lzw {
    pub(crate) fn new() -> Self {
        Lzw {
            next: vec![0; MAX_CODES * 256],
            used: Vec::with_capacity(MAX_CODES),
            runs: vec![Vec::new(); 256],
            run_of: vec![(0, 0); MAX_CODES + 1],
            #[cfg(test)]
            weezl_children: None,
        }
    }

    fn clear_table(&mut self) {
        for &slot in &self.used {
            self.next[slot as usize] = 0;
        }
        self.used.clear();
        for r in &mut self.runs {
            r.clear();
        }
        #[cfg(test)]
        if let Some(kids) = &mut self.weezl_children {
            kids.fill(0);
        }
    }

    /// Whether the string just assigned a code, `code`'s string and one
    /// more index, goes into the table: always.
    #[cfg(not(test))]
    #[inline(always)]
    fn records(&mut self, _code: u16) -> bool {
        true
    }

    /// In the tests, optionally as `weezl` 0.1.12: it keeps up to 16
    /// strings extending a code in a list, and when a 17th comes it turns
    /// the list into a table without adding that one. Its codes are still
    /// valid (the decoder builds its own table), only sometimes longer; in
    /// that mode the output is `weezl`'s byte for byte, which checks the
    /// code widths and clears here against it.
    #[cfg(test)]
    fn records(&mut self, code: u16) -> bool {
        match &mut self.weezl_children {
            None => true,
            Some(kids) => {
                let k = &mut kids[usize::from(code)];
                *k += 1;
                *k != 17
            }
        }
    }

    /// Appends `data`'s GIF image data to `out`: the minimum code size
    /// byte, then the LZW codes (not yet cut into sub-blocks), as
    /// `gif::Frame::make_lzw_pre_encoded` leaves a frame's buffer. The
    /// minimum code size is the smallest of 2 to 8 that holds every value in
    /// `data`, as there.
    pub(crate) fn encode(&mut self, data: &[u8], out: &mut Vec<u8>) {
        let max = data.iter().copied().max().unwrap_or(0);
        let min_size = (u32::from(max) + 1)
            .max(4)
            .next_power_of_two()
            .trailing_zeros();
        out.push(min_size as u8);
        out.reserve(data.len() / 2);
        let clear = 1u16 << min_size;
        let end = clear + 1;
        let first = usize::from(clear) + 2;
        let mut bits = Bits {
            out,
            acc: 0,
            count: 0,
        };
        let mut width = min_size + 1;
        bits.put(clear, width);
        let Some(&head) = data.first() else {
            bits.put(end, width);
            bits.finish();
            return;
        };
        self.clear_table();
        for b in 0..usize::from(clear) {
            self.run_of[b] = (b as u8, 1);
        }
        let mut assigned = first;
        let mut code = u16::from(head);
        let mut i = 1;
        while i < data.len() {
            let b = data[i];
            // `code` is `b` repeated `k` times and longer runs of `b` are
            // known: step over the indices that repeat it at once, to the
            // longest known run they make, rather than one lookup each.
            let (rb, k) = self.run_of[usize::from(code)];
            if rb == b && k > 0 {
                let known = &self.runs[usize::from(b)];
                let more = known.len() + 1 - usize::from(k);
                if more > 0 {
                    let m = data[i..].iter().take(more).take_while(|&&x| x == b).count();
                    code = known[usize::from(k) + m - 2];
                    i += m;
                    continue;
                }
            }
            i += 1;
            let slot = usize::from(code) * 256 + usize::from(b);
            let found = self.next[slot];
            if found != 0 {
                code = found;
                continue;
            }
            self.run_of[assigned] = (0, 0);
            if self.records(code) {
                self.next[slot] = assigned as u16;
                self.used.push(slot as u32);
                if rb == b && k > 0 {
                    self.runs[usize::from(b)].push(assigned as u16);
                    self.run_of[assigned] = (b, k + 1);
                }
            }
            assigned += 1;
            bits.put(code, width);
            if assigned > 1 << width && width < MAX_BITS {
                width += 1;
            }
            if assigned > MAX_CODES {
                bits.put(clear, width);
                self.clear_table();
                assigned = first;
                width = min_size + 1;
            }
            code = u16::from(b);
        }
        bits.put(code, width);
        // The decoder adds an entry on reading that last code, and widens
        // before reading the end code if that entry fills the width.
        if assigned >= 1 << width && width < MAX_BITS {
            width += 1;
        }
        bits.put(end, width);
        bits.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    /// What `gif` (through `weezl`) makes of `data`.
    fn reference(data: &[u8]) -> Vec<u8> {
        let mut f = gif::Frame {
            buffer: Cow::Borrowed(data),
            ..gif::Frame::default()
        };
        f.make_lzw_pre_encoded();
        f.buffer.into_owned()
    }

    fn decode(encoded: &[u8]) -> Vec<u8> {
        let mut d = weezl::decode::Decoder::new(weezl::BitOrder::Lsb, encoded[0]);
        d.decode(&encoded[1..]).expect("decodes")
    }

    /// A small deterministic generator (SplitMix64), so that failures repeat.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    /// Runs of random length of random values below `alphabet`: from noise
    /// (runs of one) to long runs, as frames' indices are.
    fn sample(rng: &mut Rng, len: usize, alphabet: u64, longest_run: u64) -> Vec<u8> {
        let mut v = Vec::with_capacity(len);
        while v.len() < len {
            let b = (rng.next() % alphabet) as u8;
            let run = 1 + rng.next() % longest_run;
            for _ in 0..run.min((len - v.len()) as u64) {
                v.push(b);
            }
        }
        v
    }

    fn cases() -> Vec<Vec<u8>> {
        let mut rng = Rng(7);
        let mut cases: Vec<Vec<u8>> = vec![
            vec![],
            vec![0],
            vec![255],
            vec![3, 3],
            vec![254; 100_000],
            (0..=255u8).cycle().take(70_000).collect(),
        ];
        for &(alphabet, run) in &[
            (2, 1),
            (4, 3),
            (16, 1),
            (17, 40),
            (128, 1),
            (129, 5),
            (256, 1),
            (256, 300),
        ] {
            for len in [1usize, 2, 5, 255, 256, 4093, 4096, 20_000, 150_000] {
                cases.push(sample(&mut rng, len, alphabet, run));
            }
        }
        cases
    }

    #[test]
    fn leaving_out_what_weezl_leaves_out_the_codes_are_weezls_byte_for_byte() {
        let mut lzw = Lzw::new();
        lzw.weezl_children = Some(vec![0; MAX_CODES + 1]);
        let mut out = Vec::new();
        for (k, data) in cases().iter().enumerate() {
            out.clear();
            lzw.encode(data, &mut out);
            let want = reference(data);
            let first = out.iter().zip(&want).position(|(a, b)| a != b);
            assert!(
                first.is_none() && out.len() == want.len(),
                "case {k} (length {}): {} bytes against {}, first difference at {first:?}",
                data.len(),
                out.len(),
                want.len()
            );
        }
    }

    #[test]
    fn the_codes_decode_to_the_input_and_on_these_inputs_are_no_longer_than_weezls() {
        let mut lzw = Lzw::new();
        let mut out = Vec::new();
        let mut shorter = 0;
        for (k, data) in cases().iter().enumerate() {
            out.clear();
            lzw.encode(data, &mut out);
            assert_eq!(&decode(&out), data, "case {k}");
            let want = reference(data);
            assert_eq!(out[0], want[0], "case {k}: the minimum code size");
            assert!(out.len() <= want.len(), "case {k}");
            shorter += usize::from(out.len() < want.len());
        }
        // Some inputs do extend a code by a 17th string.
        assert!(shorter > 0);
    }

    #[test]
    fn the_table_is_left_clean_for_the_next_frame() {
        // The same frame after a different one encodes as it does alone.
        let mut rng = Rng(11);
        let a = sample(&mut rng, 50_000, 256, 4);
        let b = sample(&mut rng, 50_000, 200, 9);
        let (mut alone, mut after) = (Vec::new(), Vec::new());
        Lzw::new().encode(&b, &mut alone);
        let mut lzw = Lzw::new();
        lzw.encode(&a, &mut Vec::new());
        lzw.encode(&b, &mut after);
        assert_eq!(after, alone);
    }
}
