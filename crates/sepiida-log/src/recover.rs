//! Turning a log whose writer was killed into a finished one.
//!
//! A killed writer leaves whole chunks and no summary or footer. Streaming readers read it;
//! readers that start from the summary (the Python `mcap` library's default reader, `mcap
//! info`, indexed loaders) do not. [`recover`] copies every record of the readable part —
//! metadata, schemas, channels, messages with their original sequence numbers and times — into
//! a new file and finishes it, so that every reader opens it.

use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};

use mcap::records::{MessageHeader, Record};

use crate::LogEnd;
use crate::LogError;
use crate::reader::scan_data;

/// What [`recover`] copied.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// How the input ended (a killed log: [`LogEnd::Truncated`]).
    pub input_end: LogEnd,
    /// Messages copied.
    pub messages: u64,
    /// Channels copied.
    pub channels: usize,
    /// Metadata records copied.
    pub metadata: usize,
    /// Log time of the first and last message copied (ns), if any.
    pub log_time_ns: Option<(u64, u64)>,
}

/// Copies the readable part of the MCAP log in `bytes` (finished, or cut short by a killed
/// writer) into a finished, indexed MCAP file on `out`, and returns what was copied and the
/// writer. The input is not changed. Stops where [`read_log`](crate::read_log) would: at the
/// first record that is cut short or fails a check.
pub fn recover<W: Write + Seek>(bytes: &[u8], out: W) -> Result<(Recovered, W), LogError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError::NotMcap);
    }
    let options = mcap::WriteOptions::new()
        .compression(None)
        .use_chunks(true)
        .library(format!(
            "sepiida-log/{} recover {}",
            env!("CARGO_PKG_VERSION"),
            mcap::LIBRARY_IDENTIFIER
        ));
    let mut writer = mcap::Writer::with_options(out, options)?;
    // Input schema and channel IDs to the output's.
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut done = Recovered {
        input_end: LogEnd::Complete,
        messages: 0,
        channels: 0,
        metadata: 0,
        log_time_ns: None,
    };
    done.input_end = scan_data(bytes, |record| {
        match record {
            Record::Schema { header, data } => {
                let id = writer.add_schema(&header.name, &header.encoding, &data)?;
                schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                // Schema 0 is "no schema".
                let schema_id = match c.schema_id {
                    0 => 0,
                    id => match schemas.get(&id) {
                        Some(&new) => new,
                        None => {
                            return Ok(Some(LogEnd::Damaged(format!(
                                "channel {} refers to schema {id}, which the log never defined",
                                c.topic
                            ))));
                        }
                    },
                };
                let metadata: BTreeMap<String, String> = c.metadata;
                let id = writer.add_channel(schema_id, &c.topic, &c.message_encoding, &metadata)?;
                if channels.insert(c.id, id).is_none() {
                    done.channels += 1;
                }
            }
            Record::Message { header, data } => {
                let Some(&channel_id) = channels.get(&header.channel_id) else {
                    return Ok(Some(LogEnd::Damaged(format!(
                        "message {} refers to channel {}, which the log never defined",
                        header.sequence, header.channel_id
                    ))));
                };
                writer.write_to_known_channel(
                    &MessageHeader {
                        channel_id,
                        ..header
                    },
                    &data,
                )?;
                done.messages += 1;
                let t = header.log_time;
                done.log_time_ns = Some(
                    done.log_time_ns
                        .map_or((t, t), |(a, b)| (a.min(t), b.max(t))),
                );
            }
            Record::Metadata(m) => {
                writer.write_metadata(&m)?;
                done.metadata += 1;
            }
            _ => {}
        }
        Ok(None)
    })?;
    writer.finish()?;
    let mut out = writer.into_inner();
    out.flush()?;
    Ok((done, out))
}
