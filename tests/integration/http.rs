//! The HTTP/JSON API over a real socket with a real HTTP client.

use crate::common;

use kinserve::service::Limits;
use serde_json::{Value, json};

struct Server {
    base: String,
    client: reqwest::Client,
    _stop: tokio::sync::oneshot::Sender<()>,
}

async fn start_with(limits: Limits, admin_token: Option<&str>) -> Server {
    let (base, stop) = common::start_http(limits, admin_token, true).await;
    Server {
        base,
        client: reqwest::Client::new(),
        _stop: stop,
    }
}

async fn start() -> Server {
    start_with(Limits::default(), None).await
}

impl Server {
    async fn post(&self, path: &str, body: Value) -> (u16, Value) {
        let r = self
            .client
            .post(format!("{}{path}", self.base))
            .json(&body)
            .send()
            .await
            .expect("send");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }
    async fn post_raw(&self, path: &str, body: &str) -> (u16, Value) {
        let r = self
            .client
            .post(format!("{}{path}", self.base))
            .header("content-type", "application/json")
            .body(body.to_string())
            .send()
            .await
            .expect("send");
        let status = r.status().as_u16();
        (status, r.json().await.unwrap_or(Value::Null))
    }
    async fn get(&self, path: &str) -> (u16, String) {
        let r = self
            .client
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .expect("send");
        (r.status().as_u16(), r.text().await.expect("text"))
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fk_on_the_2r_arm_is_the_closed_form_batched_and_unbatched() {
    let s = start().await;
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/fk",
            json!({"q": [[0.3, -1.1], [0.0, 0.0]]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["frames"], json!(["tip"]));
    let p = &b["poses"][0][0];
    let (q1, q2) = (0.3f64, -1.1f64);
    assert!((f(&p[0][3]) - (q1.cos() + 0.8 * (q1 + q2).cos())).abs() < 1e-15);
    assert!((f(&p[1][3]) - (q1.sin() + 0.8 * (q1 + q2).sin())).abs() < 1e-15);
    assert!((f(&b["poses"][1][0][0][3]) - 1.8).abs() < 1e-15);
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.0, 0.0], "frames": ["base_link", "tip"]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(
        b["poses"].as_array().expect("K").len(),
        2,
        "unbatched: K×4×4"
    );
    assert_eq!(b["poses"][1][3], json!([0.0, 0.0, 0.0, 1.0]));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jacobian_singularity_velocity_and_torque_endpoints() {
    let s = start().await;
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/jacobian",
            json!({"q": [[0.3, 0.5]], "rows": ["vx", "vy"], "reference": "base"}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["rows"], json!(["vx", "vy"]));
    assert_eq!(b["columns"], json!(["joint1", "joint2"]));
    assert_eq!(b["frame"], "tip");
    let j = &b["jacobians"][0];
    assert!((f(&j[0][1]) + 0.8 * 0.8f64.sin()).abs() < 1e-15);

    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/singularity",
            json!({"q": [[0.4, 0.0], [0.4, 1.0]], "rows": ["vx", "vy"]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["singular"], json!([true, false]));
    assert!(f(&b["determinant"][0]).abs() < 1e-15);
    assert!((f(&b["determinant"][1]) - 0.8 * 1.0f64.sin()).abs() < 1e-14);
    assert!(b["condition_number"][0].is_null() || f(&b["condition_number"][0]) > 1e12);

    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/inverse-velocity",
            json!({"q": [0.4, 1.0], "twist": [0.1, 0.2], "rows": ["vx", "vy"]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["rank"], 2);
    assert!(f(&b["residual"]) < 1e-12);
    assert_eq!(b["qdot"].as_array().expect("n").len(), 2);
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/inverse-velocity",
            json!({"q": [[0.4, 0.0]], "twist": [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], "damping": 0.1}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert_eq!(b["damping"], 0.1);

    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/static-torque",
            json!({"q": [0.0, 0.0], "gravity": [0.0, -9.81, 0.0]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    let t1 = 9.81 * ((2.0 * 0.5 + 1.5 * 1.0) + 1.5 * 0.4);
    assert!((f(&b["torque"][0]) - t1).abs() < 1e-12, "{b}");
    assert!((f(&b["gravity_torque"][1]) - 9.81 * 1.5 * 0.4).abs() < 1e-12);
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/static-torque",
            json!({"q": [0.0, 0.0], "wrench": [0.0, 0.0, 0.0, 0.0, 2.0, 0.0]}),
        )
        .await;
    assert_eq!(st, 200, "{b}");
    assert!(
        b.get("gravity_torque").is_none(),
        "gravity defaults to off with a wrench"
    );
    assert!((f(&b["torque"][0]) - 3.6).abs() < 1e-14 && (f(&b["torque"][1]) - 1.6).abs() < 1e-14);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compute_equals_the_single_endpoints() {
    let s = start().await;
    let mut rng = common::rng(3);
    let model = common::bundled("panda.urdf");
    let q: Vec<Vec<f64>> = (0..5).map(|_| common::random_q(&model, &mut rng)).collect();
    let (st, all) = s
        .post(
            "/v1/robots/panda/compute",
            json!({"q": q, "fk": {"frames": ["panda_link8"]}, "jacobian": {"frame": "panda_link8"},
                   "singularity": {"frame": "panda_link8"}, "static_torque": {}}),
        )
        .await;
    assert_eq!(st, 200, "{all}");
    let (st_fk, fk) = s
        .post(
            "/v1/robots/panda/fk",
            json!({"q": q, "frames": ["panda_link8"]}),
        )
        .await;
    let (st_jac, jac) = s
        .post(
            "/v1/robots/panda/jacobian",
            json!({"q": q, "frame": "panda_link8"}),
        )
        .await;
    let (st_sing, sing) = s
        .post(
            "/v1/robots/panda/singularity",
            json!({"q": q, "frame": "panda_link8"}),
        )
        .await;
    let (st_tq, tq) = s
        .post("/v1/robots/panda/static-torque", json!({"q": q}))
        .await;
    for (st, body) in [(st_fk, &fk), (st_jac, &jac), (st_sing, &sing), (st_tq, &tq)] {
        assert_eq!(st, 200, "{body}");
    }
    // Each compared value is present (not two absent `null`s).
    for v in [
        &fk["poses"],
        &jac["jacobians"],
        &sing["singular_values"],
        &tq["torque"],
    ] {
        assert_eq!(v.as_array().map(Vec::len), Some(5), "{v}");
    }
    assert_eq!(all["fk"]["poses"], fk["poses"]);
    assert_eq!(all["jacobian"]["jacobians"], jac["jacobians"]);
    assert_eq!(
        all["singularity"]["singular_values"],
        sing["singular_values"]
    );
    assert_eq!(all["static_torque"]["torque"], tq["torque"]);
    assert!(tq["gravity_torque"].is_array());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robots_cache_upload_get_list_delete() {
    let s = start().await;
    let urdf = std::fs::read_to_string(common::robots_dir().join("planar_3r.urdf")).expect("urdf");
    let (st, b) = s
        .post("/v1/robots", json!({"name": "my3r", "urdf": urdf}))
        .await;
    assert_eq!(st, 201, "{b}");
    assert_eq!(b["dof"], 3);
    assert!(b["id"].as_str().expect("id").starts_with("sha256:"));
    let id = b["id"].clone();
    let (st, b) = s
        .post("/v1/robots", json!({"name": "my3r", "urdf": urdf}))
        .await;
    assert_eq!((st, &b["id"]), (200, &id), "idempotent");
    let other = urdf.replace("0.5 0.0 0.0", "0.6 0.0 0.0");
    assert_ne!(other, urdf);
    let (st, b) = s
        .post("/v1/robots", json!({"name": "my3r", "urdf": other}))
        .await;
    assert_eq!(st, 409, "{b}");
    let (st, _) = s
        .post(
            "/v1/robots",
            json!({"name": "my3r", "urdf": other, "replace": true}),
        )
        .await;
    assert_eq!(st, 200);
    let dh = std::fs::read_to_string(common::robots_dir().join("puma560.dh.json")).expect("dh");
    let dhv: Value = serde_json::from_str(&dh).expect("json");
    let (st, b) = s
        .post("/v1/robots", json!({"name": "puma2", "dh": dhv}))
        .await;
    assert_eq!(st, 201, "{b}");
    let (st, body) = s.get("/v1/robots").await;
    assert_eq!(st, 200);
    let list: Value = serde_json::from_str(&body).expect("json");
    let names: Vec<&str> = list["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .filter_map(|r| r["name"].as_str())
        .collect();
    for n in [
        "panda",
        "ur5e",
        "ur5e_dh",
        "planar_2r",
        "my3r",
        "puma2",
        "long_chain_32",
        "dual_arm",
    ] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }
    // Same content as the bundled planar_3r: the id is shared and finds a model.
    let (st, body) = s
        .get(&format!("/v1/robots/{}", id.as_str().expect("id")))
        .await;
    assert_eq!(st, 200, "{body}");
    let (st, body) = s.get("/v1/robots/my3r").await;
    assert_eq!(st, 200, "{body}");
    let now: Value = serde_json::from_str(&body).expect("json");
    assert_ne!(now["id"], id, "replaced content has a new id");
    let r = s
        .client
        .delete(format!("{}/v1/robots/my3r", s.base))
        .send()
        .await
        .expect("delete");
    assert_eq!(r.status().as_u16(), 200);
    let r = s
        .client
        .delete(format!("{}/v1/robots/panda", s.base))
        .send()
        .await
        .expect("delete");
    assert_eq!(r.status().as_u16(), 409, "bundled robots cannot be deleted");
    let (st, _) = s.get("/v1/robots/my3r").await;
    assert_eq!(st, 404);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_clear_error_and_the_server_keeps_serving() {
    let s = start_with(
        Limits {
            max_batch: 50,
            ..Limits::default()
        },
        None,
    )
    .await;
    let cases: Vec<(&str, Value, u16, &str)> = vec![
        (
            "/v1/robots/nope/fk",
            json!({"q": [0.0]}),
            404,
            "unknown robot `nope`",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.0]}),
            400,
            "expected 2 values, got 1",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [[0.0, 0.0], [1.0]]}),
            400,
            "ragged",
        ),
        ("/v1/robots/planar_2r/fk", json!({"q": []}), 400, "empty"),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [[0.0, "a"]]}),
            400,
            "[0][1]",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({}),
            400,
            "missing field `q`",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.0, 0.0], "bogus": 1}),
            400,
            "unknown field `bogus`",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.0, 0.0], "frames": ["hand"]}),
            404,
            "unknown frame `hand`",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.0, 0.0], "frames": ["tip", "tip"]}),
            400,
            "repeated",
        ),
        (
            "/v1/robots/planar_2r/fk",
            json!({"q": vec![[0.0, 0.0]; 51]}),
            413,
            "configurations per request",
        ),
        (
            "/v1/robots/planar_2r/jacobian",
            json!({"q": [0.0, 0.0], "rows": ["vq"]}),
            400,
            "`vq` is not a row name",
        ),
        (
            "/v1/robots/planar_2r/jacobian",
            json!({"q": [0.0, 0.0], "reference": "world"}),
            400,
            "reference",
        ),
        (
            "/v1/robots/planar_2r/jacobian",
            json!({"q": [0.0, 0.0], "point": [0.0, 1.0]}),
            400,
            "point",
        ),
        (
            "/v1/robots/dual_arm/jacobian",
            json!({"q": vec![0.0; 17]}),
            400,
            "several tips",
        ),
        (
            "/v1/robots/planar_2r/inverse-velocity",
            json!({"q": [0.0, 0.0], "twist": [1.0]}),
            400,
            "twist",
        ),
        (
            "/v1/robots/planar_2r/inverse-velocity",
            json!({"q": [0.0, 0.0], "twist": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], "damping": -1.0}),
            400,
            "damping",
        ),
        (
            "/v1/robots/planar_2r/singularity",
            json!({"q": [0.0, 0.0], "threshold": -0.1}),
            400,
            "threshold",
        ),
        (
            "/v1/robots/planar_2r/static-torque",
            json!({"q": [0.0, 0.0], "wrench": [1.0, 2.0]}),
            400,
            "wrench",
        ),
        (
            "/v1/robots/planar_2r/static-torque",
            json!({"q": [0.0, 0.0], "gravity": "down"}),
            400,
            "gravity",
        ),
        (
            "/v1/robots/planar_2r/compute",
            json!({"q": [0.0, 0.0]}),
            400,
            "at least one",
        ),
        (
            "/v1/robots",
            json!({"name": "x", "urdf": "<robot"}),
            400,
            "invalid URDF",
        ),
        (
            "/v1/robots",
            json!({"name": "bad name!", "urdf": "<robot/>"}),
            400,
            "not a valid robot name",
        ),
        (
            "/v1/robots",
            json!({"name": "fl", "urdf": "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='floating'><parent link='a'/><child link='b'/></joint></robot>", "floating_base": "yes"}),
            400,
            "floating_base: invalid type",
        ),
        (
            "/v1/robots",
            json!({"name": "d", "dh": {"name": "d", "convention": "weird", "joints": []}}),
            400,
            "invalid DH",
        ),
    ];
    for (path, body, status, needle) in &cases {
        let (st, b) = s.post(path, body.clone()).await;
        let msg = b["error"]["message"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert_eq!(st, *status, "{path} {body}: {b}");
        assert!(
            msg.contains(needle),
            "{path} {body}: message `{msg}` lacks `{needle}`"
        );
        assert!(b["error"]["code"].is_string());
    }
    for (raw, needle) in [
        ("{\"q\": [0.0, 1e999]}", ""),
        ("{\"q\": [0.0, NaN]}", ""),
        ("{not json", ""),
    ] {
        let (st, b) = s.post_raw("/v1/robots/planar_2r/fk", raw).await;
        assert_eq!(st, 400, "{raw}: {b}");
        assert!(
            b["error"]["message"]
                .as_str()
                .unwrap_or_default()
                .contains(needle)
        );
    }
    let big = format!("{{\"q\": [{}]}}", vec!["0.0"; 400_000].join(","));
    let (st, b) = s.post_raw("/v1/robots/planar_2r/fk", &big).await;
    assert_eq!(st, 413, "{b}");
    let (st, _) = s.get("/healthz").await;
    assert_eq!(st, 200, "still serving");
    let (st, b) = s
        .post("/v1/robots/planar_2r/fk", json!({"q": [0.0, 0.0]}))
        .await;
    assert_eq!(st, 200, "{b}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn admin_token_guards_the_cache_but_not_compute() {
    let s = start_with(Limits::default(), Some("s3cret")).await;
    let urdf = std::fs::read_to_string(common::robots_dir().join("planar_3r.urdf")).expect("urdf");
    let (st, b) = s
        .post("/v1/robots", json!({"name": "t3r", "urdf": urdf}))
        .await;
    assert_eq!(st, 401, "{b}");
    let r = s
        .client
        .post(format!("{}/v1/robots", s.base))
        .bearer_auth("s3cret")
        .json(&json!({"name": "t3r", "urdf": urdf}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status().as_u16(), 201);
    let r = s
        .client
        .delete(format!("{}/v1/robots/t3r", s.base))
        .bearer_auth("wrong")
        .send()
        .await
        .expect("send");
    assert_eq!(r.status().as_u16(), 401);
    let (st, _) = s
        .post("/v1/robots/t3r/fk", json!({"q": [0.0, 0.0, 0.0]}))
        .await;
    assert_eq!(st, 200);
}

/// The value of the Prometheus sample `name{labels…}` in `text` (0 when absent: a
/// counter not yet incremented is not exported).
fn metric_value(text: &str, name: &str, labels: &[&str]) -> f64 {
    text.lines()
        .filter(|l| {
            l.strip_prefix(name)
                .is_some_and(|rest| rest.starts_with('{') || rest.starts_with(' '))
        })
        .filter(|l| labels.iter().all(|lab| l.contains(lab)))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_readiness_and_metrics() {
    let s = start().await;
    assert_eq!(s.get("/healthz").await.0, 200);
    assert_eq!(s.get("/readyz").await.0, 200);
    // The recorder is process-wide and other tests run beside this one: their
    // requests only add, so what this one sent must show as at least its own.
    let metrics = || async {
        let (st, text) = s.get("/metrics").await;
        assert_eq!(st, 200);
        text
    };
    let before = metrics().await;
    for _ in 0..3 {
        let (st, b) = s
            .post(
                "/v1/robots/planar_2r/fk",
                json!({"q": [[0.0, 0.0], [0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8], [0.9, 1.0], [1.1, 1.2]]}),
            )
            .await;
        assert_eq!(st, 200, "{b}");
    }
    let (st, b) = s
        .post("/v1/robots/no_such_robot/fk", json!({"q": [0.0, 0.0]}))
        .await;
    assert_eq!(st, 404, "{b}");
    let after = metrics().await;
    let grew = |name: &str, labels: &[&str]| {
        metric_value(&after, name, labels) - metric_value(&before, name, labels)
    };
    let ok = ["op=\"fk\"", "transport=\"http\"", "status=\"ok\""];
    assert!(
        grew("kinserve_requests_total", &ok) >= 3.0,
        "three FK requests counted: {after}"
    );
    assert!(
        grew("kinserve_configurations_total", &[]) >= 21.0,
        "their 21 configurations counted: {after}"
    );
    let unknown = [
        "op=\"fk\"",
        "transport=\"http\"",
        "status=\"unknown_robot\"",
    ];
    assert!(
        grew("kinserve_errors_total", &unknown) >= 1.0,
        "the unknown robot counted as an error: {after}"
    );
    assert!(
        grew(
            "kinserve_request_seconds_count",
            &["op=\"fk\"", "transport=\"http\""]
        ) >= 4.0,
        "every FK request timed: {after}"
    );
    let (st, _) = s.get("/nope").await;
    assert_eq!(st, 404);
}

/// Every field of every single-operation body (the properties of its request schema in
/// `/openapi.json`, so that a new field is covered too), and the same field inside
/// `compute`, given a value of the wrong JSON type: a 400 whose message names the
/// field. The single-operation bodies once `#[serde(flatten)]`-ed their part, which lost
/// the path (`invalid type: string "x", expected f64` without `damping`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_typed_field_is_named_in_every_body() {
    let s = start().await;
    let (st, doc) = s.get("/openapi.json").await;
    assert_eq!(st, 200);
    let doc: Value = serde_json::from_str(&doc).expect("openapi.json is JSON");
    let ops = [
        ("fk", "FkBody", "fk"),
        ("jacobian", "JacobianBody", "jacobian"),
        ("inverse-velocity", "VelocityBody", "inverse_velocity"),
        ("singularity", "SingularityBody", "singularity"),
        ("static-torque", "TorqueBody", "static_torque"),
    ];
    let mut checked = 0;
    let mut failures = Vec::new();
    for (path, schema, part) in ops {
        let props = doc["components"]["schemas"][schema]["properties"]
            .as_object()
            .unwrap_or_else(|| panic!("{schema} has properties"));
        assert!(props.contains_key("q"), "{schema} has q");
        assert!(props.len() >= 2, "{schema} has fields besides q");
        for field in props.keys() {
            // A valid body (`twist` is required by inverse-velocity), then the field of
            // the wrong type: an object fits none of them.
            let mut spec = json!({});
            if path == "inverse-velocity" {
                spec["twist"] = json!([0.0, 0.0, 0.0, 0.1, 0.1, 0.0]);
                spec["rows"] = json!(["wx", "wy", "wz", "vx", "vy", "vz"]);
            }
            let mut single = spec.clone();
            single["q"] = json!([0.1, 0.2]);
            single[field] = json!({"wrong": "type"});
            let (st, b) = s
                .post(&format!("/v1/robots/planar_2r/{path}"), single)
                .await;
            let msg = b["error"]["message"].as_str().unwrap_or("");
            if st != 400 || !msg.contains(field.as_str()) {
                failures.push(format!("{path} `{field}`: {st} {b}"));
            }
            checked += 1;
            if field == "q" {
                continue;
            }
            let mut compute = json!({"q": [0.1, 0.2]});
            spec[field] = json!({"wrong": "type"});
            compute[part] = spec;
            let (st, b) = s.post("/v1/robots/planar_2r/compute", compute).await;
            let msg = b["error"]["message"].as_str().unwrap_or("");
            if st != 400 || !msg.contains(&format!("{part}.{field}")) {
                failures.push(format!("compute `{part}.{field}`: {st} {b}"));
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "{checked} fields checked");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Unknown fields are still refused, by name.
    let (st, b) = s
        .post(
            "/v1/robots/planar_2r/fk",
            json!({"q": [0.1, 0.2], "frame": "tip"}),
        )
        .await;
    assert_eq!(st, 400, "{b}");
    assert!(
        b["error"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("frame"),
        "{b}"
    );
    // A body is a JSON object: serde's derived structs would also take the field values
    // as an array, in declaration order.
    for (path, body) in [
        ("fk", json!([[0.1, 0.2], null])),
        ("compute", json!([[0.1, 0.2], {}, null, null, null, null])),
    ] {
        let (st, b) = s.post(&format!("/v1/robots/planar_2r/{path}"), body).await;
        assert_eq!(st, 400, "{path}: {b}");
        let msg = b["error"]["message"].as_str().unwrap_or("");
        assert!(msg.contains("expected a JSON object"), "{path}: {b}");
    }
}

/// Under overload a compute request is shed before its body is read: with the only
/// compute slot busy, even a malformed body gets 503 `overloaded` (not 400), and
/// once the slot is free the same body is judged (400).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overload_sheds_before_reading_the_body() {
    let srv = start_with(
        Limits {
            max_in_flight: 1,
            ..Limits::default()
        },
        None,
    )
    .await;
    let heavy = {
        let client = srv.client.clone();
        let url = format!("{}/v1/robots/long_chain_32/compute", srv.base);
        let q: Vec<Vec<f64>> = (0..4000).map(|i| vec![(i % 7) as f64 * 0.25; 32]).collect();
        let body = json!({
            "q": q,
            "singularity": {},
            "inverse_velocity": {"twist": [0, 0, 0, 0.1, 0, 0]},
        });
        tokio::spawn(async move {
            client
                .post(url)
                .json(&body)
                .send()
                .await
                .map(|r| r.status().as_u16())
        })
    };
    let mut shed = None;
    let t = std::time::Instant::now();
    while t.elapsed() < std::time::Duration::from_secs(20) && !heavy.is_finished() {
        let (status, v) = srv.post_raw("/v1/robots/panda/fk", "{not json").await;
        if status == 503 {
            shed = Some(v);
            break;
        }
        assert_eq!(status, 400, "{v}");
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    let v = match shed {
        Some(v) => v,
        None => panic!(
            "no 503 while the only slot was busy; heavy: {:?}",
            heavy.await
        ),
    };
    assert_eq!(v["error"]["code"], "overloaded", "{v}");
    assert_eq!(heavy.await.expect("join").expect("heavy"), 200);
    let (status, v) = srv.post_raw("/v1/robots/panda/fk", "{not json").await;
    assert_eq!(status, 400, "{v}");
}

/// A client that writes its whole body before it reads anything (as curl and
/// Python's `requests` do) gets the 413 of a body past the limit, not a reset: the
/// server reads the rest of a body whose `Content-Length` is over the limit before
/// answering, and closes the connection after the answer (`api::oversize`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_writes_its_whole_body_first_reads_the_413() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let s = start().await; // a 1 MiB body limit
    let addr = s.base.trim_start_matches("http://").to_string();
    let len = 48 * 1024 * 1024; // far past what the socket buffers hold
    let mut tcp = tokio::net::TcpStream::connect(&addr)
        .await
        .expect("connect");
    let head = format!(
        "POST /v1/robots/planar_2r/fk HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {len}\r\n\r\n"
    );
    tcp.write_all(head.as_bytes()).await.expect("head");
    let chunk = vec![b' '; 1024 * 1024];
    for i in 0..len / chunk.len() {
        tcp.write_all(&chunk)
            .await
            .unwrap_or_else(|e| panic!("the server stopped reading after {i} MiB: {e}"));
    }
    let mut answer = Vec::new();
    tcp.read_to_end(&mut answer).await.expect("the answer");
    let answer = String::from_utf8_lossy(&answer);
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(
        answer.to_ascii_lowercase().contains("connection: close"),
        "{answer}"
    );
    assert!(
        answer.contains("request body exceeds the limit (--max-body-bytes): Content-Length 50331648 > 1048576 bytes"),
        "{answer}"
    );
    // The server serves on.
    let (st, b) = s
        .post("/v1/robots/planar_2r/fk", json!({"q": [0.0, 0.0]}))
        .await;
    assert_eq!(st, 200, "{b}");
}
