//! CSV number output: one row of 19 run-like values per iteration, written with
//! [`push_f64`] (zmij, rewritten to Display's layout) and with `write!("{}")` (Display), the
//! two side by side. Run with `cargo bench -p sepiida-report --bench csv`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sepiida_report::push_f64;
use std::hint::black_box;
use std::io::Write;

fn rows() -> Vec<[f64; 19]> {
    // Values of the magnitudes a Fig. 15 run writes (time, depth, pitch in degrees, cm, ...).
    (0..1000)
        .map(|k| {
            let t = k as f64 * 0.1;
            let mut r = [0.0; 19];
            for (i, v) in r.iter_mut().enumerate() {
                *v = (t * 0.37 + i as f64).sin() * 10f64.powi(i as i32 % 5 - 2);
            }
            r[0] = t;
            r
        })
        .collect()
}

fn csv_numbers(c: &mut Criterion) {
    let rows = rows();
    let mut group = c.benchmark_group("csv");
    group.throughput(Throughput::Elements((rows.len() * 19) as u64));
    group.bench_function("push_f64", |b| {
        let mut out = Vec::with_capacity(1 << 20);
        b.iter(|| {
            out.clear();
            for r in &rows {
                for v in r {
                    push_f64(&mut out, *v);
                    out.push(b',');
                }
            }
            black_box(out.len())
        })
    });
    group.bench_function("display", |b| {
        let mut out = Vec::with_capacity(1 << 20);
        b.iter(|| {
            out.clear();
            for r in &rows {
                for v in r {
                    write!(out, "{v},").unwrap();
                }
            }
            black_box(out.len())
        })
    });
    group.finish();
}

criterion_group!(benches, csv_numbers);
criterion_main!(benches);
