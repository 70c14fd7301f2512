//! Every integration test in one binary (`cargo test --test integration`; one file's
//! tests: `cargo test --test integration lifecycle::`). One binary links once: after a
//! change of the library its tests rebuild in ~7 s instead of ~18 s for sixteen, and
//! they run in ~11 s instead of ~38 s (their tests share the two test threads), as
//! measured on 2026-12-16 (docs/development.md).

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod dh_vs_rtb;
mod dh_vs_urdf;
mod dockerfile;
mod floating;
mod fuzz_regressions;
mod grpc;
mod http;
mod http_protobuf;
mod identities;
mod ik;
mod inspector;
mod joints_by_name;
mod lifecycle;
mod mjcf;
mod model_validation;
mod motion;
mod notes_2r;
mod openapi;
mod pinocchio;
mod planar;
mod pose_formats;
mod scale_out;
mod shared_store;
mod srdf;
mod statics;
mod store;
mod teaching;
mod transports;
mod velocity_shaping;
