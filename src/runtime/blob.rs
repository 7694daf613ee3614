//! The binary files btc writes (policies, training checkpoints): a magic line naming the format and
//! its version, a JSON header line, a checksum line, then little-endian f32s. The checksum (FNV-1a,
//! 64 bits) covers the header line and every byte after the checksum line, so a flipped bit, a
//! truncation or an appended byte is refused rather than read as other weights.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// FNV-1a, 64 bits: a stable hash (std's is not stable across releases).
pub fn fnv(bytes: &[u8]) -> u64 {
    fnv_more(0xcbf2_9ce4_8422_2325, bytes)
}

fn fnv_more(h: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(h, |h, b| (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3))
}

const CHECKSUM: &str = "fnv1a64 ";

/// The file's bytes.
pub fn write<'a>(
    magic: &str,
    header: &impl Serialize,
    floats: impl IntoIterator<Item = &'a f32>,
) -> Vec<u8> {
    let head = serde_json::to_string(header).expect("headers serialise");
    let mut payload = Vec::new();
    for v in floats {
        payload.extend_from_slice(&v.to_le_bytes());
    }
    let sum = fnv_more(fnv_more(fnv(head.as_bytes()), b"\n"), &payload);
    let mut out = format!("{magic}\n{head}\n{CHECKSUM}{sum:016x}\n").into_bytes();
    out.extend_from_slice(&payload);
    out
}

/// Reads a file written by [`write`] with this `magic`: its header and floats, every one finite.
/// `older` is what to say of a file of the same kind in another version (its magic line starts
/// like `magic` up to the version).
pub fn read<H: DeserializeOwned>(
    bytes: &[u8],
    magic: &str,
    older: &str,
) -> Result<(H, Vec<f32>), String> {
    let mut parts = bytes.splitn(4, |b| *b == b'\n');
    let first = parts.next().unwrap_or_default();
    if first != magic.as_bytes() {
        let kind = magic.rsplit_once(' ').map_or(magic, |(k, _)| k);
        return Err(if first.starts_with(kind.as_bytes()) {
            format!(
                "`{}` is another version of this format: {older}",
                String::from_utf8_lossy(first)
            )
        } else {
            format!("not a `{kind}` file")
        });
    }
    let (Some(head), Some(sum), Some(payload)) = (parts.next(), parts.next(), parts.next()) else {
        return Err("truncated: the header or checksum line is missing".into());
    };
    let want = std::str::from_utf8(sum)
        .ok()
        .and_then(|s| s.strip_prefix(CHECKSUM))
        .and_then(|h| u64::from_str_radix(h, 16).ok())
        .ok_or("damaged: the checksum line is not one")?;
    let got = fnv_more(fnv_more(fnv(head), b"\n"), payload);
    if got != want {
        return Err(format!(
            "damaged: its checksum is {got:016x}, the file says {want:016x} (a changed, truncated or extended file)"
        ));
    }
    let header: H = serde_json::from_slice(head).map_err(|e| format!("bad header: {e}"))?;
    if payload.len() % 4 != 0 {
        return Err(format!(
            "holds {} bytes of numbers, not a whole number of floats",
            payload.len()
        ));
    }
    let floats: Vec<f32> = payload
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if let Some(i) = floats.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "number {i} is {}: a policy or checkpoint holds finite numbers only",
            floats[i]
        ));
    }
    Ok((header, floats))
}
