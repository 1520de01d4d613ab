//! The flight-log writer: JSON records into small, promptly flushed MCAP chunks.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{Seek, Write};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use mcap::records::MessageHeader;
use serde::Serialize;

use crate::clock::{LogClock, TimeBase};
use crate::{LogError, LogMeta};

/// Schema given to channels registered with [`FlightLogWriter::channel`]: any JSON object.
/// Foxglove needs a schema only to offer field names ahead of the data; it reads the fields of
/// schemaless-looking JSON messages anyway.
pub const PERMISSIVE_SCHEMA: &str = r#"{"type":"object"}"#;

/// How chunks are compressed.
///
/// The `mcap` crate (0.26) offers zstd and lz4, both as bindings to the C libraries (`zstd-sys`,
/// `lz4-sys`); it has no pure-Rust codec. The default build has neither: chunks are stored
/// uncompressed. The `lz4` and `zstd` features of this crate turn them on, for builds that
/// accept C code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks (the only choice without the `lz4`/`zstd` features).
    #[default]
    None,
    /// LZ4 frames (feature `lz4`, C code).
    #[cfg(feature = "lz4")]
    Lz4,
    /// Zstandard (feature `zstd`, C code).
    #[cfg(feature = "zstd")]
    Zstd,
}

impl Compression {
    fn to_mcap(self) -> Option<mcap::Compression> {
        match self {
            Compression::None => None,
            #[cfg(feature = "lz4")]
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            #[cfg(feature = "zstd")]
            Compression::Zstd => Some(mcap::Compression::Zstd),
        }
    }
}

/// How often and in what units the writer pushes data to the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterOptions {
    /// Log time between flushes, in nanoseconds. After every record whose log time is this far
    /// past the last flush, the open chunk is closed, written and the writer flushed. A killed
    /// process therefore loses at most this much log time. Default 0.5 s: at the 50 Hz control
    /// rate that is some tens of kilobytes per chunk, small enough to lose, large enough that
    /// the chunk index stays short. Zero flushes after every record.
    pub flush_interval_ns: u64,
    /// Largest chunk, in bytes, before it is closed regardless of time. The open chunk lives in
    /// memory until it is closed, so this bounds the writer's memory. Default 1 MiB (the MCAP
    /// library's default), far above one second of flight-software output.
    pub chunk_size: u64,
    /// Chunk compression. Default none (see [`Compression`]).
    pub compression: Compression,
    /// What the times given to `write` count from. Default [`TimeBase::SinceBoot`].
    pub time_base: TimeBase,
    /// For a log opened with [`FlightLogWriter::create_file`]: after a chunk closes, a
    /// background thread puts the file on the disk (`fdatasync`), at most once per this much
    /// wall-clock time; syncs asked for meanwhile are merged into the next. A power cut then
    /// loses at most `flush_interval_ns` of log time (the open chunk) plus what closed since
    /// the last sync began (≤ this interval and one sync's duration, in real time), and the
    /// card sees at most one sync per interval however fast the log is written. Default
    /// 0.25 s: ≤ 0.75 s plus one sync lost, ≤ 4 syncs per second. None: no background syncs
    /// (only [`FlightLogWriter::sync`] and `finish`).
    pub sync_interval: Option<Duration>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            flush_interval_ns: 500_000_000,
            chunk_size: mcap::WriteOptions::DEFAULT_CHUNK_SIZE,
            compression: Compression::None,
            time_base: TimeBase::SinceBoot,
            sync_interval: Some(Duration::from_millis(250)),
        }
    }
}

/// The background `fdatasync` of a log file: asked after each closed chunk, rate-limited.
struct Syncer {
    requests: Option<SyncSender<()>>,
    thread: Option<JoinHandle<()>>,
    counts: Arc<SyncCounts>,
}

impl Syncer {
    fn start(file: File, interval: Duration) -> std::io::Result<Self> {
        // One pending request is enough: a sync that has not started yet covers every chunk
        // closed before it starts.
        let (tx, rx) = sync_channel::<()>(1);
        let counts = Arc::new(SyncCounts::default());
        let shared = counts.clone();
        let thread = std::thread::Builder::new()
            .name("log-fsync".into())
            .spawn(move || Self::run(file, interval, rx, &shared))?;
        Ok(Syncer {
            requests: Some(tx),
            thread: Some(thread),
            counts,
        })
    }

