//! # kinserve
//!
//! Robot kinematics as a service: batched forward kinematics, geometric Jacobians,
//! pseudo-inverse (damped) joint velocities, singularity analysis and static joint
//! torques over cached robot models (URDF, DH tables).
//!
//! Conventions (frames, row orders, signs) are those of `CONVENTIONS.md`: poses are
//! `base_from_frame`, twists are `[ω; v]`, wrenches `[n; f]`, q lists the actuated
//! joints in depth-first order.
//!
//! # Layout
//! * [`math`] — skew operator, rigid transforms.
//! * [`model`] — the immutable [`RobotModel`], built from URDF ([`model::urdf`]) or
//!   DH tables ([`model::dh`]), validated.
//! * [`workspace`] — per-thread scratch ([`Workspace`]).
//! * [`algo`] — free functions: FK, Jacobian, joint velocity, singularity, statics.
//! * [`batch`] — the CPU pool that runs one computation over many configurations.
//! * [`error`] — the one error enum.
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
pub mod telemetry;
