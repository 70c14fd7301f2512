//! Robotics Toolbox's DH robots as kinserve DH tables: the fixtures of
//! `tools/reference/rtb_dh.py --write tests/fixtures/rtb_dh` (every model of
//! `roboticstoolbox.models.DH`, the Kinova Jaco and Mico with RTB's flipped joint 1:
//! θ = −q + offset) are uploaded to a real server over HTTP, and its FK and base-axes
//! Jacobian at the tool frame must be RTB's `fkine` and `jacob0` (rows reordered to
//! [ω; v]) to 1e-12·(1 + |value|), on HTTP/JSON and gRPC with the same bits. The
//! conformance step runs the same comparison live against the toolbox.

use crate::common::servers::{Servers, nums, same_bits};

use kinserve::api::grpc::pb;
use serde_json::{Value, json};

fn fixtures() -> Vec<Value> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/rtb_dh");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/fixtures/rtb_dh")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| serde_json::from_slice(&std::fs::read(p).expect("read")).expect("json"))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rtb_dh_models_flipped_joints_included_match_the_toolbox() {
    let mut s = Servers::start().await;
    let docs = fixtures();
    assert!(docs.len() >= 20, "only {} RTB DH fixtures", docs.len());
    let mut flipped = Vec::new();
    for doc in &docs {
        let table = &doc["table"];
        let name = table["name"].as_str().expect("name");
        let frame = doc["frame"].as_str().expect("frame");
        if table["joints"]
            .as_array()
            .expect("joints")
            .iter()
            .any(|j| j["flip"] == json!(true))
        {
            flipped.push(name.to_string());
        }
        let r = s
            .http
            .post(format!("{}/v1/robots", s.base))
            .json(&json!({"name": name, "dh": table}))
            .send()
            .await
            .expect("upload");
        assert_eq!(
            r.status().as_u16(),
            201,
            "{name}: {}",
            r.text().await.unwrap_or_default()
        );
        let cases = doc["cases"].as_array().expect("cases");
        let qs: Vec<Value> = cases.iter().map(|c| c["q"].clone()).collect();
        let fk = s.ok(name, "fk", &json!({"q": qs, "frames": [frame]})).await;
        let jac = s
            .ok(
                name,
                "jacobian",
                &json!({"q": qs, "frame": frame, "reference": "base"}),
            )
            .await;
        let (poses, jacobians) = (nums(&fk["poses"]), nums(&jac["jacobians"]));
        let (want_p, want_j): (Vec<f64>, Vec<f64>) = (
            cases.iter().flat_map(|c| nums(&c["pose"])).collect(),
            cases.iter().flat_map(|c| nums(&c["jacobian"])).collect(),
        );
        for (what, got, want) in [("pose", &poses, &want_p), ("jacobian", &jacobians, &want_j)] {
            assert_eq!(got.len(), want.len(), "{name} {what}");
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                assert!(
                    (g - w).abs() <= 1e-12 * (1.0 + w.abs()),
                    "{name} {what}[{i}]: kinserve {g}, RTB {w}"
                );
            }
        }
        // gRPC: the same bits.
        let flat: Vec<f64> = qs.iter().flat_map(nums).collect();
        let g = s
            .grpc
            .jacobian(pb::JacobianRequest {
                robot: name.into(),
                q: flat,
                batch_size: u32::try_from(cases.len()).expect("batch"),
                frame: frame.into(),
                ..Default::default()
            })
            .await
            .expect("grpc jacobian")
            .into_inner()
            .jacobian
            .expect("jacobian");
        same_bits(&format!("{name} gRPC jacobian"), &g.jacobians, &jacobians);
    }
    assert_eq!(
        flipped,
        ["rtb_jaco", "rtb_mico"],
        "the models with flipped joints"
    );
    s.stop().await;
}
