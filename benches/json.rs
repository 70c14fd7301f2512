//! Criterion benchmarks of the JSON of a batched FK request over HTTP: panda, 1000
//! configurations (8 numbers each, as `kinserve-load` sends them), every tip (3 poses
//! of 16 numbers: 48 000 numbers in the answer). Throughput is in numbers, so the
//! `time` column over the element count is the cost per number.
//!
//! * `json_parse_q/<way>` — the request body → its `q` matrix:
//!   `serde_path_to_error` (what the server did before: serde_json through
//!   `serde_path_to_error`, the derived body struct), `serde_json` (the same without
//!   `serde_path_to_error`), `split_q` (what it does now: `q` by hand, the rest by
//!   serde as before), `sonic_rs`, `simd_json` (their serde front ends, same struct).
//! * `json_number/<parser>` — only the number conversion, the 8000 tokens of `q`
//!   already cut out: `std` (`f64::from_str`), `fast_float2` (what `split_q` uses
//!   where its own fast path does not apply),
//!   `lexical_core`.
//! * `json_write_fk/<way>` — the FK answer (`robot`, `frames`, `poses` B×K×4×4) →
//!   bytes: `serde_json` (the derived struct with [`Nested`], what the server did
//!   before), `json_writer` (what it does now: [`JsonWriter`]), `sonic_rs` (the same
//!   struct through sonic-rs's serializer). `json_write_fk1/<way>`: the same with
//!   one frame (the hand's), where no two poses share a rotation.
//! * `json_format/<formatter>` — only the numbers of the answer, formatted into one
//!   buffer: `zmij` (serde_json's formatter), `zmij_fast01` (with the 0/±1 fast
//!   paths of [`JsonWriter`]), `ryu`.
//! * `json_count/<way>` — what `kinserve-load` does with each answer: `old_scan` (its
//!   byte loop before), `count_scalars` (now; the tool's source file
//!   tools/kinserve-load/src/json_count.rs, included here), and for comparison what
//!   parsing the answer would cost: `serde_json_ignored` (`IgnoredAny`),
//!   `serde_json_f64` (into `Vec<Vec<Vec<[f64; 4]>>>`), `sonic_rs_f64`.
//!
//! Run with `cargo bench --bench json` (about two minutes).

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, Throughput};
use json_count::count_scalars;
use kinserve::api::json::{JsonWriter, NumArray, split_q};
use kinserve::batch::{Cancel, Engine};
use kinserve::model::load_model_file;
use kinserve::service::{ComputeRequest, FkSpec, Matrix, Plan};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize, Serializer, ser::SerializeSeq};

/// The load tool's answer check, compiled into this bench from its source file (the
/// tool is a binary crate; the file depends on nothing but `memchr`). Its unit tests
/// are the tool's (`cargo test -p kinserve-load`), not run here.
#[allow(unused_imports)]
#[path = "../tools/kinserve-load/src/json_count.rs"]
mod json_count;

const BATCH: usize = 1000;

/// The fields of the server's `fk` body (`FkBody`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct FkBody {
    q: NumArray,
    frames: Option<Vec<String>>,
}

/// `data` as nested arrays of `shape` (row-major), by serde: how the server wrote its
/// answers before `JsonWriter` (non-finite numbers as `null`, serde_json's rule).
struct Nested<'a> {
    data: &'a [f64],
    shape: Vec<usize>,
}

impl Serialize for Nested<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match &self.shape[..] {
            [] => s.serialize_f64(self.data.first().copied().unwrap_or(0.0)),
            [n] => {
                let mut seq = s.serialize_seq(Some(*n))?;
                for v in &self.data[..*n] {
                    seq.serialize_element(&v.is_finite().then_some(*v))?;
                }
                seq.end()
            }
            [n, rest @ ..] => {
                let inner: usize = rest.iter().product();
                let mut seq = s.serialize_seq(Some(*n))?;
                for i in 0..*n {
                    seq.serialize_element(&Nested {
                        data: &self.data[i * inner..(i + 1) * inner],
                        shape: rest.to_vec(),
                    })?;
                }
                seq.end()
            }
        }
    }
}

/// The server's FK answer as it was serialised before `JsonWriter`.
#[derive(Serialize)]
struct FkJson<'a> {
    robot: &'a str,
    frames: &'a [String],
    poses: Nested<'a>,
}

struct Fixture {
    /// The request body, as `kinserve-load` builds it (serde_json of `{"q": rows}`).
    body: Vec<u8>,
    /// Its numbers' text.
    tokens: Vec<String>,
    frames: Vec<String>,
    /// B·K·16 pose values.
    poses: Vec<f64>,
    /// The answer as the server writes it.
    answer: Vec<u8>,
}

