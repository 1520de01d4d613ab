//! Reading a flight log back, finished or cut short.

use std::collections::{BTreeMap, HashMap};

use mcap::McapError;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::{CLOCK_RECORD_NAME, LogClock, LogError, LogMeta, META_RECORD_NAME};

/// One message of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// The channel's topic.
    pub topic: String,
    /// The MCAP channel ID (unique within this file only).
    pub channel_id: u16,
    /// Per-channel sequence number: 0, 1, 2, … as written.
    pub sequence: u32,
    /// MCAP log time: nanoseconds since the UNIX epoch, as the writer stamped it (see
    /// [`LogClock`]).
    pub log_time_ns: u64,
    /// The time the writer was given: log time less the clock record's offset (ns on the
    /// flight software's clock). Equal to `log_time_ns` in a log without a clock record.
    pub vehicle_time_ns: u64,
    /// The record as JSON. Floats read back bit for bit as written (serde_json is built with
    /// `float_roundtrip`).
    pub value: serde_json::Value,
}

/// One channel of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogChannel {
    /// The MCAP channel ID.
    pub id: u16,
    /// The topic.
    pub topic: String,
    /// Name of the channel's schema; empty if it has none.
    pub schema_name: String,
    /// The channel's JSON Schema, if it has one and it parses.
    pub schema: Option<serde_json::Value>,
    /// Messages read on this channel.
    pub message_count: u64,
}

/// How a log ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogEnd {
    /// Data, summary, footer and end magic all read, CRCs good: the writer finished the log.
    Complete,
    /// The bytes end part way through: the writer was killed, or is still writing. Everything
    /// up to the last whole chunk was read.
    Truncated,
    /// Reading stopped at bytes that fail a check (a CRC, a record that does not parse). The
    /// messages before them are returned; the text says what failed.
    Damaged(String),
}

/// Everything [`read_log`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct LogContents {
    /// The `sepiida.log` metadata record, if the log has one.
    pub meta: Option<LogMeta>,
    /// The `sepiida.clock` metadata record (how log time was stamped), if the log has one.
    pub clock: Option<LogClock>,
    /// Every metadata record (name, map), in file order, the `sepiida.log` one included.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Channels in the order they were first seen.
    pub channels: Vec<LogChannel>,
    /// Messages in file order, which is the order they were written.
    pub messages: Vec<LogMessage>,
    /// Whether the log was finished, and if not, why reading stopped.
    pub end: LogEnd,
}

impl LogContents {
    /// Whether the writer finished the log (footer present, checks good).
    pub fn is_complete(&self) -> bool {
        self.end == LogEnd::Complete
    }

    /// The messages on one topic, in order.
    pub fn topic<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a LogMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == topic)
    }

    fn empty(end: LogEnd) -> Self {
        LogContents {
            meta: None,
            clock: None,
            metadata: Vec::new(),
            channels: Vec::new(),
            messages: Vec::new(),
            end,
        }
    }
}