    fn run(file: File, interval: Duration, rx: Receiver<()>, counts: &SyncCounts) {
        let mut last: Option<Instant> = None;
        while rx.recv().is_ok() {
            if let Some(wait) = last.map(|l| interval.saturating_sub(l.elapsed()))
                && !wait.is_zero()
            {
                std::thread::sleep(wait);
            }
            // Requests that came while waiting are covered by this sync.
            while rx.try_recv().is_ok() {}
            // Counted after the drain: a request counted later either found the channel
            // empty (and is the next sync's) or full (and was drained above, or is pending).
            let asked = counts.asked.load(Ordering::SeqCst);
            last = Some(Instant::now());
            match file.sync_data() {
                Ok(()) => {
                    counts.covered.store(asked, Ordering::SeqCst);
                    counts.done.fetch_add(1, Ordering::Relaxed)
                }
                Err(_) => counts.bad.fetch_add(1, Ordering::Relaxed),
            };
        }
    }

    fn request(&self) {
        self.counts.asked.fetch_add(1, Ordering::SeqCst);
        if let Some(tx) = &self.requests {
            // Full: a sync is already pending and will cover this chunk too.
            let _ = tx.try_send(());
        }
    }

    /// Stop the thread after any sync it has started or been asked for.
    fn stop(&mut self) {
        self.requests = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Syncer {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The counters the sync thread keeps, shared with the writer: syncs done and failed, syncs
/// asked for (one per closed chunk), and how many of those the last completed sync covered
/// (every chunk closed before a sync starts is on the disk when it ends).
#[derive(Default)]
struct SyncCounts {
    done: AtomicU64,
    bad: AtomicU64,
    asked: AtomicU64,
    covered: AtomicU64,
}

/// A registered channel (one topic) of a [`FlightLogWriter`]. Only meaningful to the writer that
/// handed it out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId(u16);

#[derive(Debug)]
struct ChannelState {
    mcap_id: u16,
    topic: String,
    next_sequence: u32,
}

/// Writes a flight log: one MCAP file, JSON messages on named channels, flushed at least once
/// per [`WriterOptions::flush_interval_ns`] of log time.
///
/// Call [`finish`](Self::finish) at the end of the flight to write the summary (the index that
/// lets Foxglove seek). Dropping the writer finishes the log too, ignoring errors; only a
/// process that dies without unwinding (SIGKILL, abort, power loss) leaves a log without a
/// summary, and [`read_log`](crate::read_log) reads that one as well.
pub struct FlightLogWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    channels: Vec<ChannelState>,
    options: WriterOptions,
    /// Log time of the newest record written, and of the newest one already flushed.
    newest_ns: Option<u64>,
    flushed_ns: Option<u64>,
    /// Reused for every record, so a write allocates nothing once it has grown.
    payload: Vec<u8>,
    /// How the times given to `write` become log times.
    clock: LogClock,
    /// A second handle on the log file for `sync`, when the writer opened the file itself: the
    /// MCAP writer owns the first and offers no way to borrow it.
    sync_handle: Option<File>,
    /// The background syncs, for a file opened by the writer with a `sync_interval`.
    syncer: Option<Syncer>,
}

impl<W: Write + Seek> FlightLogWriter<W> {
    /// Starts a log on `writer` with the default [`WriterOptions`] and writes `meta` as the
    /// `sepiida.log` metadata record.
    pub fn create(writer: W, meta: &LogMeta) -> Result<Self, LogError> {
        Self::create_with_options(writer, meta, WriterOptions::default())
    }

    /// Starts a log on `writer` with the given options.
    ///
    /// `writer` may be a plain [`File`]: the open chunk is buffered in memory and reaches the
    /// file in one write when it closes, so a `BufWriter` adds nothing but a second copy.
    pub fn create_with_options(
        writer: W,
        meta: &LogMeta,
        options: WriterOptions,
    ) -> Result<Self, LogError> {
        let metadata = meta.to_record()?;
        let clock = LogClock::now(options.time_base);
        let mcap_options = mcap::WriteOptions::new()
            // None by default: the mcap crate's zstd and lz4 are C code (see `Compression`).
            .compression(options.compression.to_mcap())
            .use_chunks(true)
            .chunk_size(Some(options.chunk_size))
            // Despite its name this only makes the writer assemble each chunk in memory and
            // write it whole, instead of writing a placeholder chunk header, the records, and
            // seeking back to patch the header when the chunk closes. With the placeholder, a
            // killed process leaves a chunk whose length field is 2^64-1, and every reader
            // stops there. The writer still seeks (to learn its position), hence Write + Seek.
            .disable_seeking(true)
            .library(format!(
                "sepiida-log/{} {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let mut mcap = mcap::Writer::with_options(writer, mcap_options)?;
        mcap.write_metadata(&metadata)?;
        mcap.write_metadata(&clock.to_record())?;
        // A log that already names its vehicle is listable even if the process dies in its
        // first second.
        mcap.flush()?;
        Ok(FlightLogWriter {
            mcap,
            channels: Vec::new(),
            options,
            newest_ns: None,
            flushed_ns: None,
            payload: Vec::with_capacity(1024),
            clock,
            sync_handle: None,
            syncer: None,
        })
    }

    /// How this log's times are stamped (also in its `sepiida.clock` metadata record).
    pub fn clock(&self) -> &LogClock {
        &self.clock
    }

    /// Registers a JSON channel for `topic` whose schema is the JSON Schema (2020-12) of `T`,
    /// derived from its serde form, field descriptions from its doc comments; the schema is
    /// named after the type. Foxglove offers the fields for plotting before any message, and
    /// generic readers can check each message against it.
    pub fn channel_for<T: schemars::JsonSchema + ?Sized>(
        &mut self,
        topic: &str,
    ) -> Result<ChannelId, LogError> {
        let schema = schemars::SchemaGenerator::default().into_root_schema_for::<T>();
        self.channel_with_schema(topic, &T::schema_name(), schema.as_value())
    }

    /// Registers a JSON channel for `topic` with the [`PERMISSIVE_SCHEMA`], named after the
    /// topic. Registering the same topic again returns the same channel.
    pub fn channel(&mut self, topic: &str) -> Result<ChannelId, LogError> {
        self.register(topic, topic, PERMISSIVE_SCHEMA.as_bytes())
    }

    /// Registers a JSON channel for `topic` whose messages follow `schema` (a JSON Schema),
    /// so that Foxglove can offer the fields before any message arrives. The schema is stored,
    /// not checked against the records.
    pub fn channel_with_schema(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &serde_json::Value,
    ) -> Result<ChannelId, LogError> {
        let data = serde_json::to_vec(schema).map_err(|source| LogError::Encode {
            topic: topic.into(),
            source,
        })?;
        self.register(topic, schema_name, &data)
    }

    fn register(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &[u8],
    ) -> Result<ChannelId, LogError> {
        let schema_id = self.mcap.add_schema(schema_name, "jsonschema", schema)?;
        // The MCAP writer hands back the existing ID for a channel with identical content, so
        // a topic registered twice shares one sequence counter.
        let mcap_id = self
            .mcap
            .add_channel(schema_id, topic, "json", &BTreeMap::new())?;
        if let Some(index) = self.channels.iter().position(|c| c.mcap_id == mcap_id) {
            return Ok(ChannelId(index as u16));
        }
        // MCAP channel IDs are u16 and start at 1, so the index always fits.
        let index = u16::try_from(self.channels.len())
            .map_err(|_| LogError::Mcap(mcap::McapError::TooManyChannels))?;
        self.channels.push(ChannelState {
            mcap_id,
            topic: topic.into(),
            next_sequence: 0,
        });
        Ok(ChannelId(index))
    }

    /// Appends one record to `channel` at `log_time_ns` (nanoseconds on the flight software's
    /// clock; also used as the MCAP publish time). `record` must serialize to a JSON object.
    ///
    /// Messages get sequence numbers 0, 1, 2, … per channel, so a reader can tell a gap from a
    /// quiet channel. If this record's log time is at least `flush_interval_ns` past the last
    /// flush, the chunk is closed and the underlying writer flushed before returning.
    pub fn write<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        record: &T,
    ) -> Result<(), LogError> {
        let state = self
            .channels
            .get_mut(usize::from(channel.0))
            .ok_or(LogError::UnknownChannel(channel.0))?;
        self.payload.clear();
        serde_json::to_writer(&mut self.payload, record).map_err(|source| LogError::Encode {
            topic: state.topic.clone(),
            source,
        })?;
        // serde_json writes no leading whitespace, so an object starts with its brace.
        if self.payload.first() != Some(&b'{') {
            return Err(LogError::NotAnObject {
                topic: state.topic.clone(),
            });
        }
        let stamped_ns = self.clock.log_time_ns(log_time_ns);
        let header = MessageHeader {
            channel_id: state.mcap_id,
            sequence: state.next_sequence,
            log_time: stamped_ns,
            publish_time: stamped_ns,
        };
        self.mcap.write_to_known_channel(&header, &self.payload)?;
        state.next_sequence = state.next_sequence.wrapping_add(1);

        self.newest_ns = Some(self.newest_ns.map_or(log_time_ns, |n| n.max(log_time_ns)));
        match self.flushed_ns {
            // The clock starts at the first record: flushing it alone would buy nothing.
            None => self.flushed_ns = Some(log_time_ns),
            Some(flushed)
                if log_time_ns.saturating_sub(flushed) >= self.options.flush_interval_ns =>
            {
                self.flush()?
            }
            Some(_) => {}
        }
        Ok(())
    }

    /// Closes the open chunk, writes it and flushes the underlying writer now. `write` does
    /// this on its own schedule; call it when the host process knows it is about to go quiet
    /// (a mode change to surface, a pause) or on a wall-clock timer.
    ///
    /// Once this returns the operating system holds the bytes: they survive the process being
    /// killed, not a power cut. For that, see [`sync`](FlightLogWriter::sync).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.mcap.flush()?;
        self.flushed_ns = self.newest_ns.or(self.flushed_ns);
        if let Some(s) = &self.syncer {
            s.request();
        }
        Ok(())
    }

    /// Background syncs done so far, and failed (a failing sync is counted, not fatal: the
    /// data is still with the operating system; `finish` syncs once more and reports).
    pub fn background_syncs(&self) -> (u64, u64) {
        self.syncer.as_ref().map_or((0, 0), |s| {
            (
                s.counts.done.load(Ordering::Relaxed),
                s.counts.bad.load(Ordering::Relaxed),
            )
        })
    }

    /// Closed chunks so far, and how many of them a completed background sync has put on the
    /// disk (each sync covers every chunk closed before it started). Equal once the sync
    /// thread has caught up, however slow the disk or busy the machine; this is what
    /// "every closed chunk is synced" means, whatever the number of syncs it took.
    pub fn background_sync_coverage(&self) -> (u64, u64) {
        self.syncer.as_ref().map_or((0, 0), |s| {
            (
                s.counts.asked.load(Ordering::SeqCst),
                s.counts.covered.load(Ordering::SeqCst),
            )
        })
    }

    /// Number of records written so far on `channel`.
    pub fn message_count(&self, channel: ChannelId) -> Option<u32> {
        self.channels
            .get(usize::from(channel.0))
            .map(|c| c.next_sequence)
    }

    /// Writes the summary (schemas, channels, statistics, chunk and metadata indexes) and the
    /// footer, flushes, and hands back the underlying writer. Afterwards the file is a complete,
    /// indexed MCAP. A log opened with [`create_file`](FlightLogWriter::create_file) is also
    /// synced to the disk, since the end of a flight is when the power is most likely to go.
    pub fn finish(self) -> Result<W, LogError> {
        let FlightLogWriter {
            mut mcap,
            sync_handle,
            syncer,
            ..
        } = self;
        drop(syncer);
        mcap.finish()?;
        let mut inner = mcap.into_inner();
        inner.flush()?;
        if let Some(file) = sync_handle {
            file.sync_all()?;
        }
        Ok(inner)
    }
}

impl FlightLogWriter<File> {
    /// Creates a new log file at `path` (refusing to overwrite an existing one: a flight log is
    /// never replaced by accident) and starts a log in it.
    pub fn create_file(
        path: impl AsRef<Path>,
        meta: &LogMeta,
        options: WriterOptions,
    ) -> Result<Self, LogError> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path.as_ref())?;
        let sync_handle = file.try_clone()?;
        let syncer = match options.sync_interval {
            Some(interval) => Some(Syncer::start(file.try_clone()?, interval)?),
            None => None,
        };
        let mut writer = Self::create_with_options(file, meta, options)?;
        writer.sync_handle = Some(sync_handle);
        writer.syncer = syncer;
        Ok(writer)
    }

    /// Flushes, then puts the log's data on the disk (`fdatasync`) before returning. This is
    /// what survives a power cut; it costs milliseconds on an SD card, which is why the writer
    /// does it on its own in a background thread ([`WriterOptions::sync_interval`]); call this
    /// where the host must know the data is on the disk.
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.flush()?;
        if let Some(file) = &self.sync_handle {
            file.sync_data()?;
        }
        Ok(())
    }
}
