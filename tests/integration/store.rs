//! The model store (`--model-store`): a real kinserve process killed (SIGKILL) in the
//! middle of concurrent uploads, replacements and deletions over HTTP and gRPC,
//! restarted on the same directory, serves every acknowledged change and nothing
//! half-written; damaged and foreign files are reported and skipped; a store that
//! cannot be written refuses the change with 503 / UNAVAILABLE and leaves the cache as
//! it was; unknown content ids have their own error.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use kinserve::api::grpc::pb;
use kinserve::registry::Registry;
use kinserve::server::{ServerConfig, start};
use kinserve::store::restore::restore;
use kinserve::store::{DirStore, ModelStore, StoredModel};
use serde_json::{Value, json};

/// A fresh directory under the system's temporary directory.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kinserve-store-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A two-joint arm whose second link is `length` long (each length is another content
/// id), padded with a comment to `pad` bytes so that writes take a while.
pub(crate) fn arm(length: f64, pad: usize) -> String {
    let limit = r#"<limit lower="-3" upper="3" effort="10" velocity="2"/>"#;
    format!(
        r#"<robot name="arm"><!-- {} -->
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/>{limit}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/>
    <origin xyz="{length} 0 0"/><axis xyz="0 0 1"/>{limit}</joint>
</robot>"#,
        "x".repeat(pad)
    )
}

const SRDF: &str = r#"<robot name="arm"><group name="arm"><chain base_link="base" tip_link="tip"/></group>
<group_state name="home" group="arm"><joint name="j1" value="0"/><joint name="j2" value="0.5"/></group_state></robot>"#;

/// A kinserve process on port 0 with `args`; its log lines are collected.
pub(crate) struct Process {
    child: Child,
    pub(crate) http: String,
    pub(crate) grpc: String,
    log: Arc<Mutex<Vec<String>>>,
}