/// Reads a flight log from its bytes, whether finished or not.
///
/// The file is scanned from the start, record by record, and the summary is never needed: a
/// log whose writer was killed has none. Chunks are checked against their CRC before any of
/// their messages are taken, so a chunk torn by a power cut yields nothing rather than
/// something wrong. Reading stops at the first bytes that are cut short or fail a check, and
/// what was read so far is returned with [`LogContents::end`] saying why.
///
/// Errors are for bytes that are not a flight log: not MCAP at all ([`LogError::NotMcap`]),
/// compressed chunks, non-JSON channels, or a payload that is not JSON. Fewer bytes than the
/// 8-byte MCAP magic, if they are its start, read as an empty truncated log: a process killed
/// straight after creating the file leaves exactly that.
pub fn read_log(bytes: &[u8]) -> Result<LogContents, LogError> {
    if bytes.len() < mcap::MAGIC.len() {
        return if mcap::MAGIC.starts_with(bytes) {
            Ok(LogContents::empty(LogEnd::Truncated))
        } else {
            Err(LogError::NotMcap)
        };
    }
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError::NotMcap);
    }

    let mut contents = LogContents::empty(LogEnd::Complete);
    let mut schemas: HashMap<u16, (String, Vec<u8>)> = HashMap::new();
    // MCAP channel ID to index in `contents.channels`.
    let mut channel_index: HashMap<u16, usize> = HashMap::new();
    contents.end = scan_data(bytes, |record| {
        match record {
            Record::Schema { header, data } => {
                schemas.insert(header.id, (header.name, data.into_owned()));
            }
            Record::Channel(channel) => {
                if channel.message_encoding != "json" {
                    return Err(LogError::UnsupportedEncoding {
                        topic: channel.topic,
                        encoding: channel.message_encoding,
                    });
                }
                if channel_index.contains_key(&channel.id) {
                    return Ok(None);
                }
                let (schema_name, schema) = match schemas.get(&channel.schema_id) {
                    Some((name, data)) => (name.clone(), serde_json::from_slice(data).ok()),
                    None => (String::new(), None),
                };
                channel_index.insert(channel.id, contents.channels.len());
                contents.channels.push(LogChannel {
                    id: channel.id,
                    topic: channel.topic,
                    schema_name,
                    schema,
                    message_count: 0,
                });
            }
            Record::Message { header, data } => {
                let Some(&index) = channel_index.get(&header.channel_id) else {
                    return Ok(Some(LogEnd::Damaged(format!(
                        "message {} refers to channel {}, which the log never defined",
                        header.sequence, header.channel_id
                    ))));
                };
                let channel = &mut contents.channels[index];
                let value =
                    serde_json::from_slice(&data).map_err(|source| LogError::BadPayload {
                        topic: channel.topic.clone(),
                        sequence: header.sequence,
                        source,
                    })?;
                channel.message_count += 1;
                let offset = contents.clock.as_ref().map_or(0, |c| c.offset_ns);
                contents.messages.push(LogMessage {
                    topic: channel.topic.clone(),
                    channel_id: header.channel_id,
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    vehicle_time_ns: header.log_time.saturating_sub(offset),
                    value,
                });
            }
            Record::Metadata(metadata) => {
                if metadata.name == META_RECORD_NAME && contents.meta.is_none() {
                    contents.meta = Some(LogMeta::from_record(&metadata.metadata));
                }
                if metadata.name == CLOCK_RECORD_NAME && contents.clock.is_none() {
                    contents.clock = LogClock::from_record(&metadata.metadata);
                }
                contents.metadata.push((metadata.name, metadata.metadata));
            }
            _ => {}
        }
        Ok(None)
    })?;
    Ok(contents)
}

/// Feeds every record of the data section (what comes before DataEnd: the summary only
/// repeats it) to `visit`, in file order, checking chunk CRCs before their records. Returns
/// how the file ended: complete, cut short, damaged, or whatever `visit` returned to stop early.
/// Errors from `visit`, and compressed chunks this build cannot read, are errors.
pub(crate) fn scan_data(
    bytes: &[u8],
    mut visit: impl FnMut(Record<'_>) -> Result<Option<LogEnd>, LogError>,
) -> Result<LogEnd, LogError> {
    // No record length limit: the reader's buffers only ever hold bytes fed to it, and the
    // feed below never offers more than the file has, so a corrupt length cannot make it
    // allocate. With a limit, a record cut short by truncation would read as "too large"
    // instead of "truncated".
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true),
    );
    let mut in_summary = false;
    let mut rest = bytes;
    Ok(loop {
        let event = match reader.next_event() {
            None => break LogEnd::Complete,
            Some(Ok(event)) => event,
            Some(Err(McapError::UnexpectedEof)) => break LogEnd::Truncated,
            Some(Err(err @ McapError::UnsupportedCompression(_))) => return Err(err.into()),
            Some(Err(err)) => break LogEnd::Damaged(err.to_string()),
        };
        let (opcode, data) = match event {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                // n == 0 tells the reader the file has ended.
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        let record = match mcap::parse_record(opcode, data) {
            Ok(record) => record,
            Err(err) => break LogEnd::Damaged(err.to_string()),
        };
        match record {
            Record::DataEnd(_) => in_summary = true,
            _ if in_summary => {}
            record => {
                if let Some(end) = visit(record)? {
                    break end;
                }
            }
        }
    })
}
