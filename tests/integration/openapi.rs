//! `GET /openapi.json` against the running router, over a real socket: the document is
//! OpenAPI 3.1; it documents exactly the routes the router serves (its table,
//! `kinserve::api::http::routes()`, and probed); every documented request property is
//! accepted, an undocumented one is rejected, a missing required one or a value of the
//! wrong type too; every answer seen has a documented status and matches its schema
//! (with no undocumented property), and the example answers together have every
//! documented answer property.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use kinserve::service::Limits;
use serde_json::{Value, json};

const METHODS: &[&str] = &["GET", "POST", "PUT", "DELETE", "PATCH"];

const UNDOCUMENTED: &str = "undocumented_property";

// ---------- the server ----------

struct Server {
    base: String,
    client: reqwest::Client,
    _stop: tokio::sync::oneshot::Sender<()>,
}

/// An answer: status, content type, body text.
struct Answer {
    status: u16,
    content_type: String,
    text: String,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_str(&self.text).unwrap_or(Value::Null)
    }
}

async fn start_ready(ready: bool) -> Server {
    let (base, stop) = common::start_http(Limits::default(), None, ready).await;
    Server {
        base,
        client: reqwest::Client::new(),
        _stop: stop,
    }
}

async fn start() -> Server {
    start_ready(true).await
}

impl Server {
    /// `body`: JSON sent with `content-type: application/json`.
    async fn call(&self, method: &str, path: &str, body: Option<&Value>) -> Answer {
        let method = reqwest::Method::from_bytes(method.as_bytes()).expect("method");
        let mut req = self.client.request(method, format!("{}{path}", self.base));
        if let Some(b) = body {
            req = req.json(b);
        }
        let r = req.send().await.expect("send");
        let status = r.status().as_u16();
        let content_type = r
            .headers()
            .get(reqwest::header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        Answer {
            status,
            content_type,
            text: r.text().await.expect("text"),
        }
    }

    async fn document(&self) -> Doc {
        let a = self.call("GET", "/openapi.json", None).await;
        assert_eq!(a.status, 200, "{}", a.text);
        assert!(
            a.content_type.starts_with("application/json"),
            "{}",
            a.content_type
        );
        let root: Value = serde_json::from_str(&a.text).expect("the document is JSON");
        Doc { root }
    }
}

// ---------- the document ----------

struct Doc {
    root: Value,
}

/// One documented operation.
struct Op {
    method: String,
    path: String,
    id: String,
    value: Value,
}

impl Doc {
    /// Every operation, as (METHOD, path).
    fn ops(&self) -> Vec<Op> {
        let mut out = Vec::new();
        let paths = self.root["paths"].as_object().expect("paths");
        for (path, item) in paths {
            for (m, op) in item.as_object().expect("path item") {
                if [
                    "get", "put", "post", "delete", "options", "head", "patch", "trace",
                ]
                .contains(&m.as_str())
                {
                    out.push(Op {
                        method: m.to_uppercase(),
                        path: path.clone(),
                        id: op["operationId"].as_str().unwrap_or("").to_string(),
                        value: op.clone(),
                    });
                }
            }
        }
        out
    }

    fn op(&self, id: &str) -> Op {
        self.ops()
            .into_iter()
            .find(|o| o.id == id)
            .unwrap_or_else(|| panic!("no operation `{id}` in the document"))
    }

    /// Follows `$ref`s to a schema.
    fn resolve<'a>(&'a self, mut s: &'a Value) -> &'a Value {
        for _ in 0..32 {
            let Some(r) = s.get("$ref").and_then(Value::as_str) else {
                return s;
            };
            let name = r
                .strip_prefix("#/components/schemas/")
                .unwrap_or_else(|| panic!("unsupported $ref {r}"));
            s = self
                .root
                .pointer(&format!("/components/schemas/{name}"))
                .unwrap_or_else(|| panic!("dangling $ref {r}"));
        }
        panic!("$ref loop")
    }

    /// The object schema inside `s` (through `$ref`, and through a `oneOf`/`anyOf` whose
    /// other branches are not objects, e.g. a nullable part), if there is one.
    fn object_schema<'a>(&'a self, s: &'a Value) -> Option<&'a Value> {
        let s = self.resolve(s);
        if s.get("properties").is_some() || s.get("allOf").is_some() {
            return Some(s);
        }
        let branches = s
            .get("oneOf")
            .or_else(|| s.get("anyOf"))?
            .as_array()
            .expect("oneOf");
        let objects: Vec<&Value> = branches
            .iter()
            .filter_map(|b| self.object_schema(b))
            .collect();
        (objects.len() == 1).then(|| objects[0])
    }

    /// The properties of an object schema, merged through `$ref` and `allOf`.
    fn properties(&self, s: &Value) -> BTreeMap<String, Value> {
        let s = self.resolve(s);
        let mut out = BTreeMap::new();
        if let Some(p) = s.get("properties").and_then(Value::as_object) {
            for (k, v) in p {
                out.insert(k.clone(), v.clone());
            }
        }
        for item in s
            .get("allOf")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            out.extend(self.properties(item));
        }
        out
    }

