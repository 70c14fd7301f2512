//! The floor under any TCP transport on this machine: `--concurrency` blocking
//! connections over loopback, each sending a request of `--request` bytes and reading an
//! answer of `--answer` bytes back, with nothing else done (no HTTP/2, no protobuf, no
//! kinematics). What it costs per request, in CPU time of this process (client and
//! server both), is the least that the kernel's copies and wake-ups take for that much
//! data; `benches/wire.sh` runs it with the sizes of its batched FK requests, to say
//! how far any server could get from the in-process figure.
//!
//! ```sh
//! cargo run --release --example tcp_floor -- --request 64069 --answer 384134 \
//!     --concurrency 4 --seconds 4
//! ```
//! Prints one line of JSON: `requests_per_s`, `cpu_us_per_request`.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// CPU time of this process so far (user + system), from `/proc/self/stat`.
fn cpu_time() -> Duration {
    let ticks = std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command name, which is in parentheses.
            let rest = s.rsplit_once(')')?.1.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            // utime and stime are fields 14 and 15 of the whole line (11 and 12 here).
            Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
        })
        .unwrap_or(0);
    // USER_HZ is 100 on Linux.
    Duration::from_millis(ticks * 10)
}

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Reads one length-prefixed message into `buf` (resized to it).
fn read_message(s: &mut TcpStream, buf: &mut Vec<u8>) -> std::io::Result<()> {
    let mut len = [0u8; 8];
    s.read_exact(&mut len)?;
    buf.resize(u64::from_le_bytes(len) as usize, 0);
    s.read_exact(buf)
}

fn write_message(s: &mut TcpStream, data: &[u8]) -> std::io::Result<()> {
    s.write_all(&(data.len() as u64).to_le_bytes())?;
    s.write_all(data)
}

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let request = arg(&args, "--request", 64 * 1024);
    let answer = arg(&args, "--answer", 384 * 1024);
    let concurrency = arg(&args, "--concurrency", 4).max(1);
    let seconds = arg(&args, "--seconds", 4).max(1);

    let listener = TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicU64::new(0));

    let server = std::thread::spawn(move || {
        let mut workers = Vec::new();
        for _ in 0..concurrency {
            let Ok((mut s, _)) = listener.accept() else {
                break;
            };
            workers.push(std::thread::spawn(move || {
                let _ = s.set_nodelay(true);
                let out = vec![0x5au8; answer];
                let mut buf = Vec::new();
                // Until the client closes its end.
                while read_message(&mut s, &mut buf).is_ok() {
                    if write_message(&mut s, &out).is_err() {
                        break;
                    }
                }
            }));
        }
        for w in workers {
            let _ = w.join();
        }
    });

    let mut clients = Vec::new();
    for _ in 0..concurrency {
        let mut s = TcpStream::connect(addr)?;
        s.set_nodelay(true)?;
        let (stop, done) = (stop.clone(), done.clone());
        clients.push(std::thread::spawn(move || {
            let body = vec![0xa5u8; request];
            let mut buf = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                if write_message(&mut s, &body).is_err() || read_message(&mut s, &mut buf).is_err()
                {
                    break;
                }
                done.fetch_add(1, Ordering::Relaxed);
            }
        }));
    }

    // Warm up, then measure.
    std::thread::sleep(Duration::from_millis(500));
    let (n0, c0, t0) = (done.load(Ordering::Relaxed), cpu_time(), Instant::now());
    std::thread::sleep(Duration::from_secs(seconds as u64));
    let (n1, c1, t1) = (done.load(Ordering::Relaxed), cpu_time(), Instant::now());
    stop.store(true, Ordering::Relaxed);
    for c in clients {
        let _ = c.join();
    }
    let _ = server.join();

    let n = (n1 - n0).max(1) as f64;
    println!(
        "{{\"request_bytes\":{request},\"answer_bytes\":{answer},\"concurrency\":{concurrency},\
         \"requests_per_s\":{:.1},\"cpu_us_per_request\":{:.1}}}",
        n / (t1 - t0).as_secs_f64(),
        (c1 - c0).as_secs_f64() * 1e6 / n
    );
    Ok(())
}
