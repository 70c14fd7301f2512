//! What is sent: the robot's description as the load needs it, the resolved request
//! shape ([`Workload`]) with the answer sizes it implies, and the random
//! configurations (seeded, within the joint limits).

use crate::args::{Args, Extra, Op, Part, PoseFormatArg};

/// Number of distinct random batches (request bodies) cycled through.
pub(crate) const DISTINCT_BATCHES: usize = 8;
/// Twist of the inverse-velocity requests (broadcast to every configuration).
pub(crate) const TWIST: [f64; 6] = [0.0, 0.0, 0.0, 0.05, 0.0, 0.0];
/// Joint velocities (rad/s, m/s) of the frame-velocity and Jacobian-derivative
/// requests: this pattern repeated over the n joints ([`qdot`]), one n-vector
/// broadcast to every configuration.
pub(crate) const QDOT: [f64; 4] = [0.2, -0.1, 0.3, -0.25];

/// The q̇ of `n` joints: [`QDOT`] repeated.
pub(crate) fn qdot(n: usize) -> Vec<f64> {
    QDOT.iter().copied().cycle().take(n).collect()
}

/// What the load needs to know about the robot.
#[derive(Debug, Clone)]
pub(crate) struct RobotInfo {
    pub(crate) dof: usize,
    /// (lower, upper) per actuated joint, in q order; `None` when unlimited.
    pub(crate) limits: Vec<(Option<f64>, Option<f64>)>,
    pub(crate) tips: Vec<String>,
}

/// The resolved request shape (the same for every transport).
#[derive(Debug, Clone)]
pub(crate) struct Workload {
    pub(crate) op: Op,
    pub(crate) robot: String,
    pub(crate) batch: usize,
    pub(crate) dof: usize,
    /// FK (and frame-velocity) frames sent (`None`: every tip).
    pub(crate) fk_frames: Option<Vec<String>>,
    /// Number of FK (and frame-velocity) frames answered (K).
    pub(crate) fk_count: usize,
    /// Frame of the Jacobian / velocity / singularity / Jacobian-derivative parts
    /// (`None`: the single tip).
    pub(crate) frame: Option<String>,
    /// The `--with` options (their values: [`Extras`]).
    pub(crate) with: Vec<Extra>,
    /// How FK answers write poses.
    pub(crate) pose_format: PoseFormatArg,
}

/// The values the `--with` options send (one place for every transport).
pub(crate) struct Extras;

impl Extras {
    /// Adaptive damping: threshold ε and the largest λ.
    pub(crate) const ADAPTIVE_DAMPING: (f64, f64) = (0.05, 0.1);
    /// Task weights of the six rows (angular, then linear).
    pub(crate) const TASK_WEIGHTS: [f64; 6] = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
    /// The payload: mass (kg) and its centre in the frame's axes (m).
    pub(crate) const PAYLOAD: (f64, [f64; 3]) = (1.5, [0.0, 0.0, 0.1]);

    /// Joint weights of n joints: 1, 2, 1, 2, …
    pub(crate) fn joint_weights(n: usize) -> Vec<f64> {
        (0..n).map(|i| if i % 2 == 0 { 1.0 } else { 2.0 }).collect()
    }
}

impl Workload {
    /// Whether `--with e` was given.
    pub(crate) fn has(&self, e: Extra) -> bool {
        self.with.contains(&e)
    }
}

/// What the response checks compare against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Expect {
    pub(crate) batch: usize,
    /// Values in the result arrays (gRPC, HTTP protobuf, in process).
    pub(crate) typed: usize,
    /// JSON scalars in an HTTP/JSON answer: at least `json`, at most `json` +
    /// `json_slack`.
    pub(crate) json: usize,
    pub(crate) json_slack: usize,
}