impl Process {
    pub(crate) fn start(args: &[&str]) -> Process {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_kinserve"));
        for (k, _) in std::env::vars() {
            if k.starts_with("KINSERVE_") {
                cmd.env_remove(k);
            }
        }
        let robots = common_robots_dir();
        cmd.args([
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
            "--threads",
            "2",
            "--log",
            "info",
        ])
        .arg("--robots-dir")
        .arg(&robots)
        .args(args)
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
        let mut child = cmd.spawn().expect("spawn kinserve");
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        for out in [
            Box::new(child.stdout.take().expect("stdout")) as Box<dyn std::io::Read + Send>,
            Box::new(child.stderr.take().expect("stderr")),
        ] {
            let (log, tx) = (log.clone(), tx.clone());
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines().map_while(Result::ok) {
                    if let Some(rest) = line
                        .split("kinserve listening: HTTP/JSON on http://")
                        .nth(1)
                    {
                        let mut parts = rest.split(" , gRPC on ");
                        let mut first_word = || {
                            let part = parts.next().unwrap_or_default();
                            part.split_whitespace()
                                .next()
                                .unwrap_or_default()
                                .to_string()
                        };
                        let http = first_word();
                        let grpc = first_word();
                        let _ = tx.send((http, grpc));
                    }
                    log.lock().expect("log").push(line);
                }
            });
        }
        let (http, grpc) = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(addrs) => addrs,
            Err(_) => {
                let _ = child.kill();
                panic!(
                    "kinserve did not start: {:#?}",
                    log.lock().expect("log").clone()
                );
            }
        };
        Process {
            child,
            http: format!("http://{http}"),
            grpc: format!("http://{grpc}"),
            log,
        }
    }

    /// The log lines that contain `what`.
    pub(crate) fn logged(&self, what: &str) -> Vec<String> {
        self.log
            .lock()
            .expect("log")
            .iter()
            .filter(|l| l.contains(what))
            .cloned()
            .collect()
    }

    /// SIGKILL, and wait for the process to be gone.
    pub(crate) fn kill(mut self) {
        self.child.kill().expect("SIGKILL");
        self.child.wait().expect("wait");
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn common_robots_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

/// What a writer knows of one name: the last acknowledged state (`Some(id)` = cached
/// with that id, `None` = absent) and the change in flight when the server died, if
/// any (its state were it applied).
#[derive(Debug, Clone, Default)]
struct Known {
    acked: Option<String>,
    in_flight: Option<Option<String>>,
}

type Ledger = Arc<Mutex<BTreeMap<String, Known>>>;

/// The id a document gets (what an acknowledgement will carry).
fn id_of(doc: &str, srdf: Option<&str>) -> String {
    let r = Registry::new(4, 1 << 24);
    let (e, _) = r
        .upload(
            "x",
            kinserve::model::ModelFormat::Urdf,
            doc,
            srdf.map(|text| kinserve::registry::Srdf {
                text,
                lenient: false,
            }),
            false,
            false,
        )
        .expect("the test's documents parse");
    e.id.clone()
}

/// One writer: a sequence of changes to its own names (so that each name's changes
/// are ordered), until the server stops answering.
async fn writer(
    id: usize,
    http: String,
    grpc: String,
    round: usize,
    ledger: Ledger,
    acks: Arc<AtomicUsize>,
) {
    let names: Vec<String> = (0..5).map(|k| format!("w{id}_r{k}")).collect();
    let client = reqwest::Client::new();
    let mut robots = if id % 4 == 3 {
        Some(
            pb::robots_client::RobotsClient::connect(grpc.clone())
                .await
                .expect("gRPC connect"),
        )
    } else {
        None
    };
    for step in 0usize.. {
        let name = &names[step % names.len()];
        let version = (round * 10_000 + id * 1000 + step) as f64;
        let delete = step % 7 == 6;
        let srdf = (step % 3 == 0).then_some(SRDF);
        let doc = arm(0.1 + version * 1e-6, 4000 + (step % 5) * 3000);
        let target = if delete {
            None
        } else {
            Some(id_of(&doc, srdf))
        };
        ledger
            .lock()
            .expect("ledger")
            .entry(name.clone())
            .or_default()
            .in_flight = Some(target.clone());
        let ok = match (&mut robots, delete) {
            (_, true) => {
                match client
                    .delete(format!("{http}/v1/robots/{name}"))
                    .send()
                    .await
                {
                    Err(_) => false,
                    Ok(r) => {
                        let st = r.status().as_u16();
                        // Deleting what is absent (deleted before) is a 404: a state too.
                        assert!(st == 200 || st == 404, "delete {name}: {st}");
                        true
                    }
                }
            }
            (Some(c), false) => match c
                .upload(pb::UploadRequest {
                    name: name.clone(),
                    replace: true,
                    srdf: srdf.unwrap_or_default().to_string(),
                    model: Some(pb::upload_request::Model::Urdf(doc)),
                    ..Default::default()
                })
                .await
            {
                Ok(r) => {
                    let got = r.into_inner().robot.expect("robot").id;
                    assert_eq!(Some(&got), target.as_ref(), "{name}");
                    true
                }
                Err(s) => {
                    assert!(
                        matches!(
                            s.code(),
                            tonic::Code::Unavailable
                                | tonic::Code::Unknown
                                | tonic::Code::Internal
                                | tonic::Code::Cancelled
                        ),
                        "upload {name}: {s:?}"
                    );
                    false
                }
            },
            (None, false) => {
                let mut body = json!({"name": name, "urdf": doc, "replace": true});
                if let Some(s) = srdf {
                    body["srdf"] = json!(s);
                }
                match client
                    .post(format!("{http}/v1/robots"))
                    .json(&body)
                    .send()
                    .await
                {
                    Err(_) => false,
                    Ok(r) => {
                        let st = r.status().as_u16();
                        match r.json::<Value>().await {
                            Err(_) => false,
                            Ok(v) => {
                                assert!(st == 200 || st == 201, "upload {name}: {st} {v}");
                                assert_eq!(v["id"].as_str(), target.as_deref(), "{name}");
                                true
                            }
                        }
                    }
                }
            }
        };
        if !ok {
            return; // the server is gone: this change stays in flight
        }
        let mut l = ledger.lock().expect("ledger");
        let k = l.get_mut(name).expect("entry");
        k.acked = target;
        k.in_flight = None;
        drop(l);
        acks.fetch_add(1, Ordering::SeqCst);
    }
}

/// Runs writers against `p` until `n` changes were acknowledged, then SIGKILLs it
/// while they are still writing.
async fn write_then_kill(p: Process, round: usize, ledger: &Ledger, n: usize) {
    let acks = Arc::new(AtomicUsize::new(0));
    let tasks: Vec<_> = (0..8)
        .map(|id| {
            tokio::spawn(writer(
                id,
                p.http.clone(),
                p.grpc.clone(),
                round,
                ledger.clone(),
                acks.clone(),
            ))
        })
        .collect();
    let t0 = Instant::now();
    while acks.load(Ordering::SeqCst) < n {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "only {} acknowledgements",
            acks.load(Ordering::SeqCst)
        );
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    p.kill();
    for t in tasks {
        t.await.expect("writer");
    }
    let l = ledger.lock().expect("ledger");
    eprintln!(
        "round {round}: killed after {} acknowledgements; {} names, {} present, {} changes in flight",
        acks.load(Ordering::SeqCst),
        l.len(),
        l.values().filter(|k| k.acked.is_some()).count(),
        l.values().filter(|k| k.in_flight.is_some()).count()
    );
}

/// Every name of the ledger is in an allowed state on the restarted server (the last
/// acknowledged one, or the one in flight at the kill), with its id; no other uploaded
/// robot is there; every one computes. The in-flight changes are settled to what the
/// server shows.
async fn check_restored(p: &Process, ledger: &Ledger) -> usize {
    let client = reqwest::Client::new();
    let list: Value = client
        .get(format!("{}/v1/robots", p.http))
        .send()
        .await
        .expect("list")
        .json()
        .await
        .expect("json");
    let served: BTreeMap<String, (String, bool)> = list["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .map(|r| {
            (
                r["name"].as_str().expect("name").to_string(),
                (
                    r["id"].as_str().expect("id").to_string(),
                    r["bundled"].as_bool().expect("bundled"),
                ),
            )
        })
        .collect();
    let mut present = Vec::new();
    let mut applied_unanswered = 0;
    {
        let mut l = ledger.lock().expect("ledger");
        for (name, (_, bundled)) in &served {
            assert!(
                *bundled || l.contains_key(name),
                "`{name}` was never uploaded"
            );
        }
        for (name, k) in l.iter_mut() {
            let now = served.get(name).map(|(id, _)| id.clone());
            let allowed = std::iter::once(&k.acked)
                .chain(k.in_flight.as_ref())
                .any(|s| *s == now);
            assert!(
                allowed,
                "`{name}`: served {now:?}, acknowledged {:?}, in flight {:?}",
                k.acked, k.in_flight
            );
            if k.in_flight.is_some() && k.acked != now {
                applied_unanswered += 1;
            }
            k.acked = now.clone();
            k.in_flight = None;
            if now.is_some() {
                present.push(name.clone());
            }
        }
    }
    for name in &present {
        let r = client
            .post(format!("{}/v1/robots/{name}/fk", p.http))
            .json(&json!({"q": [0.1, 0.2]}))
            .send()
            .await
            .expect("fk");
        assert_eq!(r.status().as_u16(), 200, "fk on `{name}`");
    }
    let present = present.len();
    eprintln!(
        "restarted: {present} uploaded robots served, {applied_unanswered} of them changed by \
         a change in flight at the kill (written, not yet answered)"
    );
    present
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_during_uploads_loses_nothing_acknowledged() {
    let dir = temp_dir("kill");
    let store = dir.to_str().expect("utf-8 path").to_string();
    let ledger: Ledger = Arc::default();
    for round in 0..2 {
        let p = Process::start(&["--model-store", &store]);
        if round > 0 {
            check_restored(&p, &ledger).await;
        }
        write_then_kill(p, round, &ledger, 60 + 40 * round).await;
    }
    // Damage beside the records: a record cut short, one altered, a foreign file, a
    // stray directory and a crash's temporary file.
    let mut records: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "model"))
        .collect();
    records.sort();
    assert!(records.len() >= 5, "{records:?}");
    let bytes = std::fs::read(&records[0]).expect("record");
    let header_end = bytes.iter().position(|b| *b == b'\n').expect("header");
    let rename = |b: &[u8], to: &str| -> Vec<u8> {
        let s = String::from_utf8(b.to_vec()).expect("utf-8");
        let from = records[0]
            .file_stem()
            .expect("stem")
            .to_str()
            .expect("utf-8");
        s.replacen(
            &format!("\"name\":\"{from}\""),
            &format!("\"name\":\"{to}\""),
            1,
        )
        .into_bytes()
    };
    let cut = rename(&bytes[..header_end + 100], "cut");
    std::fs::write(dir.join("cut.model"), cut).expect("write");
    let mut altered = rename(&bytes, "altered");
    let at = altered.len() - 20;
    altered[at] ^= 0x20;
    std::fs::write(dir.join("altered.model"), altered).expect("write");
    std::fs::write(dir.join("garbage.model"), b"\x00\x01not a record").expect("write");
    std::fs::write(dir.join("notes.txt"), "an operator's notes").expect("write");
    std::fs::create_dir_all(dir.join("subdir")).expect("mkdir");
    std::fs::write(dir.join("w9_r9.model.tmp"), &bytes[..header_end]).expect("write");
    let p = Process::start(&["--model-store", &store]);
    let present = check_restored(&p, &ledger).await;
    assert!(present > 0, "some robots were stored");
    for (file, why) in [
        ("cut.model", "truncated"),
        ("altered.model", "checksum"),
        ("garbage.model", "not a kinserve model record"),
        ("notes.txt", "foreign"),
        ("subdir", "foreign"),
    ] {
        let lines = p.logged(&format!("record={file}"));
        assert!(
            lines
                .iter()
                .any(|l| l.contains("skipped") && l.contains(why)),
            "{file}: {lines:?}"
        );
    }
    assert!(
        !p.logged("removing a partly written record").is_empty(),
        "the leftover is reported"
    );
    assert!(!dir.join("w9_r9.model.tmp").exists(), "and removed");
    let st = reqwest::get(format!("{}/v1/robots/cut", p.http))
        .await
        .expect("get")
        .status();
    assert_eq!(st.as_u16(), 404);
    // A second kinserve on the same directory is refused while this one lives.
    let mut second = Command::new(env!("CARGO_BIN_EXE_kinserve"))
        .args([
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
            "--model-store",
            &store,
        ])
        .arg("--robots-dir")
        .arg(common_robots_dir())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let status = second.wait().expect("wait");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut second.stdout.take().expect("out"), &mut out).ok();
    std::io::Read::read_to_string(&mut second.stderr.take().expect("err"), &mut out).ok();
    assert!(!status.success(), "{out}");
    assert!(out.contains("in use by another process"), "{out}");
    p.kill();
    let _ = std::fs::remove_dir_all(&dir);
}

