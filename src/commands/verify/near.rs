//! Pairs of 64-bit perceptual hashes within a few bits of each other, found
//! through an index instead of comparing every pair.
//!
//! Pigeonhole: split the 64 bits into `max_bits + 1` blocks; two hashes that
//! differ in at most `max_bits` bits agree exactly on at least one block. So
//! each block of every `a` hash is indexed, each `b` hash looks up its own
//! blocks, and only those candidates are compared. On hashes of distinct
//! images the candidates are few, and the cost is about linear.

use std::collections::HashMap;

/// The bit ranges of the blocks: `parts` near-equal spans covering 0..64.
fn blocks(parts: u32) -> Vec<(u32, u32)> {
    (0..parts)
        .map(|i| (64 * i / parts, 64 * (i + 1) / parts))
        .collect()
}

fn block(h: u64, (lo, hi): (u32, u32)) -> u64 {
    let width = hi - lo;
    let mask = if width >= 64 {
        u64::MAX
    } else {
        (1u64 << width) - 1
    };
    (h >> lo) & mask
}

/// Every `(i, j)` with `(a[i] ^ b[j]).count_ones() <= max_bits`, sorted.
pub(crate) fn near_pairs(a: &[u64], b: &[u64], max_bits: u32) -> Vec<(usize, usize)> {
    let spans = blocks((max_bits + 1).min(64));
    let index: Vec<HashMap<u64, Vec<usize>>> = spans
        .iter()
        .map(|&span| {
            let mut m: HashMap<u64, Vec<usize>> = HashMap::new();
            for (i, &h) in a.iter().enumerate() {
                m.entry(block(h, span)).or_default().push(i);
            }
            m
        })
        .collect();
    let mut out = Vec::new();
    let mut seen = Vec::new();
    for (j, &h) in b.iter().enumerate() {
        seen.clear();
        for (span, m) in spans.iter().zip(&index) {
            if let Some(c) = m.get(&block(h, *span)) {
                seen.extend(
                    c.iter()
                        .copied()
                        .filter(|&i| (a[i] ^ h).count_ones() <= max_bits),
                );
            }
        }
        seen.sort_unstable();
        seen.dedup();
        out.extend(seen.iter().map(|&i| (i, j)));
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(a: &[u64], b: &[u64], max_bits: u32) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                if (x ^ y).count_ones() <= max_bits {
                    v.push((i, j));
                }
            }
        }
        v
    }

    /// splitmix64: a fixed, well-mixed sequence.
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    #[test]
    fn agrees_with_comparing_every_pair() {
        let a: Vec<u64> = (0..400).map(mix).collect();
        let mut b: Vec<u64> = (1000..1300).map(mix).collect();
        // Planted: exact copies, and copies with 1, 2 and 3 bits flipped,
        // the flips spread over every block boundary.
        b[0] = a[5];
        b[1] = a[6] ^ 1;
        b[2] = a[7] ^ (1 << 21 | 1 << 22);
        b[3] = a[8] ^ (1 << 63 | 1);
        b[4] = a[9] ^ (1 | 1 << 30 | 1 << 60);
        b.push(a[5]);
        for bits in [0, 1, 2, 3, 5] {
            let fast = near_pairs(&a, &b, bits);
            assert_eq!(fast, brute(&a, &b, bits), "max_bits {bits}");
        }
        let two = near_pairs(&a, &b, 2);
        for want in [(5, 0), (6, 1), (7, 2), (8, 3), (5, 300)] {
            assert!(two.contains(&want), "{want:?} in {two:?}");
        }
        assert!(!two.contains(&(9, 4)), "3 bits apart is not within 2");
    }

    #[test]
    fn many_equal_hashes_are_all_paired() {
        let a = vec![7u64; 30];
        let b = vec![7u64, 7 ^ 4, 8];
        assert_eq!(near_pairs(&a, &b, 2), brute(&a, &b, 2));
        assert_eq!(near_pairs(&a, &b, 2).len(), 60);
    }
}