impl Workload {
    /// The workload of `args` on a robot described by `info` (`None` for `--op
    /// health`, which sends no configurations), with its [`DISTINCT_BATCHES`] batches
    /// of configurations. Without `--frame`, on a robot with several tips, the
    /// operations that take one frame use the first tip (said on stderr); FK and
    /// frame velocity take every tip.
    pub(crate) fn resolve(args: &Args, info: Option<&RobotInfo>) -> (Workload, Vec<Vec<f64>>) {
        let Some(info) = info else {
            let w = Workload {
                op: args.op,
                robot: args.robot.clone(),
                batch: 1,
                dof: 0,
                fk_frames: None,
                fk_count: 0,
                frame: None,
                with: Vec::new(),
                pose_format: crate::args::PoseFormatArg::Matrix,
            };
            return (w, Vec::new());
        };
        let batch = args.batch as usize;
        let frame = args.frame.clone().or_else(|| {
            // Static torque takes one with a payload or a capacity (at the frame).
            let at_frame =
                args.with.contains(&Extra::Payload) || args.with.contains(&Extra::Capacity);
            let one_frame = !matches!(args.op, Op::Fk | Op::FrameVelocity)
                && (args.op != Op::StaticTorque || at_frame);
            (info.tips.len() > 1 && one_frame)
                .then(|| info.tips.first().cloned())
                .flatten()
        });
        if args.frame.is_none()
            && let Some(f) = &frame
        {
            eprintln!(
                "kinserve-load: {} has {} tips ({}); using frame {f} (set --frame to choose)",
                args.robot,
                info.tips.len(),
                info.tips.join(", ")
            );
        }
        let fk_frames = args.frame.clone().map(|f| vec![f]);
        let w = Workload {
            op: args.op,
            robot: args.robot.clone(),
            batch,
            dof: info.dof,
            fk_count: fk_frames.as_ref().map_or(info.tips.len(), Vec::len),
            fk_frames,
            frame,
            with: args.with.clone(),
            pose_format: args.pose_format,
        };
        let batches = random_batches(info, batch, args.seed, DISTINCT_BATCHES);
        (w, batches)
    }

    /// Length of a part's main result array (gRPC and in process).
    pub(crate) fn typed_len(&self, p: Part) -> usize {
        let (b, n) = (self.batch, self.dof);
        match p {
            Part::Fk => b * self.fk_count * self.pose_format.width(),
            Part::Jacobian => b * 6 * n,
            Part::Velocity | Part::Torque => b * n,
            Part::Singularity => b * 6.min(n),
            Part::FrameVelocity => b * self.fk_count * 6,
            // J̇ and the drift J̇q̇ (all six rows).
            Part::JacobianDerivative => b * (6 * n + 6),
            // q per target.
            Part::Ik => b * n,
        }
    }

    /// Number of JSON scalars (numbers, booleans, nulls) of a part in an HTTP answer
    /// (the least: see [`Workload::json_slack`]).
    pub(crate) fn json_scalars(&self, p: Part) -> usize {
        let (b, n, m) = (self.batch, self.dof, 6);
        let k = m.min(n);
        let with = |e: Extra, count: usize| if self.has(e) { count } else { 0 };
        match p {
            Part::Fk => b * self.fk_count * self.pose_format.width(),
            Part::Jacobian => b * m * n,
            // qdot, rank, sigma_min, residual per configuration; damping once; the
            // applied damping, the velocity-limit scale per configuration.
            Part::Velocity => {
                b * (n + 3) + 1 + with(Extra::AdaptiveDamping, b) + with(Extra::VelocityLimits, b)
            }
            // threshold once; singular values, manipulability, condition number,
            // singular flag, lost direction, null motion (and det when square); the
            // gradient, the k ellipsoid axes of m values.
            Part::Singularity => {
                1 + b * (k + 3 + m + n + usize::from(m == n))
                    + with(Extra::Gradient, b * n)
                    + with(Extra::Ellipsoids, b * k * m)
            }
            // torque and gravity torque (gravity is on without a wrench), gravity vector;
            // the payload torque; the load ratios, largest ratio and within flag (with
            // effort limits or a capacity), the capacity.
            Part::Torque => {
                let rated = self.has(Extra::EffortLimits) || self.has(Extra::Capacity);
                2 * b * n
                    + 3
                    + with(Extra::Payload, b * n)
                    + if rated { b * n + 2 * b } else { 0 }
                    + with(Extra::Capacity, b)
            }
            // K twists per configuration.
            Part::FrameVelocity => b * self.fk_count * 6,
            // J̇ (m×n) and the drift (m) per configuration.
            Part::JacobianDerivative => b * (m * n + m),
            // the two tolerances; per target q, converged, both errors, iterations,
            // attempts.
            Part::Ik => 2 + b * (n + 5),
        }
    }

    pub(crate) fn expected_typed(&self) -> usize {
        self.op.parts().iter().map(|&p| self.typed_len(p)).sum()
    }

    pub(crate) fn expected_json(&self) -> usize {
        self.op.parts().iter().map(|&p| self.json_scalars(p)).sum()
    }

    /// JSON values beyond [`Workload::expected_json`] that an answer may have: names
    /// that are `null` when nothing binds (the velocity limit's joint, the capacity's).
    pub(crate) fn json_slack(&self) -> usize {
        let parts = self.op.parts();
        let b = self.batch;
        let mut slack = 0;
        if parts.contains(&Part::Velocity) && self.has(Extra::VelocityLimits) {
            slack += b;
        }
        if parts.contains(&Part::Torque) && self.has(Extra::Capacity) {
            slack += b;
        }
        slack
    }

