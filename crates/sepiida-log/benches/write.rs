//! Flight-log cost: records per second for a ~300-byte JSON estimate record, into a writer
//! that discards the bytes (the encoding and MCAP cost alone) and into a real file (with the
//! twice-a-second chunk writes), plus reading a 10 000-message log back; and the log's data
//! rate with the flight software's real cycle records (a 300 s SITL yo), uncompressed and,
//! in builds with the `lz4`/`zstd` features, compressed.
//!
//! Run with `cargo bench -p sepiida-log` (add `--features lz4,zstd` for the compressed rates);
//! the record rate is each `thrpt` line, the data rate the `log rate` lines.

use std::hint::black_box;
use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sepiida_fsw::{CycleRecord, Mission, params::Registry};
use sepiida_log::{Compression, FlightLogWriter, LogMeta, WriterOptions, read_log};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::sitl::{Sitl, SitlConfig};
use serde::Serialize;

/// What the estimator publishes each cycle; serializes to about 300 bytes of JSON.
#[derive(Serialize)]
struct Estimate {
    cycle: u64,
    depth_m: f64,
    depth_rate_m_s: f64,
    pitch_rad: f64,
    roll_rad: f64,
    heading_rad: f64,
    u_m_s: f64,
    w_m_s: f64,
    q_rad_s: f64,
    mass_position_m: f64,
    bladder_volume_m3: f64,
    pressure_pa: f64,
    temperature_c: f64,
    mode: &'static str,
}

fn estimate(cycle: u64) -> Estimate {
    let x = cycle as f64;
    Estimate {
        cycle,
        depth_m: 12.345678 + x * 1e-3,
        depth_rate_m_s: 0.1012345,
        pitch_rad: -0.4363323129985824,
        roll_rad: 0.0012345678,
        heading_rad: 1.5807963267948966,
        u_m_s: 0.2987654321,
        w_m_s: 0.1034567891,
        q_rad_s: -0.000123456789,
        mass_position_m: 0.0123456789,
        bladder_volume_m3: -0.000102345678,
        pressure_pa: 225_432.123_456,
        temperature_c: 14.56789,
        mode: "dive",
    }
}

/// Counts bytes and throws them away.
#[derive(Default)]
struct Discard {
    pos: u64,
    len: u64,
}

impl Write for Discard {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.pos += buf.len() as u64;
        self.len = self.len.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for Discard {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.pos = match pos {
            SeekFrom::Start(p) => p,
            SeekFrom::End(d) => self.len.saturating_add_signed(d),
            SeekFrom::Current(d) => self.pos.saturating_add_signed(d),
        };
        Ok(self.pos)
    }
}

const CYCLE_NS: u64 = 20_000_000; // 50 Hz

fn meta() -> LogMeta {
    LogMeta {
        vehicle: "sepiida-1".into(),
        software_version: "bench".into(),
        ..LogMeta::default()
    }
}

fn write_records(c: &mut Criterion) {
    let size = serde_json::to_vec(&estimate(1234)).unwrap().len();
    println!("estimate record: {size} bytes of JSON");

    let mut group = c.benchmark_group("write");
    group.throughput(Throughput::Elements(1));

    group.bench_function("estimate_to_discard", |b| {
        let mut log = FlightLogWriter::create(Discard::default(), &meta()).unwrap();
        let channel = log.channel("estimate").unwrap();
        let mut cycle = 0;
        b.iter(|| {
            log.write(channel, cycle * CYCLE_NS, black_box(&estimate(cycle)))
                .unwrap();
            cycle += 1;
        });
    });

    // A fresh file per measurement, so the bench does not grow one file without end.
    let dir = std::env::temp_dir().join(format!("sepiida-log-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    group.bench_function("estimate_to_file", |b| {
        b.iter_custom(|iters| {
            let path = dir.join("bench.mcap");
            let _ = std::fs::remove_file(&path);
            let mut log =
                FlightLogWriter::create_file(&path, &meta(), WriterOptions::default()).unwrap();
            let channel = log.channel("estimate").unwrap();
            let start = Instant::now();
            for cycle in 0..iters {
                log.write(channel, cycle * CYCLE_NS, black_box(&estimate(cycle)))
                    .unwrap();
            }
            let elapsed = start.elapsed();
            // finish() syncs the file; that is once per flight, not per record.
            drop(log.finish().unwrap());
            elapsed
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

fn read_records(c: &mut Criterion) {
    let mut log = FlightLogWriter::create(Cursor::new(Vec::new()), &meta()).unwrap();
    let channel = log.channel("estimate").unwrap();
    for cycle in 0..10_000 {
        log.write(channel, cycle * CYCLE_NS, &estimate(cycle))
            .unwrap();
    }
    let bytes = log.finish().unwrap().into_inner();
    let mut group = c.benchmark_group("read");
    group.throughput(Throughput::Elements(10_000));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("read_log_10k", |b| {
        b.iter(|| black_box(read_log(black_box(&bytes)).unwrap().messages.len()))
    });
    group.finish();
}

/// The cycle records of the `missions/yo-2-8m.toml` SITL run (three yos and the surface).
fn sitl_records() -> Vec<CycleRecord> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../missions/yo-2-8m.toml"
    ))
    .unwrap();
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let params = Registry::default();
    let m = Mission::from_toml_str(&text, &v, params.values()).unwrap();
    let mut sitl = Sitl::new(SitlConfig::new(v, m, params));
    let mut out = Vec::new();
    sitl.run(|r, _| out.push(r.clone())).unwrap();
    out
}

/// The vehicle's log of `records` (channel `cycle`, as `sepiida fly --hardware` writes it).
fn vehicle_log(records: &[CycleRecord], compression: Compression) -> Vec<u8> {
    let options = WriterOptions {
        compression,
        ..WriterOptions::default()
    };
    let mut log =
        FlightLogWriter::create_with_options(Cursor::new(Vec::new()), &meta(), options).unwrap();
    let ch = log.channel_for::<CycleRecord>("cycle").unwrap();
    for r in records {
        log.write(ch, (r.t_s * 1e9).round() as u64, r).unwrap();
    }
    log.finish().unwrap().into_inner()
}

fn log_rate(c: &mut Criterion) {
    let records = sitl_records();
    let span_s = records.last().unwrap().t_s - records[0].t_s;
    let codecs: Vec<(&str, Compression)> = vec![
        ("uncompressed", Compression::None),
        #[cfg(feature = "lz4")]
        ("lz4", Compression::Lz4),
        #[cfg(feature = "zstd")]
        ("zstd", Compression::Zstd),
    ];
    let mut group = c.benchmark_group("sitl_cycle_log");
    group.throughput(Throughput::Elements(records.len() as u64));
    group.sample_size(10);
    for (name, codec) in codecs {
        let bytes = vehicle_log(&records, codec);
        println!(
            "log rate {name}: {:.1} kB/s of log time ({} cycle records over {span_s:.0} s, {} bytes; {:.2} GB a day)",
            bytes.len() as f64 / span_s / 1e3,
            records.len(),
            bytes.len(),
            bytes.len() as f64 / span_s * 86_400.0 / 1e9
        );
        group.bench_function(name, |b| {
            b.iter(|| black_box(vehicle_log(&records, codec).len()))
        });
    }
    group.finish();
}

criterion_group!(benches, write_records, read_records, log_rate);
criterion_main!(benches);