fn fixture() -> Fixture {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots");
    let model = Arc::new(load_model_file(&root.join("panda.urdf")).expect("panda"));
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = model.dof();
    let q: Vec<f64> = (0..BATCH)
        .flat_map(|_| {
            model
                .actuated
                .iter()
                .map(|j| {
                    let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                        (j.lower, j.upper)
                    } else {
                        (-3.0, 3.0)
                    };
                    rng.random_range(lo..hi)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let rows: Vec<&[f64]> = q.chunks(n).collect();
    let body = serde_json::to_vec(&serde_json::json!({ "q": rows })).expect("body");
    let tokens = q
        .iter()
        .map(|v| serde_json::to_string(v).expect("num"))
        .collect();
    let frames: Vec<String> = model.tip_names().iter().map(|s| s.to_string()).collect();
    let req = ComputeRequest {
        q: Some(Matrix::batch("q", q.clone(), BATCH).expect("q")),
        fk: Some(FkSpec {
            frames: None,
            ..Default::default()
        }),
        ..Default::default()
    };
    let plan = Plan::resolve(model.clone(), &req).expect("plan");
    let engine = Engine::new(1).expect("pool");
    let poses = plan.execute(&engine, &q, Cancel::default()).expect("fk");
    assert_eq!(poses.len(), BATCH * frames.len() * 16);
    let answer = write_fk(&frames, &poses);
    Fixture {
        body,
        tokens,
        frames,
        poses,
        answer,
    }
}

fn write_fk(frames: &[String], poses: &[f64]) -> Vec<u8> {
    let mut w = JsonWriter::with_capacity(poses.len() * 25 + 1024);
    w.begin_object();
    w.key("robot");
    w.value("panda").expect("robot");
    w.key("frames");
    w.value(frames).expect("frames");
    w.key("poses");
    w.nested(
        "poses",
        poses,
        &[poses.len() / (16 * frames.len()), frames.len(), 4, 4],
    )
    .expect("finite");
    w.end_object();
    w.into_bytes()
}

/// `kinserve-load`'s answer check before `count_scalars` (a byte loop).
fn old_scan(b: &[u8]) -> Option<usize> {
    let first = b.iter().position(|c| !c.is_ascii_whitespace())?;
    let last = b.iter().rposition(|c| !c.is_ascii_whitespace())?;
    if b[first] != b'{' || b[last] != b'}' {
        return None;
    }
    let mut n = 0usize;
    let mut in_token = false;
    let mut i = first;
    while i <= last {
        match b[i] {
            b'"' => {
                i += 1;
                while i <= last {
                    match b[i] {
                        b'\\' => i += 2,
                        b'"' => break,
                        _ => i += 1,
                    }
                }
                in_token = false;
            }
            b'-' | b'0'..=b'9' | b't' | b'f' | b'n' if !in_token => {
                n += 1;
                in_token = true;
            }
            b',' | b'[' | b']' | b'{' | b'}' | b':' | b' ' | b'\n' | b'\t' | b'\r' => {
                in_token = false;
            }
            _ => {}
        }
        i += 1;
    }
    Some(n)
}

fn q_len(m: &NumArray) -> usize {
    m.0.data.len()
}

fn bench(c: &mut Criterion) {
    let f = fixture();
    let nq = BATCH * 8;
    let nout = f.poses.len();

    let mut g = c.benchmark_group("json_parse_q");
    g.throughput(Throughput::Elements(nq as u64));
    g.bench_function("serde_path_to_error", |b| {
        b.iter(|| {
            let mut de = serde_json::Deserializer::from_slice(black_box(&f.body));
            let v: FkBody = serde_path_to_error::deserialize(&mut de).expect("body");
            de.end().expect("end");
            q_len(&v.q)
        })
    });
    g.bench_function("serde_json", |b| {
        b.iter(|| {
            let v: FkBody = serde_json::from_slice(black_box(&f.body)).expect("body");
            q_len(&v.q)
        })
    });
    g.bench_function("split_q", |b| {
        b.iter(|| {
            let (q, rest) = split_q(black_box(&f.body)).expect("fast path");
            let mut de = serde_json::Deserializer::from_slice(&rest);
            let v: FkBody = serde_path_to_error::deserialize(&mut de).expect("rest");
            de.end().expect("end");
            q_len(&q) + q_len(&v.q)
        })
    });
    g.bench_function("sonic_rs", |b| {
        b.iter(|| {
            let v: FkBody = sonic_rs::from_slice(black_box(&f.body)).expect("body");
            q_len(&v.q)
        })
    });
    g.bench_function("simd_json", |b| {
        b.iter(|| {
            let mut copy = black_box(&f.body).clone();
            let v: FkBody = simd_json::serde::from_slice(&mut copy).expect("body");
            q_len(&v.q)
        })
    });
    g.finish();

    let mut g = c.benchmark_group("json_number");
    g.throughput(Throughput::Elements(nq as u64));
    g.bench_function("std", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for t in &f.tokens {
                s += black_box(t.as_str()).parse::<f64>().expect("num");
            }
            s
        })
    });
    g.bench_function("fast_float2", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for t in &f.tokens {
                s += fast_float2::parse::<f64, _>(black_box(t.as_bytes())).expect("num");
            }
            s
        })
    });
    g.bench_function("lexical_core", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for t in &f.tokens {
                s += lexical_core::parse::<f64>(black_box(t.as_bytes())).expect("num");
            }
            s
        })
    });
    g.finish();

    let mut g = c.benchmark_group("json_write_fk");
    g.throughput(Throughput::Elements(nout as u64));
    let old = FkJson {
        robot: "panda",
        frames: &f.frames,
        poses: Nested {
            data: &f.poses,
            shape: vec![BATCH, f.frames.len(), 4, 4],
        },
    };
    assert_eq!(serde_json::to_vec(&old).expect("json"), f.answer);
    g.bench_function("serde_json", |b| {
        b.iter(|| serde_json::to_vec(black_box(&old)).expect("json").len())
    });
    g.bench_function("json_writer", |b| {
        b.iter(|| write_fk(black_box(&f.frames), black_box(&f.poses)).len())
    });
    g.bench_function("sonic_rs", |b| {
        b.iter(|| sonic_rs::to_vec(black_box(&old)).expect("json").len())
    });
    g.finish();

    // One frame (the hand's) per configuration: no two poses share a rotation.
    let hand: Vec<f64> = f
        .poses
        .chunks(16 * f.frames.len())
        .flat_map(|c| c[..16].iter().copied())
        .collect();
    let hand_frames = [f.frames[0].clone()];
    let mut g = c.benchmark_group("json_write_fk1");
    g.throughput(Throughput::Elements(hand.len() as u64));
    let old1 = FkJson {
        robot: "panda",
        frames: &hand_frames,
        poses: Nested {
            data: &hand,
            shape: vec![BATCH, 1, 4, 4],
        },
    };
    assert_eq!(
        serde_json::to_vec(&old1).expect("json"),
        write_fk(&hand_frames, &hand)
    );
    g.bench_function("serde_json", |b| {
        b.iter(|| serde_json::to_vec(black_box(&old1)).expect("json").len())
    });
    g.bench_function("json_writer", |b| {
        b.iter(|| write_fk(black_box(&hand_frames), black_box(&hand)).len())
    });
    g.finish();

    let mut g = c.benchmark_group("json_format");
    g.throughput(Throughput::Elements(nout as u64));
    g.bench_function("zmij", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(nout * 25);
            let mut buf = zmij::Buffer::new();
            for &v in black_box(&f.poses) {
                out.extend_from_slice(buf.format_finite(v).as_bytes());
                out.push(b',');
            }
            out.len()
        })
    });
    g.bench_function("zmij_fast01", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(nout * 25);
            let mut buf = zmij::Buffer::new();
            for &v in black_box(&f.poses) {
                if v == 0.0 && v.is_sign_positive() {
                    out.extend_from_slice(b"0.0");
                } else if v == 1.0 {
                    out.extend_from_slice(b"1.0");
                } else if v == -1.0 {
                    out.extend_from_slice(b"-1.0");
                } else {
                    out.extend_from_slice(buf.format_finite(v).as_bytes());
                }
                out.push(b',');
            }
            out.len()
        })
    });
    g.bench_function("ryu", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(nout * 25);
            let mut buf = ryu::Buffer::new();
            for &v in black_box(&f.poses) {
                out.extend_from_slice(buf.format_finite(v).as_bytes());
                out.push(b',');
            }
            out.len()
        })
    });
    g.finish();

    let mut g = c.benchmark_group("json_count");
    g.throughput(Throughput::Elements(nout as u64));
    let expect = nout;
    assert_eq!(old_scan(&f.answer), Some(expect));
    assert_eq!(count_scalars(&f.answer), Some(expect));
    g.bench_function("old_scan", |b| b.iter(|| old_scan(black_box(&f.answer))));
    g.bench_function("count_scalars", |b| {
        b.iter(|| count_scalars(black_box(&f.answer)))
    });
    g.bench_function("serde_json_ignored", |b| {
        b.iter(|| {
            serde_json::from_slice::<serde::de::IgnoredAny>(black_box(&f.answer)).expect("json")
        })
    });
    #[derive(Deserialize)]
    #[allow(dead_code)]
    struct FkAnswer {
        robot: String,
        frames: Vec<String>,
        poses: Vec<Vec<Vec<[f64; 4]>>>,
    }
    g.bench_function("serde_json_f64", |b| {
        b.iter(|| {
            serde_json::from_slice::<FkAnswer>(black_box(&f.answer))
                .expect("json")
                .poses
                .len()
        })
    });
    g.bench_function("sonic_rs_f64", |b| {
        b.iter(|| {
            sonic_rs::from_slice::<FkAnswer>(black_box(&f.answer))
                .expect("json")
                .poses
                .len()
        })
    });
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion::criterion_group! {
    name = benches;
    config = config();
    targets = bench
}
criterion::criterion_main!(benches);