    fn required(&self, s: &Value) -> BTreeSet<String> {
        let s = self.resolve(s);
        let mut out: BTreeSet<String> = s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_str().map(str::to_string))
            .collect();
        for item in s
            .get("allOf")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            out.extend(self.required(item));
        }
        out
    }

    /// JSON-Schema validation of `v` against `s`, for the keywords this document uses
    /// (an unknown keyword fails, so the checker cannot silently ignore one). `strict`:
    /// objects may hold only documented properties (used for answers).
    fn validate(&self, s: &Value, v: &Value, strict: bool, at: &str) -> Result<(), String> {
        let obj = match s {
            Value::Bool(true) => return Ok(()),
            Value::Bool(false) => return Err(format!("{at}: no value allowed")),
            Value::Object(o) => o,
            _ => return Err(format!("{at}: schema is not an object: {s}")),
        };
        for (k, kv) in obj {
            match k.as_str() {
                "$ref" => self.validate(self.resolve(s), v, strict, at)?,
                "allOf" => {
                    for item in kv.as_array().expect("allOf") {
                        self.validate(item, v, false, at)?;
                    }
                }
                "oneOf" => {
                    let errs: Vec<String> = kv
                        .as_array()
                        .expect("oneOf")
                        .iter()
                        .filter_map(|b| self.validate(b, v, strict, at).err())
                        .collect();
                    let n = kv.as_array().map_or(0, Vec::len);
                    if n - errs.len() != 1 {
                        return Err(format!(
                            "{at}: {v} matches {} of the oneOf branches, not one ({errs:?})",
                            n - errs.len()
                        ));
                    }
                }
                "anyOf" => {
                    let items = kv.as_array().expect("anyOf");
                    if !items
                        .iter()
                        .any(|b| self.validate(b, v, strict, at).is_ok())
                    {
                        return Err(format!("{at}: {v} matches no anyOf branch"));
                    }
                }
                "type" => {
                    let types: Vec<&str> = match kv {
                        Value::String(t) => vec![t.as_str()],
                        Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
                        _ => return Err(format!("{at}: bad type {kv}")),
                    };
                    if !types.iter().any(|t| has_type(v, t)) {
                        return Err(format!("{at}: {v} is not of type {kv}"));
                    }
                }
                "enum" => {
                    if !kv.as_array().expect("enum").contains(v) {
                        return Err(format!("{at}: {v} is not one of {kv}"));
                    }
                }
                "properties" => {
                    if let Value::Object(o) = v {
                        for (name, ps) in kv.as_object().expect("properties") {
                            if let Some(pv) = o.get(name) {
                                self.validate(ps, pv, strict, &format!("{at}.{name}"))?;
                            }
                        }
                    }
                }
                "required" => {
                    if let Value::Object(o) = v {
                        for name in kv.as_array().expect("required") {
                            let name = name.as_str().expect("name");
                            if !o.contains_key(name) {
                                return Err(format!("{at}: required `{name}` missing"));
                            }
                        }
                    }
                }
                "additionalProperties" => {
                    if let Value::Object(o) = v {
                        let known = obj.get("properties").and_then(Value::as_object);
                        for (name, pv) in o {
                            if known.is_some_and(|p| p.contains_key(name)) {
                                continue;
                            }
                            self.validate(kv, pv, strict, &format!("{at}.{name}"))?;
                        }
                    }
                }
                "items" => {
                    if let Value::Array(a) = v {
                        for (i, e) in a.iter().enumerate() {
                            self.validate(kv, e, strict, &format!("{at}[{i}]"))?;
                        }
                    }
                }
                "minItems" | "maxItems" => {
                    if let Value::Array(a) = v {
                        let n = kv.as_u64().expect("count") as usize;
                        let ok = if k == "minItems" {
                            a.len() >= n
                        } else {
                            a.len() <= n
                        };
                        if !ok {
                            return Err(format!("{at}: {} items violate {k} {n}", a.len()));
                        }
                    }
                }
                "minLength" | "maxLength" => {
                    if let Value::String(t) = v {
                        let n = kv.as_u64().expect("count") as usize;
                        let len = t.chars().count();
                        let ok = if k == "minLength" { len >= n } else { len <= n };
                        if !ok {
                            return Err(format!("{at}: length {len} violates {k} {n}"));
                        }
                    }
                }
                "minimum" | "maximum" => {
                    if let Some(x) = v.as_f64() {
                        let b = kv.as_f64().expect("bound");
                        let ok = if k == "minimum" { x >= b } else { x <= b };
                        if !ok {
                            return Err(format!("{at}: {x} violates {k} {b}"));
                        }
                    }
                }
                // Annotations (and `pattern`, which the server checks itself).
                "description" | "title" | "format" | "default" | "examples" | "example"
                | "pattern" | "summary" => {}
                other => return Err(format!("{at}: the checker does not know `{other}`")),
            }
        }
        if strict && v.is_object() && (obj.contains_key("properties") || obj.contains_key("allOf"))
        {
            let documented = self.properties(s);
            for (name, pv) in v.as_object().into_iter().flatten() {
                let Some(ps) = documented.get(name) else {
                    return Err(format!("{at}: undocumented property `{name}`"));
                };
                self.validate(ps, pv, true, &format!("{at}.{name}"))?;
            }
        }
        Ok(())
    }

    /// The request-body schema of an operation.
    fn request_schema<'a>(&self, op: &'a Op) -> Option<&'a Value> {
        op.value
            .pointer("/requestBody/content/application~1json/schema")
    }

    /// Checks an answer against the documentation of `op`: the status is documented,
    /// the content type is, and a JSON body matches its schema without undocumented
    /// properties; an error code is listed in the response's description.
    fn check_answer(&self, op: &Op, a: &Answer, what: &str) {
        let ctx = format!("{} {} ({what})", op.method, op.path);
        let resp = op
            .value
            .pointer(&format!("/responses/{}", a.status))
            .unwrap_or_else(|| {
                panic!(
                    "{ctx}: status {} is not documented; body {}",
                    a.status, a.text
                )
            });
        let Some(content) = resp.get("content").and_then(Value::as_object) else {
            assert!(a.text.is_empty(), "{ctx}: {} documents no body", a.status);
            return;
        };
        let mime = |t: &str| t.split(';').next().unwrap_or("").trim().to_string();
        let (_, media) = content
            .iter()
            .find(|(k, _)| mime(k) == mime(&a.content_type))
            .unwrap_or_else(|| {
                panic!(
                    "{ctx}: content type `{}` not documented for {}",
                    a.content_type, a.status
                )
            });
        if mime(&a.content_type) != "application/json" {
            return;
        }
        let body: Value = serde_json::from_str(&a.text)
            .unwrap_or_else(|e| panic!("{ctx}: not JSON ({e}): {}", a.text));
        if let Err(e) = self.validate(&media["schema"], &body, true, "body") {
            panic!(
                "{ctx}: the {} answer does not match its schema: {e}\n{}",
                a.status,
                short(&a.text)
            );
        }
        if let Some(code) = body.pointer("/error/code").and_then(Value::as_str) {
            let desc = resp["description"].as_str().unwrap_or("");
            assert!(
                desc.contains(&format!("`{code}`")),
                "{ctx}: code `{code}` is not listed for {}: {desc}",
                a.status
            );
        }
    }
}