    /// What every answer is checked against.
    pub(crate) fn expect(&self) -> Expect {
        Expect {
            batch: self.batch,
            typed: self.expected_typed(),
            json: self.expected_json(),
            json_slack: self.json_slack(),
        }
    }
}

/// SplitMix64: a small, seeded, reproducible generator.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `count` batches of `batch` random configurations within the joint limits
/// (unlimited joints in [-π, π]).
pub(crate) fn random_batches(
    info: &RobotInfo,
    batch: usize,
    seed: u64,
    count: usize,
) -> Vec<Vec<f64>> {
    let mut rng = SplitMix(seed);
    (0..count)
        .map(|_| {
            let mut q = Vec::with_capacity(batch * info.dof);
            for _ in 0..batch {
                for &(lo, hi) in &info.limits {
                    let (lo, hi) = match (lo, hi) {
                        (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => {
                            (lo, hi)
                        }
                        _ => (-std::f64::consts::PI, std::f64::consts::PI),
                    };
                    q.push(lo + (hi - lo) * rng.unit());
                }
            }
            q
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn info() -> RobotInfo {
        RobotInfo {
            dof: 3,
            limits: vec![
                (Some(-1.0), Some(2.0)),
                (None, None),
                (Some(0.0), Some(0.0)),
            ],
            tips: vec!["tip".into()],
        }
    }

    #[test]
    fn random_configurations_stay_within_limits() {
        let info = info();
        let b = random_batches(&info, 100, 7, 2);
        assert_eq!(b.len(), 2);
        assert_ne!(b[0], b[1]);
        assert_eq!(b, random_batches(&info, 100, 7, 2));
        for q in b[0].chunks(3) {
            assert!((-1.0..=2.0).contains(&q[0]));
            assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&q[1]));
            assert_eq!(q[2], 0.0);
        }
    }

    #[test]
    fn qdot_repeats_the_pattern() {
        assert_eq!(qdot(0), Vec::<f64>::new());
        assert_eq!(qdot(3), QDOT[..3].to_vec());
        let q = qdot(7);
        assert_eq!((q.len(), &q[..4], &q[4..]), (7, &QDOT[..], &QDOT[..3]));
    }

    #[test]
    fn expected_counts() {
        let w = Workload {
            op: Op::Compute,
            robot: "r".into(),
            batch: 10,
            dof: 6,
            fk_frames: None,
            fk_count: 2,
            frame: None,
            with: Vec::new(),
            pose_format: crate::args::PoseFormatArg::Matrix,
        };
        assert_eq!(w.expected_typed(), 10 * 2 * 16 + 10 * 36 + 10 * 6 + 10 * 6);
        // singularity: threshold + B * (k + 3 + m + n + det)
        assert_eq!(
            w.json_scalars(Part::Singularity),
            1 + 10 * (6 + 3 + 6 + 6 + 1)
        );
        assert_eq!(w.json_scalars(Part::Torque), 2 * 60 + 3);
        assert_eq!(w.json_scalars(Part::Velocity), 10 * 9 + 1);
        // K×6 twists; 6×n J̇ and 6 drift values per configuration.
        assert_eq!(w.typed_len(Part::FrameVelocity), 10 * 2 * 6);
        assert_eq!(w.json_scalars(Part::FrameVelocity), 10 * 2 * 6);
        assert_eq!(w.typed_len(Part::JacobianDerivative), 10 * (36 + 6));
        assert_eq!(w.json_scalars(Part::JacobianDerivative), 10 * (36 + 6));
        let jd = Workload {
            op: Op::JacobianDerivative,
            ..w.clone()
        };
        assert_eq!((jd.expected_typed(), jd.expected_json()), (420, 420));
        assert_eq!(
            w.expect(),
            Expect {
                batch: 10,
                typed: w.expected_typed(),
                json: w.expected_json(),
                json_slack: 0,
            }
        );
    }

    #[test]
    fn expected_counts_with_options() {
        let w = |op: Op, with: Vec<Extra>| Workload {
            op,
            robot: "r".into(),
            batch: 10,
            dof: 7,
            fk_frames: None,
            fk_count: 1,
            frame: None,
            with,
            pose_format: crate::args::PoseFormatArg::Matrix,
        };
        let plain = w(Op::Compute, vec![]);
        let all = w(
            Op::Compute,
            vec![
                Extra::Gradient,
                Extra::Ellipsoids,
                Extra::Payload,
                Extra::Capacity,
            ],
        );
        // gradient B·n, ellipsoids B·k·m; payload torque B·n, ratios B·n + 2B, capacity B
        assert_eq!(
            all.expected_json() - plain.expected_json(),
            70 + 10 * 6 * 6 + 70 + (70 + 20) + 10
        );
        // the capacity's joint may be `null`
        assert_eq!((plain.json_slack(), all.json_slack()), (0, 10));
        assert_eq!(all.expected_typed(), plain.expected_typed());
        let v = w(
            Op::InverseVelocity,
            vec![Extra::AdaptiveDamping, Extra::VelocityLimits],
        );
        assert_eq!(v.expected_json(), 10 * (7 + 3) + 1 + 10 + 10);
        assert_eq!(v.json_slack(), 10);
        // xyzquat poses: 7 numbers instead of 16.
        let quat = Workload {
            pose_format: PoseFormatArg::Xyzquat,
            ..w(Op::Fk, vec![])
        };
        assert_eq!((quat.expected_typed(), quat.expected_json()), (70, 70));
        let limits = w(Op::StaticTorque, vec![Extra::EffortLimits]);
        assert_eq!(limits.expected_json(), 2 * 70 + 3 + 70 + 20);
        assert_eq!(limits.json_slack(), 0);
    }

    #[test]
    fn with_options_need_their_part() {
        use crate::args::check_extras;
        assert!(check_extras(Op::Compute, &[Extra::Gradient, Extra::Capacity]).is_ok());
        let e = check_extras(Op::Fk, &[Extra::Gradient]).expect_err("no singularity part");
        assert_eq!(
            e,
            "--with gradient is an option of Singularity, which --op fk has not"
        );
        assert!(check_extras(Op::Compute, &[Extra::Weights]).is_err());
        assert!(
            check_extras(
                Op::InverseVelocity,
                &[Extra::Manipulability, Extra::JointLimits]
            )
            .is_err()
        );
    }

    #[test]
    fn resolved_workloads() {
        let args = |a: &[&str]| {
            crate::args::Args::try_parse_from(
                std::iter::once("kinserve-load").chain(a.iter().copied()),
            )
            .expect("parses")
        };
        let two_tips = RobotInfo {
            tips: vec!["left".into(), "right".into()],
            ..info()
        };
        // FK: every tip, no frame.
        let (w, b) = Workload::resolve(&args(&["--batch", "4", "--seed", "9"]), Some(&two_tips));
        assert_eq!((w.batch, w.dof, w.fk_count), (4, 3, 2));
        assert_eq!((w.fk_frames, w.frame), (None, None));
        assert_eq!(b.len(), DISTINCT_BATCHES);
        assert!(b.iter().all(|q| q.len() == 4 * 3));
        assert_eq!(b, random_batches(&two_tips, 4, 9, DISTINCT_BATCHES));
        // One frame: the first tip unless --frame.
        let (w, _) = Workload::resolve(&args(&["--op", "jacobian"]), Some(&two_tips));
        assert_eq!(w.frame.as_deref(), Some("left"));
        let (w, _) = Workload::resolve(&args(&["--op", "jacobian"]), Some(&info()));
        assert_eq!(w.frame, None);
        let (w, _) = Workload::resolve(&args(&["--op", "jacobian-derivative"]), Some(&two_tips));
        assert_eq!(w.frame.as_deref(), Some("left"));
        // Frame velocity: every tip, as FK.
        let (w, _) = Workload::resolve(&args(&["--op", "frame-velocity"]), Some(&two_tips));
        assert_eq!((w.fk_frames, w.fk_count, w.frame), (None, 2, None));
        let (w, _) = Workload::resolve(
            &args(&["--op", "frame-velocity", "--frame", "right"]),
            Some(&two_tips),
        );
        assert_eq!(
            (w.fk_frames, w.fk_count),
            (Some(vec!["right".to_string()]), 1)
        );
        let (w, _) = Workload::resolve(&args(&["--frame", "right"]), Some(&two_tips));
        assert_eq!(w.fk_frames, Some(vec!["right".to_string()]));
        assert_eq!((w.fk_count, w.frame.as_deref()), (1, Some("right")));
        // Static torque: no frame, unless a payload or capacity is asked for.
        let (w, _) = Workload::resolve(&args(&["--op", "static-torque"]), Some(&two_tips));
        assert_eq!(w.frame, None);
        let (w, _) = Workload::resolve(
            &args(&["--op", "static-torque", "--with", "effort-limits,capacity"]),
            Some(&two_tips),
        );
        assert_eq!(w.frame.as_deref(), Some("left"));
        assert_eq!(w.with, vec![Extra::EffortLimits, Extra::Capacity]);
        // Health: nothing to send.
        let (w, b) = Workload::resolve(&args(&["--op", "health"]), None);
        assert_eq!((w.batch, w.dof, w.fk_count, b.len()), (1, 0, 0, 0));
        assert_eq!(
            w.expect(),
            Expect {
                batch: 1,
                typed: 0,
                json: 0,
                json_slack: 0,
            }
        );
    }
}