/// A server in this process on a store in `dir`.
async fn server_on(dir: &Path) -> kinserve::server::Running {
    start(ServerConfig {
        http_addr: "127.0.0.1:0".parse().expect("addr"),
        grpc_addr: "127.0.0.1:0".parse().expect("addr"),
        robots_dir: Some(common_robots_dir()),
        model_store: Some(dir.to_path_buf()),
        threads: 2,
        ..ServerConfig::default()
    })
    .await
    .expect("start")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_store_that_cannot_be_written_refuses_the_change_and_keeps_the_cache() {
    let dir = temp_dir("broken");
    let running = server_on(&dir).await;
    let base = format!("http://{}", running.http_addr);
    let client = reqwest::Client::new();
    let upload = |name: &str, length: f64| {
        let req = client
            .post(format!("{base}/v1/robots"))
            .json(&json!({"name": name, "urdf": arm(length, 0), "replace": true}));
        async move {
            let r = req.send().await.expect("send");
            let st = r.status().as_u16();
            (st, r.json::<Value>().await.expect("json"))
        }
    };
    let (st, first) = upload("kept", 0.5).await;
    assert_eq!(st, 201, "{first}");
    assert!(dir.join("kept.model").is_file());
    // A record that cannot be removed (a directory in its place): the deletion is
    // refused, the robot stays.
    std::fs::remove_file(dir.join("kept.model")).expect("rm");
    std::fs::create_dir_all(dir.join("kept.model").join("x")).expect("mkdir");
    let r = client
        .delete(format!("{base}/v1/robots/kept"))
        .send()
        .await
        .expect("delete");
    assert_eq!(r.status().as_u16(), 503);
    let b: Value = r.json().await.expect("json");
    assert_eq!(b["error"]["code"], "store_unavailable", "{b}");
    assert!(
        b["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("`kept` was not deleted")),
        "{b}"
    );
    // The directory disappears (as a full or failed disk refuses writes).
    std::fs::remove_dir_all(&dir).expect("rm");
    let (st, b) = upload("new_one", 0.6).await;
    assert_eq!(st, 503, "{b}");
    assert_eq!(b["error"]["code"], "store_unavailable");
    let msg = b["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.contains("new_one.model.tmp") && msg.contains("was not applied"),
        "{msg}"
    );
    let get = |name: &str| {
        let req = client.get(format!("{base}/v1/robots/{name}"));
        async move {
            let r = req.send().await.expect("send");
            let st = r.status().as_u16();
            (st, r.json::<Value>().await.expect("json"))
        }
    };
    assert_eq!(get("new_one").await.0, 404, "not cached");
    let (st, b) = upload("kept", 0.7).await;
    assert_eq!(
        (st, b["error"]["code"].clone()),
        (503, json!("store_unavailable"))
    );
    assert_eq!(
        get("kept").await.1["id"],
        first["id"],
        "the old version stays"
    );
    // gRPC: UNAVAILABLE, same message.
    let mut robots =
        pb::robots_client::RobotsClient::connect(format!("http://{}", running.grpc_addr))
            .await
            .expect("connect");
    let s = robots
        .upload(pb::UploadRequest {
            name: "by_grpc".into(),
            model: Some(pb::upload_request::Model::Urdf(arm(0.8, 0))),
            ..Default::default()
        })
        .await
        .expect_err("refused");
    assert_eq!(s.code(), tonic::Code::Unavailable, "{s:?}");
    assert!(s.message().starts_with("model store unavailable"), "{s:?}");
    running.shutdown().await.expect("shutdown");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stored_records_that_clash_or_changed_are_reported() {
    let dir = temp_dir("clash");
    let doc = arm(0.3, 0);
    {
        let store = DirStore::open(&dir).expect("open");
        let mut m = StoredModel {
            name: "planar_2r".into(),
            format: kinserve::model::ModelFormat::Urdf,
            id: id_of(&doc, None),
            document: doc.clone(),
            srdf: None,
            srdf_lenient: false,
            floating_base: false,
        };
        store.put(&m).expect("put");
        m.name = "other_id".into();
        m.id = format!("sha256:{}", "1".repeat(64));
        store.put(&m).expect("put");
        m.name = "fine".into();
        m.id = id_of(&doc, Some(SRDF));
        m.srdf = Some(SRDF.into());
        store.put(&m).expect("put");
        m.name = "no_longer_parses".into();
        m.document = "<robot name='x'><link name='a'/><joint name='j'/></robot>".into();
        store.put(&m).expect("put");
    }
    let registry = Registry::new(256, 1 << 24);
    registry
        .load_dir(&common_robots_dir())
        .expect("bundled robots");
    let bundled_id = registry.get("planar_2r").expect("bundled").id.clone();
    let r = restore(&registry, Box::new(DirStore::open(&dir).expect("open"))).expect("restore");
    assert_eq!(r.loaded, ["fine", "other_id"]);
    let why: BTreeMap<_, _> = r.skipped.iter().cloned().collect();
    assert!(
        why["planar_2r.model"].contains("is a bundled robot"),
        "{why:?}"
    );
    assert!(
        why["no_longer_parses.model"].contains("does not load"),
        "{why:?}"
    );
    assert_eq!(registry.get("planar_2r").expect("bundled").id, bundled_id);
    assert!(registry.get("planar_2r").expect("bundled").bundled);
    // The id is the document's (reported as changed), the SRDF came back with it.
    assert_eq!(
        registry.get("other_id").expect("loaded").id,
        id_of(&doc, None)
    );
    let record = std::fs::read_to_string(dir.join("other_id.model")).expect("record");
    assert!(
        record.contains(&id_of(&doc, None)),
        "the record now says the new id"
    );
    let fine = registry.get("fine").expect("loaded");
    assert_eq!(fine.id, id_of(&doc, Some(SRDF)));
    assert_eq!(fine.model.semantic.states.len(), 1);
    // Attached: a deletion now removes the record.
    registry.delete("fine").expect("delete");
    assert!(!dir.join("fine.model").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_content_id_has_its_own_error() {
    let servers = crate::common::servers::Servers::start().await;
    let (st, first) = servers
        .post_robots(&json!({"name": "by_id", "urdf": arm(0.4, 0)}))
        .await;
    assert_eq!(st, 201, "{first}");
    let old_id = first["id"].as_str().expect("id").to_string();
    let v = servers.ok(&old_id, "fk", &json!({"q": [0.0, 0.0]})).await;
    assert_eq!(v["robot"], "by_id", "{v}");
    // gRPC answers say which version they computed with.
    let mut grpc = servers.grpc.clone();
    let by_id = pb::ForwardKinematicsRequest {
        robot: old_id.clone(),
        q: vec![0.0, 0.0],
        ..Default::default()
    };
    let a = grpc
        .forward_kinematics(by_id.clone())
        .await
        .expect("fk by id")
        .into_inner();
    assert_eq!(a.robot_id, old_id);
    let (st, _) = servers
        .post_robots(&json!({"name": "by_id", "urdf": arm(0.45, 0), "replace": true}))
        .await;
    assert_eq!(st, 200);
    let (st, b) = servers.post(&old_id, "fk", &json!({"q": [0.0, 0.0]})).await;
    assert_eq!(st, 404, "{b}");
    assert_eq!(b["error"]["code"], "unknown_robot_id");
    let msg = b["error"]["message"].as_str().unwrap_or_default();
    assert!(
        msg.starts_with(&format!("unknown robot id `{old_id}`")),
        "{msg}"
    );
    let s = grpc
        .forward_kinematics(by_id)
        .await
        .expect_err("unknown id");
    assert_eq!(s.code(), tonic::Code::NotFound);
    assert!(s.message().contains(&old_id), "{s:?}");
    // A name is still `unknown_robot`.
    let (_, b) = servers.post("no_such", "fk", &json!({"q": [0.0]})).await;
    assert_eq!(b["error"]["code"], "unknown_robot");
    servers.stop().await;
}

/// Keeps [`ModelStore`] used as a trait object type here (the seam the tests reach).
#[allow(dead_code)]
fn _object_safe(s: &dyn ModelStore) -> String {
    s.describe()
}

/// Concurrent replacements and deletions of the same names: when they are done, the
/// directory holds exactly what the cache holds (the change lock orders each name's
/// store writes as its cache updates).
#[test]
fn the_directory_ends_as_the_cache_after_concurrent_changes() {
    let dir = temp_dir("agree");
    let registry = Arc::new(Registry::new(64, 1 << 24));
    restore(&registry, Box::new(DirStore::open(&dir).expect("open"))).expect("attach");
    let threads: Vec<_> = (0..4)
        .map(|t| {
            let registry = registry.clone();
            std::thread::spawn(move || {
                for step in 0..40 {
                    let name = format!("shared_{}", step % 3);
                    if (step + t) % 5 == 4 {
                        let _ = registry.delete(&name);
                    } else {
                        let doc = arm(0.2 + (t * 100 + step) as f64 * 1e-4, 0);
                        registry
                            .upload(
                                &name,
                                kinserve::model::ModelFormat::Urdf,
                                &doc,
                                None,
                                true,
                                false,
                            )
                            .expect("upload");
                    }
                }
            })
        })
        .collect();
    for t in threads {
        t.join().expect("thread");
    }
    let loaded = DirStore::open(&dir)
        .map(|_| ())
        .expect_err("still locked by the registry's store");
    assert!(matches!(
        loaded,
        kinserve::error::Error::StoreUnavailable { .. }
    ));
    let on_disk: BTreeMap<String, String> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "model"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("record");
            let header: Value =
                serde_json::from_str(text.lines().next().expect("header")).expect("json");
            (
                header["name"].as_str().expect("name").to_string(),
                header["id"].as_str().expect("id").to_string(),
            )
        })
        .collect();
    let cached: BTreeMap<String, String> = registry
        .list()
        .iter()
        .map(|e| (e.name.clone(), e.id.clone()))
        .collect();
    assert_eq!(on_disk, cached);
    assert!(!cached.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