/// At most 600 characters of a body, for messages.
fn short(text: &str) -> String {
    let mut out: String = text.chars().take(600).collect();
    if out.len() < text.len() {
        out.push('…');
    }
    out
}

fn has_type(v: &Value, t: &str) -> bool {
    match t {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "string" => v.is_string(),
        "array" => v.is_array(),
        "object" => v.is_object(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64() || v.as_f64().is_some_and(|x| x.fract() == 0.0),
        _ => false,
    }
}

fn concrete(path: &str, robot: &str) -> String {
    path.replace("{robot}", robot)
}

// ---------- request examples ----------

/// Valid requests of every operation with a body: (robot, body). Together they must
/// use every documented property (at every level) and no other.
fn examples(op: &str) -> Vec<(&'static str, Value)> {
    let mut out = examples_of(op);
    // Every operation over q: the first 2R example with q outside the limits (±π),
    // warned about (default and explicit) and ignored.
    let over_q = [
        "fk",
        "jacobian",
        "inverse_velocity",
        "singularity",
        "static_torque",
        "frame_velocity",
        "jacobian_derivative",
        "compute",
    ];
    if over_q.contains(&op)
        && let Some((robot, body)) = out.iter().find(|(r, _)| *r == "planar_2r").cloned()
    {
        let rows = |b: &Value| b["q"].as_array().is_some_and(|q| q[0].is_array());
        let q = if rows(&body) {
            json!([[4.0, 0.5], [0.1, -3.5]])
        } else {
            json!([4.0, 0.5])
        };
        for limits in ["warn", "ignore"] {
            let mut b = body.clone();
            b["q"] = q.clone();
            b["limits"] = json!(limits);
            // q̇ and the like keep their shapes; batched parts stay batched.
            out.push((robot, b));
        }
        // Joints by name: the columns reversed with joint_names; joint2 alone with a
        // named state for joint1; an unbatched q as an object.
        let q = body["q"].clone();
        let pick = |f: &dyn Fn(&[Value]) -> Value| match q.as_array() {
            Some(r) if r.first().is_some_and(Value::is_array) => {
                json!(
                    r.iter()
                        .map(|row| f(row.as_array().map_or(&[][..], Vec::as_slice)))
                        .collect::<Vec<_>>()
                )
            }
            Some(r) => f(r),
            None => q.clone(),
        };
        let mut b = body.clone();
        b["q"] = pick(&|r| json!([r[1], r[0]]));
        b["joint_names"] = json!(["joint2", "joint1"]);
        out.push((robot, b));
        let mut b = body.clone();
        b["q"] = pick(&|r| json!([r[1]]));
        b["joint_names"] = json!(["joint2"]);
        b["fill_from"] = json!("middle");
        out.push((robot, b));
        if let Some(r) = q
            .as_array()
            .filter(|r| r.first().is_some_and(Value::is_number))
        {
            let mut b = body.clone();
            b["q"] = json!({"joint2": r[1], "joint1": r[0]});
            out.push((robot, b));
        }
    }
    out
}

fn examples_of(op: &str) -> Vec<(&'static str, Value)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    let urdf = std::fs::read_to_string(dir.join("planar_2r.urdf")).expect("urdf");
    let dh_text = std::fs::read_to_string(dir.join("planar_2r.dh.json")).expect("dh");
    let dh: Value = serde_json::from_str(&dh_text).expect("dh json");
    let q17 = vec![0.1; 17];
    match op {
        "upload" => {
            let mut out = vec![
                ("", json!({"name": "openapi_2r", "urdf": urdf})),
                (
                    "",
                    json!({"name": "openapi_2r", "urdf": urdf, "replace": true}),
                ),
                (
                    "",
                    json!({"name": "openapi_planar_2r", "dh": dh_text, "replace": false}),
                ),
                (
                    "",
                    json!({"name": "openapi_ur5e_mjcf", "mjcf": std::fs::read_to_string(
                        dir.join("ur5e.mjcf")).expect("mjcf")}),
                ),
            ];
            // Every bundled DH table, as an object (they must match the documented
            // `DhTable`), and one with the `offset` none of them uses.
            let mut files: Vec<_> = std::fs::read_dir(&dir)
                .expect("robots")
                .map(|e| e.expect("entry").path())
                .filter(|p| p.to_string_lossy().ends_with(".dh.json"))
                .collect();
            files.sort();
            for f in files {
                let stem = f
                    .file_name()
                    .and_then(|n| n.to_str())
                    .and_then(|n| n.strip_suffix(".dh.json"))
                    .expect("stem")
                    .to_string();
                let table: Value =
                    serde_json::from_str(&std::fs::read_to_string(&f).expect("read"))
                        .expect("dh json");
                out.push(("", json!({"name": format!("openapi_{stem}"), "dh": table})));
            }
            let mut offset = dh.clone();
            offset["joints"][1]["offset"] = json!(0.25);
            out.push(("", json!({"name": "openapi_2r_offset", "dh": offset})));
            out.push((
                "",
                json!({"name": "openapi_2r_srdf", "urdf": urdf, "srdf":
                    r#"<robot name="planar_2r"><group name="arm"><chain base_link="base_link" tip_link="tip"/></group><group_state name="up" group="arm"><joint name="joint1" value="0.3"/></group_state><passive_joint name="joint2"/></robot>"#}),
            ));
            out.push((
                "",
                json!({"name": "openapi_2r_srdf_lenient", "urdf": urdf, "srdf_lenient": true, "srdf":
                    r#"<robot name="planar_2r"><group name="arm"><joint name="joint1"/><joint name="gripper"/></group></robot>"#}),
            ));
            out.push((
                "",
                json!({"name": "openapi_2r_floating", "urdf": urdf, "floating_base": true}),
            ));
            let mut quat_tool = dh.clone();
            quat_tool["tool"] = json!([0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
            out.push(("", json!({"name": "openapi_2r_quat_tool", "dh": quat_tool})));
            out
        }
        "fk" => vec![
            ("planar_2r", json!({"q": [[0.3, -1.1], [0.0, 0.0]]})),
            (
                "planar_2r",
                json!({"q": [0.3, -1.1], "frames": ["base_link", "tip"]}),
            ),
            (
                "planar_2r",
                json!({"q": [[0.3, -1.1], [0.0, 0.0]], "pose_format": "xyzquat"}),
            ),
            (
                "planar_2r",
                json!({"q": [0.3, -1.1], "pose_format": "matrix"}),
            ),
            (
                "planar_2r",
                json!({"q": [[0.3, -1.1]], "frames": ["tip"], "relative_to": "link1"}),
            ),
        ],
        "jacobian" => vec![
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5]], "frame": "tip", "reference": "frame",
                       "rows": ["vx", "vy"], "point": [0.1, 0.0, 0.0]}),
            ),
            ("planar_2r", json!({"q": [0.3, 0.5]})),
            (
                "planar_2r",
                json!({"q": [0.3, 0.5], "frame": "tip", "reference": "link1"}),
            ),
        ],
        "inverse_velocity" => vec![
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5], [0.2, 0.4]], "twist": [0.1, 0.0], "frame": "tip",
                       "rows": ["vx", "vy"], "reference": "base", "damping": 0.01,
                       "rank_tolerance": 1e-6, "nullspace": [0.0, 0.1]}),
            ),
            (
                "dual_arm",
                json!({"q": q17, "frames": ["left_tcp", "right_tcp"], "rows": ["vx", "vy", "vz"],
                       "twist": [0.0, 0.0, 0.1, 0.0, 0.0, -0.1]}),
            ),
            (
                "planar_2r",
                json!({"q": [0.3, 0.5], "twist": [0.1, 0.0], "rows": ["vx", "vy"],
                       "joint_weights": [1.0, 4.0], "task_weights": [1.0, 2.0],
                       "adaptive_damping": {"threshold": 0.1, "max": 0.05},
                       "velocity_limits": [0.5, 0.5], "nullspace_objective": "joint_limits",
                       "nullspace_gain": 0.5}),
            ),
            (
                "dual_arm",
                json!({"q": q17, "frame": "left_tcp", "twist": [0.0, 0.0, 0.1, 0.0, 0.0, -0.1],
                       "velocity_limits": true}),
            ),
            (
                "panda",
                json!({"q": [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02],
                             "twist": [0, 0, 0, 0.05, 0, 0], "group": "arm"}),
            ),
        ],
        "singularity" => vec![
            (
                "planar_2r",
                json!({"q": [[0.4, 0.0], [0.4, 1.0]], "frame": "tip", "rows": ["vx", "vy"],
                       "reference": "frame", "threshold": 1e-3}),
            ),
            (
                "planar_2r",
                json!({"q": [0.4, 1.0], "gradient": true, "ellipsoids": true}),
            ),
        ],
        "static_torque" => vec![
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5]], "wrench": [0, 0, 0, 1, 0, 0], "frame": "tip",
                       "reference": "base", "gravity": true}),
            ),
            (
                "planar_2r",
                json!({"q": [0.3, 0.5], "gravity": [0.0, -9.81, 0.0]}),
            ),
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5], [0.1, 0.2]], "wrench": [[0, 0, 0, 0, 1, 0]],
                       "gravity": false}),
            ),
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5], [0.1, 0.2]], "frame": "tip", "gravity": [0.0, -9.81, 0.0],
                       "payload": {"mass": 2.0, "frame": "tip", "com": [0.05, 0.0, 0.0]},
                       "effort_limits": true,
                       "payload_capacity": {"frame": "link1", "com": [0.1, 0.0, 0.0]}}),
            ),
            (
                // Gravity along the joint axes: no torque per kilogram, an unbounded capacity.
                "planar_2r",
                json!({"q": [0.3, 0.5], "wrench": [0, 0, 0, 1, 0, 0], "payload": {"mass": 1.0},
                       "effort_limits": [50.0, 20.0], "payload_capacity": {}}),
            ),
            (
                // How hard the tip may push along its own x axis (a multiple of 1 N).
                "planar_2r",
                json!({"q": [0.3, 0.5], "effort_limits": [50.0, 20.0],
                       "payload_capacity": {"frame": "tip", "load": [-1.0, 0.0, 0.0],
                                            "reference": "frame"}}),
            ),
        ],
        "frame_velocity" => vec![
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5], [0.2, 0.4]], "qdot": [[0.1, -0.2], [0.0, 1.0]],
                       "frames": ["tip", "link1"], "reference": "frame"}),
            ),
            ("planar_2r", json!({"q": [0.3, 0.5], "qdot": [0.1, 0.2]})),
            (
                "planar_2r",
                json!({"q": [0.3, 0.5], "qdot": [0.1, 0.2], "reference": "link1"}),
            ),
        ],
        "jacobian_derivative" => vec![
            (
                "planar_2r",
                json!({"q": [[0.3, 0.5]], "qdot": [0.1, -0.2], "frame": "tip",
                       "reference": "frame", "rows": ["vx", "vy"], "point": [0.1, 0.0, 0.0]}),
            ),
            ("planar_2r", json!({"q": [0.3, 0.5], "qdot": [0.1, 0.2]})),
        ],
        "ik" => {
            let eye = json!([[1, 0, 0, 1.2], [0, 1, 0, 0.5], [0, 0, 1, 0], [0, 0, 0, 1]]);
            vec![
                (
                    "planar_2r",
                    json!({"targets": [1.2, 0.5, 0.0, 1, 0, 0, 0], "frame": "tip",
                           "rows": ["vx", "vy"], "solutions": 2, "select": "limit_margin",
                           "seeds": [0.3, 0.3], "tolerance": {"position": 1e-7, "orientation": 1e-6},
                           "max_iterations": 20, "max_attempts": 10, "rng_seed": 4}),
                ),
                (
                    "planar_2r",
                    json!({"targets": [eye.clone(), eye], "frames": ["tip"], "rows": ["vx", "vy"],
                           "trajectory": true, "max_step": 1.0, "base": "fixed"}),
                ),
                (
                    "panda",
                    json!({"targets": [0.5, 0.1, 0.4, 0, 1, 0, 0], "group": "arm",
                           "seeds": {"panda_joint4": -2.0}, "seed_fill_from": "ready"}),
                ),
                (
                    "panda",
                    json!({"targets": [[0.5, 0.1, 0.4, 0, 1, 0, 0]], "frame": "panda_hand_tcp",
                           "seeds": [[-2.0]], "seed_joint_names": ["panda_joint4"]}),
                ),
                (
                    "panda",
                    json!({"targets": [0.5, 0.1, 0.4, 0, 1, 0, 0], "group": "arm", "seeds": "ready"}),
                ),
            ]
        }
        "compute" => vec![
            (
                "panda",
                json!({"q": [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7, 0.02],
                       "inverse_velocity": {"twist": [0, 0, 0, 0.05, 0, 0], "group": "arm"}}),
            ),
            (
                "planar_2r",
                json!({
                    "q": [[0.3, 0.5]],
                    "fk": {"frames": ["tip"], "pose_format": "xyzquat", "relative_to": "link1"},
                    "jacobian": {"frame": "tip", "reference": "base", "rows": ["vx", "vy"],
                                 "point": [0, 0, 0]},
                    "inverse_velocity": {"twist": [0.1, 0.0], "frame": "tip", "rows": ["vx", "vy"],
                                         "reference": "base", "damping": 0.0,
                                         "rank_tolerance": 1e-6, "nullspace": [0.0, 0.0],
                                         "joint_weights": [1.0, 2.0], "task_weights": [1.0, 1.0],
                                         "velocity_limits": [1.0, 1.0]},
                    "singularity": {"frame": "tip", "rows": ["vx", "vy"], "reference": "base",
                                    "threshold": 1e-3, "gradient": true, "ellipsoids": true},
                    "static_torque": {"wrench": [0, 0, 0, 1, 0, 0], "frame": "tip",
                                      "reference": "frame", "gravity": [0.0, 0.0, -9.81],
                                      "payload": {"mass": 0.5, "frame": "tip", "com": [0.0, 0.0, 0.0]},
                                      "effort_limits": [100.0, 100.0],
                                      "payload_capacity": {"frame": "tip", "com": [0.0, 0.0, 0.0],
                                                           "load": [0, 0, 0, 0, 0, -9.81],
                                                           "reference": "base"}},
                    "frame_velocity": {"qdot": [0.1, 0.2], "frames": ["tip"], "reference": "base"},
                    "jacobian_derivative": {"qdot": [[0.1, 0.2]], "frame": "tip",
                                            "reference": "base", "rows": ["vx", "vy"],
                                            "point": [0, 0, 0]},
                }),
            ),
            (
                "dual_arm",
                json!({"q": q17, "fk": {}, "jacobian": {"frame": "left_tcp"},
                       "singularity": {"frame": "right_tcp"}, "static_torque": {},
                       "inverse_velocity": {"frames": ["left_tcp", "right_tcp"], "rows": ["vz"],
                                            "twist": [0.1, -0.1],
                                            "adaptive_damping": {"threshold": 0.05, "max": 0.1},
                                            "nullspace_objective": "manipulability",
                                            "nullspace_gain": 1.0}}),
            ),
        ],
        _ => Vec::new(),
    }
}

