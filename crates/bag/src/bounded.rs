//! A guard in front of mcap's `MessageStream`. In mcap 0.26 the message
//! stream (its chunk flattener) reads record lengths inside a file without
//! a limit, so one damaged length field makes it allocate what the field
//! says (petabytes) and abort the process. mcap's sans-io reader takes a
//! limit: [`check`] walks the file with it first, so that a damaged length
//! is an error naming the file instead of an abort.

use mcap::McapError;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// The longest record accepted in a file of `len` bytes: a record inside a
/// compressed chunk may be longer than the file, but not by more than this
/// factor (zstd on CDR of joint states compresses about 3x), and 16 MiB is
/// always allowed.
fn record_limit(len: usize) -> usize {
    len.saturating_mul(64).max(16 << 20)
}

/// Walks every record of `bytes`, chunks decompressed, with the length
/// limit. Only a length over the limit is an error here; any other fault
/// (a cut file, a bad CRC) is left for the reader that runs next, which
/// meets it at the same place, so a cut file still yields every record
/// before its cut.
///
/// mcap 0.26 also subtracts a damaged record length from what is left of an
/// uncompressed chunk without checking it (a panic on overflow). The walk
/// meets that record before the stream that runs next would, so a panic of
/// the walk is caught here and reported as a record running past its
/// chunk's end ([`McapError::UnexpectedEoc`]).
pub(crate) fn check(bytes: &[u8], ignore_end_magic: bool) -> Result<(), McapError> {
    std::panic::catch_unwind(|| walk(bytes, ignore_end_magic))
        .unwrap_or(Err(McapError::UnexpectedEoc))
}

fn walk(bytes: &[u8], ignore_end_magic: bool) -> Result<(), McapError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(record_limit(bytes.len()))
            .with_skip_end_magic(ignore_end_magic),
    );
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        let need = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => need,
            Ok(LinearReadEvent::Record { .. }) => continue,
            Err(
                e @ (McapError::RecordTooLarge { .. }
                | McapError::ChunkTooLarge(_)
                | McapError::ChunkBufferTooLarge(_)),
            ) => return Err(e),
            Err(_) => return Ok(()),
        };
        let n = need.min(rest.len());
        reader.insert(n).copy_from_slice(&rest[..n]);
        reader.notify_read(n);
        rest = &rest[n..];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_record_length_is_an_error_not_an_allocation() {
        // Magic, then a record of opcode 0x03 claiming 2^56 bytes.
        let mut bytes = mcap::MAGIC.to_vec();
        bytes.push(0x03);
        bytes.extend_from_slice(&(1u64 << 56).to_le_bytes());
        bytes.extend_from_slice(&[0; 32]);
        assert!(matches!(
            check(&bytes, true),
            Err(McapError::RecordTooLarge { .. })
        ));
        // A plain cut file is not this guard's error.
        assert!(check(&mcap::MAGIC[..4], true).is_ok());
    }
}
