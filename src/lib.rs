//! # kinserve
//!
//! Robot kinematics as a service: batched forward kinematics, geometric Jacobians,
//! pseudo-inverse (damped) joint velocities, singularity analysis and static joint
//! torques over cached robot models (URDF, DH tables).
//!
//! Conventions (frames, row orders, signs) are those of `docs/conventions.md`: poses
//! are `base_from_frame`, twists are `[ω; v]`, wrenches `[n; f]`, q lists the actuated
//! joints in depth-first order.
//!
//! # Layout
//! Every module, each listed after the modules it uses (`tools/check_cycles.py`
//! checks that no two modules import each other):
//! * [`error`] — the one error enum, [`Error`].
//! * [`math`] — the skew operator, rigid transforms ([`math::Pose`]) and the same
//!   transforms on lanes ([`math::PoseL`]).
//!   * `math::lanes` — the same arithmetic on one value or four at once, a four-lane
//!     sin/cos (crate-internal, also reachable as `algo::lanes`).
//! * [`model`] — the immutable [`RobotModel`], its joints and frames, loaded by format.
//!   * `model::numbers` — the number and vector attributes of the XML formats.
//!   * `model::tree` — builds and validates a model from links and joints.
//!   * [`model::urdf`] — URDF → model.
//!   * [`model::mjcf`] — MJCF (MuJoCo) → model.
//!   * [`model::dh`] — DH tables → model.
//!   * [`model::srdf`] — SRDF groups, named states and passive joints.
//! * [`workspace`] — per-thread scratch ([`Workspace`]).
//! * [`algo`] — the computations as free functions:
//!   * [`algo::fk`] — forward kinematics, one configuration or four.
//!   * [`algo::jacobian`] — geometric Jacobians, row selections and references.
//!   * [`algo::statics`] — τ = Jᵀw and the gravity-holding torque.
//!   * [`algo::jacobi`] — the one-sided Jacobi SVD of small matrices.
//!   * [`algo::linalg`] — SVD (Jacobi or faer) and damped least squares.
//!   * [`algo::singularity`] — singular values, rank, manipulability, null space.
//!   * [`algo::velocity`] — joint velocities from a twist (pseudo-inverse or damped).
//!   * [`algo::motion`] — frame twists, Jacobian time derivatives and their drift.
//!   * [`algo::ik`] — position IK (damped least squares, restarts, verification);
//!     `algo::ik::closed`, the closed forms of UR-type and spherical-wrist arms.
//! * [`batch`] — the CPU pool that runs one computation over many configurations.
//! * [`registry`] — the model cache, by name and by content id.
//! * [`store`] — the model store: uploads written durably before they are answered
//!   (`--model-store`), the [`store::ModelStore`] seam and its directory implementation.
//!   * [`store::restore`] — the store's records into the cache at start.
//!   * [`store::shared`] — the store shared by replicas through Redis (`--shared-store`).
//! * [`conformance`] — comparison against the Pinocchio reference fixtures.
//! * [`auth`] — the admin-token check shared by both transports.
//! * [`telemetry`] — the Prometheus recorder.
//! * [`service`] — the transport-free layer: typed requests → checks → plan → batch → results.
//!   * `service::op` — the operations, declared once (names, part keys, paths).
//!   * `service::request` — the typed requests a transport decodes into.
//!   * `service::results` — the typed results a transport encodes.
//!   * `service::plan` — a request resolved against a model, run over a batch, unpacked.
//!   * `service::ik` — IK requests checked and their targets run on the CPU pool.
//! * [`api`] — the transports over the service:
//!   * [`api::errors`] — the one table of error codes (HTTP status, gRPC code, meaning).
//!   * [`api::json`] — batched JSON arrays in and out without intermediate values.
//!   * [`api::wire`] — the protobuf messages, their codec (`api::wire::codec`) and
//!     every proto ↔ domain conversion.
//!   * [`api::grpc_bulk`] — the bulk gRPC methods, kept out of tonic's buffers.
//!   * [`api::small_frames`] — small gRPC answers in one `writev`.
//!   * [`api::linger`] — connections that close without resetting unread data.
//!   * [`api::oversize`] — 413 answers an HTTP client gets to read.
//!   * [`api::http`] — HTTP/JSON (axum): robots, kinematics, operations, bodies,
//!     answers and the OpenAPI document (`api::http::openapi`).
//!   * [`api::grpc`] — gRPC (tonic): robots, kinematics, stream; health and reflection.
//! * [`server`] — starts and stops the whole server (used by `main.rs` and the tests).
//!
//! # Example
//! ```
//! use kinserve::{algo, model::urdf::parse_urdf, Workspace};
//! let urdf = r#"<robot name="r1">
//!   <link name="base"/><link name="tip"/>
//!   <joint name="j1" type="revolute">
//!     <parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
//!     <limit lower="-3" upper="3" effort="1" velocity="1"/>
//!   </joint></robot>"#;
//! let model = parse_urdf(urdf).unwrap();
//! let mut ws = Workspace::new(&model);
//! algo::forward_kinematics(&model, &mut ws, &[std::f64::consts::FRAC_PI_2]).unwrap();
//! let tip = model.frame_id("tip").unwrap();
//! let pose = algo::frame_pose(&model, &ws, tip);
//! assert!((pose.rot[(1, 0)] - 1.0).abs() < 1e-15); // x axis now points along base y
//! ```

pub mod algo;
pub mod batch;
pub mod error;
pub mod math;
pub mod model;
pub mod workspace;

pub use error::{Error, Result};
pub use model::RobotModel;
pub use workspace::Workspace;
pub mod api;
pub mod auth;
pub mod conformance;
pub mod registry;
pub mod server;
pub mod service;
pub mod store;
pub mod telemetry;