/// Checks that the property names used by `values` (objects at one level of the
/// requests, or of the answers: `what`) are exactly those documented by `schema`,
/// recursing into object-valued properties.
fn check_coverage(doc: &Doc, schema: &Value, values: &[&Value], at: &str, what: &str) {
    let documented = doc.properties(schema);
    let used: BTreeSet<String> = values
        .iter()
        .filter_map(|v| v.as_object())
        .flat_map(|o| o.keys().cloned())
        .collect();
    let documented_names: BTreeSet<String> = documented.keys().cloned().collect();
    let unused: Vec<_> = documented_names.difference(&used).collect();
    let undocumented: Vec<_> = used.difference(&documented_names).collect();
    assert!(
        unused.is_empty(),
        "{at}: documented properties that no example {what} has (add an example to examples()): {unused:?}"
    );
    assert!(
        undocumented.is_empty(),
        "{at}: example {what}s have undocumented properties: {undocumented:?}"
    );
    for (name, ps) in &documented {
        let Some(os) = doc.object_schema(ps) else {
            continue;
        };
        if doc.properties(os).is_empty() {
            continue;
        }
        let inner: Vec<&Value> = values
            .iter()
            .filter_map(|v| v.get(name))
            .filter(|v| v.is_object())
            .collect();
        check_coverage(doc, os, &inner, &format!("{at}.{name}"), what);
    }
}

