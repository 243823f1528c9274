//! LZF compression (the format of liblzf, used by PCL's `binary_compressed` PCD data).
//!
//! A stream is a sequence of chunks. A control byte `c < 32` is followed by `c + 1` literal
//! bytes. Otherwise `len = c >> 5` (with `len == 7` extended by the next byte) and the offset
//! high bits are `c & 0x1f`, followed by the offset low byte: copy `len + 2` bytes starting
//! `offset + 1` bytes back in the output (the regions may overlap).

/// Maximum back-reference distance (13 offset bits).
const MAX_OFF: usize = 1 << 13;
/// Longest back-reference: 2 + 7 + 255 bytes.
const MAX_REF: usize = 2 + 7 + 255;
/// Longest literal run.
const MAX_LIT: usize = 32;
const HASH_BITS: u32 = 14;

/// Decompresses `input` into exactly `expected_len` bytes.
///
/// Returns a message describing the defect when the stream is malformed, overruns or
/// underruns `expected_len`; never panics.
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, String> {
    let mut out: Vec<u8> = Vec::with_capacity(expected_len);
    let mut ip = 0usize;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let run = ctrl + 1;
            let end = ip
                .checked_add(run)
                .filter(|&e| e <= input.len())
                .ok_or_else(|| format!("literal run at byte {} runs past the input", ip - 1))?;
            if out.len() + run > expected_len {
                return Err(format!(
                    "output exceeds the declared {expected_len} bytes at input byte {}",
                    ip - 1
                ));
            }
            out.extend_from_slice(&input[ip..end]);
            ip = end;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                let extra = *input
                    .get(ip)
                    .ok_or_else(|| "back-reference length byte missing".to_string())?;
                len += extra as usize;
                ip += 1;
            }
            let low = *input
                .get(ip)
                .ok_or_else(|| "back-reference offset byte missing".to_string())?;
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + low as usize + 1;
            if back > out.len() {
                return Err(format!(
                    "back-reference {back} bytes back at output byte {} points before the start",
                    out.len()
                ));
            }
            let len = len + 2;
            if out.len() + len > expected_len {
                return Err(format!(
                    "output exceeds the declared {expected_len} bytes at input byte {ip}"
                ));
            }
            let start = out.len() - back;
            for k in 0..len {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected_len {
        return Err(format!(
            "decompressed to {} bytes, header declares {expected_len}",
            out.len()
        ));
    }
    Ok(out)
}

fn hash3(b: &[u8]) -> usize {
    let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
    (v.wrapping_mul(2_654_435_761) >> (32 - HASH_BITS)) as usize
}

fn flush_literals(out: &mut Vec<u8>, lit: &[u8]) {
    for chunk in lit.chunks(MAX_LIT) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
}

/// Compresses `input` into an LZF stream (greedy, one hash probe per position).
pub fn compress(input: &[u8]) -> Vec<u8> {
    let n = input.len();
    let mut out = Vec::with_capacity(n / 2 + 16);
    let mut table = vec![usize::MAX; 1 << HASH_BITS];
    let mut i = 0usize;
    let mut lit_start = 0usize;
    while i + 2 < n {
        let h = hash3(&input[i..]);
        let cand = table[h];
        table[h] = i;
        if cand != usize::MAX && i - cand <= MAX_OFF && input[cand..cand + 3] == input[i..i + 3] {
            let max = (n - i).min(MAX_REF);
            let mut len = 3;
            while len < max && input[cand + len] == input[i + len] {
                len += 1;
            }
            flush_literals(&mut out, &input[lit_start..i]);
            let off = i - cand - 1;
            let l = len - 2;
            if l < 7 {
                out.push(((l as u8) << 5) | (off >> 8) as u8);
            } else {
                out.push((7u8 << 5) | (off >> 8) as u8);
                out.push((l - 7) as u8);
            }
            out.push((off & 0xff) as u8);
            // Index a couple of positions inside the match so later repeats are found.
            let end = i + len;
            let mut k = i + 1;
            while k < end && k + 2 < n && k < i + 3 {
                table[hash3(&input[k..])] = k;
                k += 1;
            }
            i = end;
            lit_start = i;
        } else {
            i += 1;
        }
    }
    flush_literals(&mut out, &input[lit_start..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_varied_inputs() {
        let mut inputs: Vec<Vec<u8>> = vec![vec![], vec![7], vec![1, 2], vec![0; 10_000]];
        inputs.push((0..5000u32).map(|i| (i * 7 % 251) as u8).collect());
        inputs.push(
            (0..5000u32)
                .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
                .collect(),
        );
        inputs.push(
            (0..20_000u32)
                .flat_map(|i| (i as f32 * 0.01).to_le_bytes())
                .collect(),
        );
        for inp in inputs {
            let c = compress(&inp);
            let d = decompress(&c, inp.len()).unwrap();
            assert_eq!(d, inp);
        }
    }

    #[test]
    fn repetitive_data_compresses() {
        let inp = vec![42u8; 100_000];
        assert!(compress(&inp).len() < 2_000);
    }

    #[test]
    fn malformed_streams_are_errors() {
        assert!(decompress(&[5, 1, 2], 6).is_err()); // literal run past end
        assert!(decompress(&[0x20, 0x00], 3).is_err()); // reference before start
        assert!(decompress(&[0, 1], 2).is_err()); // too short
        assert!(decompress(&[1, 1, 2], 1).is_err()); // too long
        assert!(decompress(&[0, 1, 0xe0], 10).is_err()); // truncated long reference
    }
}
