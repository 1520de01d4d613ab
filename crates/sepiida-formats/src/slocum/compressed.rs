//! Reading a file's bytes: LZ4-compressed files (`.dcd`, `.ccc`, …) are recognised by their
//! bytes and decompressed.

use std::fs;
use std::path::Path;

use crate::error::{FormatError, Result};

/// The largest decompressed size of one LZ4 frame we accept (real frames decompress to at most
/// 64 KiB; a u16 compressed length cannot expand to more than ~16 MiB).
const MAX_FRAME_BYTES: usize = 1 << 24;

/// Decompresses a chain of `[u16 big-endian length][LZ4 block]` frames.
pub(super) fn decompress_frames(path: &Path, raw: &[u8]) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(raw.len() * 4);
    let mut pos = 0;
    let mut frame = 0usize;
    let mut buf = vec![0u8; 1 << 16];
    while pos < raw.len() {
        let Some(len_bytes) = raw.get(pos..pos + 2) else {
            return Err(FormatError::Truncated {
                path: path.to_path_buf(),
                offset: pos as u64,
                stream: "",
                what: format!("the 2-byte length of compressed frame {frame}"),
            });
        };
        let len = usize::from(u16::from_be_bytes([len_bytes[0], len_bytes[1]]));
        let Some(block) = raw.get(pos + 2..pos + 2 + len) else {
            return Err(FormatError::Truncated {
                path: path.to_path_buf(),
                offset: raw.len() as u64,
                stream: "",
                what: format!(
                    "compressed frame {frame} at byte {pos} declares {len} bytes, {} present",
                    raw.len() - pos - 2
                ),
            });
        };
        // The decompressed size is not stored: grow the buffer until the block fits.
        let n = loop {
            match lz4_flex::block::decompress_into(block, &mut buf) {
                Ok(n) => break n,
                Err(lz4_flex::block::DecompressError::OutputTooSmall { .. })
                    if buf.len() < MAX_FRAME_BYTES =>
                {
                    let bigger = buf.len() * 4;
                    buf.resize(bigger, 0);
                }
                Err(e) => {
                    return Err(FormatError::Corrupt {
                        path: path.to_path_buf(),
                        offset: pos as u64,
                        stream: "",
                        expected: format!("an LZ4 block (compressed frame {frame}, {len} bytes)"),
                        found: format!("undecodable data ({e})"),
                    });
                }
            }
        };
        out.extend_from_slice(&buf[..n]);
        pos += 2 + len;
        frame += 1;
    }
    Ok(out)
}

pub(super) const LABEL: &[u8] = b"dbd_label:";

/// Whether `raw` looks like a compressed file whose text starts with `text`: the first frame's
/// first LZ4 sequence is a run of literals (token high nibble, extended by 255-bytes) that
/// begins with `text`, or with as much of it as the run holds. This tells a compressed Slocum
/// file (even a truncated one) from any other file before decoding.
pub(super) fn first_literals_start_with(raw: &[u8], text: &[u8]) -> bool {
    let Some(&token) = raw.get(2) else {
        return false;
    };
    let mut len = usize::from(token >> 4);
    let mut pos = 3;
    if len == 15 {
        loop {
            let Some(&b) = raw.get(pos) else {
                return false;
            };
            pos += 1;
            len += usize::from(b);
            if b != 255 {
                break;
            }
        }
    }
    let n = len.min(text.len());
    n > 0 && raw.get(pos..pos + n) == Some(&text[..n])
}

/// Reads a file from disk; see [`unpack`].
pub(super) fn load(path: &Path) -> Result<(Vec<u8>, bool)> {
    let raw = fs::read(path).map_err(|source| FormatError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    unpack(path, raw)
}

/// Decompresses the file's bytes if it is a compressed Slocum file (recognised by its bytes:
/// an uncompressed file starts with `dbd_label:`, a compressed one with a frame whose first
/// literals are that label).
pub(super) fn unpack(path: &Path, raw: Vec<u8>) -> Result<(Vec<u8>, bool)> {
    if raw.is_empty() {
        return Err(FormatError::Truncated {
            path: path.to_path_buf(),
            offset: 0,
            stream: "",
            what: "the header (the file is empty)".into(),
        });
    }
    if raw.starts_with(LABEL) {
        return Ok((raw, false));
    }
    if !first_literals_start_with(&raw, LABEL) {
        return Err(FormatError::Corrupt {
            path: path.to_path_buf(),
            offset: 0,
            stream: "",
            expected: "`dbd_label:` (a Slocum binary file) or an LZ4 frame whose text starts with it (a compressed one)".into(),
            found: format!("{:?}", String::from_utf8_lossy(&raw[..raw.len().min(16)])),
        });
    }
    let bytes = decompress_frames(path, &raw)?;
    Ok((bytes, true))
}