fn additional_properties_false(doc: &Doc, s: &Value) -> bool {
    doc.resolve(s).get("additionalProperties") == Some(&Value::Bool(false))
}

// ---------- tests ----------

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_document_is_openapi_3_1_with_resolvable_references() {
    let s = start().await;
    let doc = s.document().await;
    let version = doc.root["openapi"].as_str().expect("openapi version");
    assert!(version.starts_with("3.1."), "openapi {version}");
    assert_eq!(doc.root["info"]["title"], "kinserve");
    assert!(doc.root["info"]["version"].is_string());
    // Every $ref resolves (walk the whole document).
    fn walk(doc: &Doc, v: &Value) {
        match v {
            Value::Object(o) => {
                if o.contains_key("$ref") {
                    doc.resolve(v);
                }
                o.values().for_each(|x| walk(doc, x));
            }
            Value::Array(a) => a.iter().for_each(|x| walk(doc, x)),
            _ => {}
        }
    }
    walk(&doc, &doc.root);
    let ops = doc.ops();
    let ids: BTreeSet<&str> = ops.iter().map(|o| o.id.as_str()).collect();
    assert_eq!(ids.len(), ops.len(), "operation ids are unique and present");
    for op in &ops {
        assert!(
            !op.id.is_empty(),
            "{} {} has no operationId",
            op.method,
            op.path
        );
        let responses = op.value["responses"].as_object().expect("responses");
        assert!(
            responses.keys().any(|k| k.starts_with('2')),
            "{} {} documents no success answer",
            op.method,
            op.path
        );
        for (status, r) in responses {
            assert!(
                r["description"].as_str().is_some_and(|d| !d.is_empty()),
                "{} {} {status}: no description",
                op.method,
                op.path
            );
        }
        // Path parameters are declared.
        let declared: BTreeSet<String> = op.value["parameters"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|p| p["in"] == "path")
            .filter_map(|p| p["name"].as_str().map(str::to_string))
            .collect();
        let in_path: BTreeSet<String> = op
            .path
            .split('/')
            .filter_map(|seg| seg.strip_prefix('{')?.strip_suffix('}'))
            .map(str::to_string)
            .collect();
        assert_eq!(
            declared, in_path,
            "{} {} path parameters",
            op.method, op.path
        );
        // Every documented error status carries the error body.
        for (status, r) in responses {
            if status.starts_with('4') || status.starts_with('5') {
                if op.path == "/readyz" || op.path == "/metrics" {
                    continue;
                }
                assert_eq!(
                    r.pointer("/content/application~1json/schema/$ref"),
                    Some(&json!("#/components/schemas/ErrorResponse")),
                    "{} {} {status}",
                    op.method,
                    op.path
                );
            }
        }
    }
    // Uploads and deletes name the optional admin token.
    for id in ["upload", "delete"] {
        let op = doc.op(id);
        assert_eq!(
            op.value["security"],
            json!([{}, {"admin_token": []}]),
            "{id}"
        );
    }
    assert_eq!(
        doc.root["components"]["securitySchemes"]["admin_token"]["scheme"],
        "bearer"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn documented_routes_are_exactly_the_served_routes() {
    let s = start().await;
    let doc = s.document().await;
    let documented: BTreeSet<(String, String)> = doc
        .ops()
        .iter()
        .map(|o| (o.method.clone(), o.path.clone()))
        .collect();
    // The router's own table (kinserve::api::http::routes(), from which router() is
    // built), so a route added there without documenting it fails here.
    let listed: BTreeSet<(String, String)> = kinserve::api::http::routes()
        .iter()
        .map(|(m, p)| (m.name().to_string(), p.to_string()))
        .collect();
    let missing: Vec<_> = listed.difference(&documented).collect();
    let extra: Vec<_> = documented.difference(&listed).collect();
    assert!(missing.is_empty(), "routes not documented: {missing:?}");
    assert!(
        extra.is_empty(),
        "documented routes the router does not serve: {extra:?}"
    );

    // Every documented route is served: not the fallback 404 `not_found`, not 405.
    // `{robot}` is a robot that does not exist, so nothing changes.
    for op in doc.ops() {
        let path = concrete(&op.path, "no_such_robot");
        let body = (op.method == "POST").then(|| json!({}));
        let a = s.call(&op.method, &path, body.as_ref()).await;
        let code = a.json()["error"]["code"].clone();
        assert!(
            !(a.status == 404 && code == "not_found") && a.status != 405,
            "{} {path}: documented but not served ({} {})",
            op.method,
            a.status,
            a.text
        );
        doc.check_answer(&op, &a, "probe");
        if op.method == "POST" {
            // Without `content-type: application/json`: the documented 415.
            let r = s
                .client
                .post(format!("{}{path}", s.base))
                .body("{}")
                .send()
                .await
                .expect("send");
            let status = r.status().as_u16();
            let content_type = r
                .headers()
                .get(reqwest::header::CONTENT_TYPE)
                .and_then(|v| v.to_str().ok())
                .unwrap_or("")
                .to_string();
            let a = Answer {
                status,
                content_type,
                text: r.text().await.expect("text"),
            };
            assert_eq!(a.status, 415, "{path}: {}", a.text);
            doc.check_answer(&op, &a, "no content type");
        }
    }
    // The methods a documented path does not document are not served (405), so the
    // router's methods on these paths are the documented ones.
    let paths: BTreeSet<String> = doc.ops().iter().map(|o| o.path.clone()).collect();
    for path in &paths {
        for m in METHODS {
            if documented.contains(&(m.to_string(), path.clone())) {
                continue;
            }
            let a = s
                .call(m, &concrete(path, "no_such_robot"), Some(&json!({})))
                .await;
            assert_eq!(
                a.status, 405,
                "{m} {path} is served ({} {}) but not documented",
                a.status, a.text
            );
        }
    }
    // And an unknown path is the fallback.
    let a = s.call("GET", "/v1/nothing-here", None).await;
    assert_eq!(
        (a.status, a.json()["error"]["code"].clone()),
        (404, json!("not_found"))
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn documented_request_properties_are_exactly_the_accepted_ones() {
    let s = start().await;
    let doc = s.document().await;
    let with_body: Vec<Op> = doc
        .ops()
        .into_iter()
        .filter(|o| o.value.get("requestBody").is_some())
        .collect();
    let with_examples: BTreeSet<String> = doc
        .ops()
        .iter()
        .filter(|o| !examples(&o.id).is_empty())
        .map(|o| o.id.clone())
        .collect();
    let body_ids: BTreeSet<String> = with_body.iter().map(|o| o.id.clone()).collect();
    assert_eq!(
        body_ids, with_examples,
        "operations with a request body vs operations with examples()"
    );
    assert_eq!(body_ids.len(), 10, "{body_ids:?}");

    for op in &with_body {
        let schema = doc
            .request_schema(op)
            .unwrap_or_else(|| panic!("{}: no application/json request schema", op.id));
        let ex = examples(&op.id);
        let at = format!("{} {}", op.method, op.path);
        let bodies: Vec<&Value> = ex.iter().map(|(_, b)| b).collect();
        check_coverage(&doc, schema, &bodies, &at, "request");

        // Every example is valid by the document and accepted by the server, and the
        // answer matches its documented schema; together the answers have every
        // documented answer property (so the response schemas, written by hand beside
        // the answer writer, can drift neither way).
        let mut answers: Vec<(u16, Value)> = Vec::new();
        for (robot, body) in &ex {
            if let Err(e) = doc.validate(schema, body, true, "request") {
                panic!("{at}: example request does not match the document: {e}\n{body}");
            }
            let path = concrete(&op.path, robot);
            let a = s.call(&op.method, &path, Some(body)).await;
            assert!(
                a.status == 200 || a.status == 201,
                "{at} on {robot}: a documented request was refused: {} {}\n{body}",
                a.status,
                a.text
            );
            doc.check_answer(op, &a, "example");
            answers.push((a.status, a.json()));
        }
        let status = answers[0].0;
        let answer_schema = op
            .value
            .pointer(&format!(
                "/responses/{status}/content/application~1json/schema"
            ))
            .unwrap_or_else(|| panic!("{at}: no application/json schema for {status}"));
        let values: Vec<&Value> = answers.iter().map(|(_, v)| v).collect();
        check_coverage(
            &doc,
            answer_schema,
            &values,
            &format!("{at} answer"),
            "answer",
        );

        let (robot, first) = &ex[0];
        let path = concrete(&op.path, robot);

        // An undocumented top-level property: the document forbids it, the server too.
        assert!(
            additional_properties_false(&doc, schema),
            "{at}: the request schema should say additionalProperties: false"
        );
        let mut b = first.clone();
        b[UNDOCUMENTED] = json!(1);
        assert!(doc.validate(schema, &b, false, "request").is_err());
        let a = s.call(&op.method, &path, Some(&b)).await;
        assert_eq!(
            a.status, 400,
            "{at}: undocumented property accepted: {}",
            a.text
        );
        assert_eq!(a.json()["error"]["code"], "invalid_json", "{}", a.text);
        doc.check_answer(op, &a, "undocumented property");

        // Nested parts: an undocumented property is refused exactly when the document
        // says so.
        for (name, ps) in doc.properties(schema) {
            let Some(os) = doc.object_schema(&ps) else {
                continue;
            };
            if doc.properties(os).is_empty() {
                continue;
            }
            let Some((robot, with)) = ex.iter().find(|(_, b)| b[&name].is_object()) else {
                continue;
            };
            let mut b = with.clone();
            b[&name][UNDOCUMENTED] = json!(1);
            let a = s
                .call(&op.method, &concrete(&op.path, robot), Some(&b))
                .await;
            if additional_properties_false(&doc, os) {
                assert_eq!(a.status, 400, "{at}: `{name}.{UNDOCUMENTED}` accepted");
            } else {
                assert!(
                    a.status == 200 || a.status == 201,
                    "{at}: `{name}` is documented as open but refused an extra property: {} {}",
                    a.status,
                    a.text
                );
            }
            doc.check_answer(op, &a, "nested undocumented property");
        }

        // Each required property is required.
        for name in doc.required(schema) {
            let (robot, with) = ex
                .iter()
                .find(|(_, b)| b.get(&name).is_some())
                .expect("an example with the required property");
            let mut b = with.clone();
            b.as_object_mut().expect("object").remove(&name);
            let a = s
                .call(&op.method, &concrete(&op.path, robot), Some(&b))
                .await;
            assert_eq!(a.status, 400, "{at}: without `{name}`: {}", a.text);
            doc.check_answer(op, &a, "missing required property");
        }

        // A value of a type the document rejects is rejected by the server.
        for (name, ps) in doc.properties(schema) {
            let wrong = [
                json!({"wrong": true}),
                json!("wrong"),
                json!(12345),
                json!([true]),
            ]
            .into_iter()
            .find(|w| doc.validate(&ps, w, false, &name).is_err())
            .unwrap_or_else(|| panic!("{at}: `{name}` accepts anything"));
            let (robot, with) = ex
                .iter()
                .find(|(_, b)| b.get(&name).is_some())
                .expect("coverage checked above");
            let mut b = with.clone();
            b[&name] = wrong.clone();
            let a = s
                .call(&op.method, &concrete(&op.path, robot), Some(&b))
                .await;
            assert_eq!(
                a.status, 400,
                "{at}: `{name}: {wrong}` is not documented but was accepted: {}",
                a.text
            );
            doc.check_answer(op, &a, "wrong type");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn answers_without_a_body_match_their_schemas() {
    let s = start().await;
    let doc = s.document().await;
    let get = |id: &str| doc.op(id);

    for path in [
        "/v1/robots/planar_2r",
        "/v1/robots/dual_arm",
        "/v1/robots/panda_dh",
    ] {
        let a = s.call("GET", path, None).await;
        assert_eq!(a.status, 200, "{path}: {}", a.text);
        doc.check_answer(&get("get"), &a, path);
    }
    let by_name = s.call("GET", "/v1/robots/planar_2r", None).await.json();
    let id = by_name["id"].as_str().expect("id");
    let a = s.call("GET", &format!("/v1/robots/{id}"), None).await;
    assert_eq!(a.status, 200, "by id: {}", a.text);
    doc.check_answer(&get("get"), &a, "by id");

    let a = s.call("GET", "/v1/robots", None).await;
    assert_eq!(a.status, 200);
    doc.check_answer(&get("list"), &a, "list");
    for name in [
        "healthz",
        "readyz",
        "metrics",
        "openapi",
        "inspector",
        "inspector_js",
        "inspector_css",
    ] {
        let op = get(name);
        let a = s.call("GET", &op.path, None).await;
        assert_eq!(a.status, 200, "{name}: {}", a.text);
        doc.check_answer(&op, &a, name);
    }

    // Upload, then delete: both answers as documented; deleting a bundled robot is
    // the documented 409.
    let (_, upload) = examples("upload").remove(0);
    let a = s.call("POST", "/v1/robots", Some(&upload)).await;
    assert_eq!(a.status, 201, "{}", a.text);
    doc.check_answer(&get("upload"), &a, "upload");
    let a = s.call("DELETE", "/v1/robots/openapi_2r", None).await;
    assert_eq!(a.status, 200, "{}", a.text);
    doc.check_answer(&get("delete"), &a, "delete");
    let a = s.call("DELETE", "/v1/robots/planar_2r", None).await;
    assert_eq!(a.status, 409, "{}", a.text);
    doc.check_answer(&get("delete"), &a, "delete bundled");

    // Errors of the compute endpoints: unknown frame, size mismatch, frame required.
    let cases = [
        (
            "fk",
            "planar_2r",
            json!({"q": [0.0, 0.0], "frames": ["nope"]}),
            404,
        ),
        ("jacobian", "planar_2r", json!({"q": [0.0, 0.0, 0.0]}), 400),
        ("singularity", "dual_arm", json!({"q": vec![0.0; 17]}), 400),
        ("compute", "planar_2r", json!({"q": [0.0, 0.0]}), 400),
    ];
    for (id, robot, body, status) in cases {
        let op = get(id);
        let a = s
            .call("POST", &concrete(&op.path, robot), Some(&body))
            .await;
        assert_eq!(a.status, status, "{id}: {}", a.text);
        doc.check_answer(&op, &a, "error");
    }

    // Not ready: the documented 503 body.
    let starting = start_ready(false).await;
    let a = starting.call("GET", "/readyz", None).await;
    assert_eq!(a.status, 503, "{}", a.text);
    doc.check_answer(&get("readyz"), &a, "starting");
}

/// The document is committed (`docs/openapi.json`) so that a change of the API shows
/// in review as a diff of it: the served document must equal the committed one.
/// After a deliberate change, write it anew with
/// `KINSERVE_WRITE_OPENAPI=1 cargo test --test integration openapi::` and commit the file.
#[test]
fn the_committed_document_is_the_served_one() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/openapi.json");
    let served = format!("{}\n", kinserve::api::http::openapi::document_json());
    assert!(served.len() > 1000, "the document built");
    if std::env::var_os("KINSERVE_WRITE_OPENAPI").is_some() {
        std::fs::write(&path, &served).expect("write docs/openapi.json");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != served {
        let line = committed
            .lines()
            .zip(served.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(served.lines().count()));
        panic!(
            "docs/openapi.json differs from the served document from line {} on \
             (committed: {:?}, served: {:?}); if the API change is deliberate, run \
             `KINSERVE_WRITE_OPENAPI=1 cargo test --test integration openapi::` and commit the file",
            line + 1,
            committed.lines().nth(line),
            served.lines().nth(line)
        );
    }
}
