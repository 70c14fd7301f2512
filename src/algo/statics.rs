//! Statics: τ = Jᵀw and the gravity-holding torque.

use nalgebra::{Matrix6xX, Vector3};

use crate::model::{JointType, RobotModel};
use crate::workspace::Workspace;

/// Standard gravity in the base frame (m/s²).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// τ = Jᵀ w, written into `tau` (nv values).
///
/// * `j` — 6×nv Jacobian in the reference the wrench is expressed in.
/// * `wrench` — w = [n; f], moment about the frame's point and force, that the robot
///   exerts on the environment.
pub fn wrench_torque(j: &Matrix6xX<f64>, wrench: &[f64; 6], tau: &mut [f64]) {
    for (t, col) in tau.iter_mut().zip(j.column_iter()) {
        *t = col.iter().zip(wrench).map(|(a, b)| a * b).sum();
    }
}

/// The torque the motors must apply to hold the robot still under gravity `g` (base
/// frame, m/s²): τ_g = −Σ_links J_{v,c}ᵀ m g, Pinocchio's
/// `computeGeneralizedGravity`. One backward O(n) pass over subtree masses and
/// first moments; requires [`super::forward_kinematics`] at the configuration.
/// Writes `tau` (nv values). A ball's three entries are the torques about its moving
/// x, y, z axes; so a free-flyer's six are the force along the parent's (the world's)
/// x, y, z that holds the whole subtree up (−M g) and the torque about the body's
/// axes.
pub fn gravity_torque(model: &RobotModel, ws: &mut Workspace, g: &Vector3<f64>, tau: &mut [f64]) {
    tau.iter_mut().for_each(|t| *t = 0.0);
    let nj = model.joints.len();
    for k in 0..nj {
        let j = &model.joints[k];
        let pose = ws.base_from_joint[k].to_pose();
        ws.subtree_mass[k] = j.mass;
        ws.subtree_moment[k] = pose.rot * j.first_moment + pose.pos * j.mass;
    }
    for k in (0..nj).rev() {
        let j = &model.joints[k];
        let pose = ws.base_from_joint[k].to_pose();
        let mass = ws.subtree_mass[k];
        let moment = ws.subtree_moment[k];
        if j.jtype == JointType::Ball {
            let n = (moment - pose.pos * mass).cross(g);
            for a in 0..3 {
                tau[j.v_index + a] -= pose.rot.column(a).dot(&n);
            }
        } else {
            let z: Vector3<f64> = pose.rot.column(2).into_owned();
            let t = if j.jtype.is_rotational() {
                -z.dot(&(moment - pose.pos * mass).cross(g))
            } else {
                -mass * z.dot(g)
            };
            tau[j.v_index] += j.multiplier * t;
        }
        if let Some(p) = j.parent {
            ws.subtree_mass[p] += mass;
            ws.subtree_moment[p] += moment;
        }
    }
}

/// The torque per kilogram of a point mass: u = −J_vᵀ g (N·m/kg or N/kg per joint),
/// so a mass m at the point adds τ_p = m·u, the gravity-holding torque of a link of
/// that mass at that point (the sign convention of [`gravity_torque`]).
///
/// * `j` — the 6×nv Jacobian of the point in **base** axes (rows 3–5 linear).
/// * `g` — gravity (base frame, m/s²).
pub fn torque_per_kg(j: &Matrix6xX<f64>, g: &Vector3<f64>, u: &mut [f64]) {
    for (u, col) in u.iter_mut().zip(j.column_iter()) {
        *u = -(col[3] * g.x + col[4] * g.y + col[5] * g.z);
    }
}

/// The load ratios |τ_i| / τ_max,i of `tau` under the limits `limits` (each > 0),
/// written into `ratio`; returns the largest and the first joint (q index) that has it.
pub fn load_ratios(tau: &[f64], limits: &[f64], ratio: &mut [f64]) -> (f64, usize) {
    let mut best = (f64::NEG_INFINITY, 0);
    for (i, ((r, t), l)) in ratio.iter_mut().zip(tau).zip(limits).enumerate() {
        *r = t.abs() / l;
        if *r > best.0 {
            best = (*r, i);
        }
    }
    if tau.is_empty() { (0.0, 0) } else { best }
}

/// The largest mass m ≥ 0 at a point such that every mass in [0, m] keeps every joint
/// within its limit: |τ_i + m·u_i| ≤ T_i, with τ the torque without it and u the
/// torque per kilogram ([`torque_per_kg`]). Per joint (closed form): u_i > 0 →
/// (T_i − τ_i)/u_i, u_i < 0 → (T_i + τ_i)/(−u_i), u_i = 0 → unbounded; the minimum over
/// joints (the first joint in q order on a tie). A joint already over its limit
/// (|τ_i| > T_i) gives 0 and is the one named (the most loaded one when several are).
/// Returns `(mass, joint)`: `(+inf, None)` when no joint bounds it — Robotics
/// Toolbox's `paycap`, MoveIt's `getMaxPayload`.
pub fn payload_capacity(tau: &[f64], u: &[f64], limits: &[f64]) -> (f64, Option<usize>) {
    let mut over: Option<(f64, usize)> = None;
    for (i, (t, l)) in tau.iter().zip(limits).enumerate() {
        let r = t.abs() / l;
        if r > 1.0 && over.is_none_or(|(worst, _)| r > worst) {
            over = Some((r, i));
        }
    }
    if let Some((_, i)) = over {
        return (0.0, Some(i));
    }
    let mut best = (f64::INFINITY, None);
    for (i, ((t, u), l)) in tau.iter().zip(u).zip(limits).enumerate() {
        let bound = if *u > 0.0 {
            (l - t) / u
        } else if *u < 0.0 {
            (l + t) / -u
        } else {
            continue;
        };
        if bound < best.0 {
            best = (bound.max(0.0), Some(i));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::fk::forward_kinematics;
    use crate::algo::jacobian::{Reference, frame_jacobian};
    use crate::model::{RobotModel, urdf};

    /// A 3-joint arm (revolute z, revolute y, revolute y) whose last link carries
    /// `mass` at `com` (in the last link's frame), as a URDF string.
    fn arm(mass: f64, com: [f64; 3]) -> String {
        format!(
            r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="2.0"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="{} {} {}"/><mass value="{mass}"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="80" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="60" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="20" velocity="1"/></joint>
</robot>"#,
            com[0], com[1], com[2]
        )
    }

    fn model(mass: f64, com: [f64; 3]) -> RobotModel {
        urdf::parse_urdf(&arm(mass, com)).expect("urdf")
    }

    fn gravity(m: &RobotModel, q: &[f64], g: &Vector3<f64>) -> Vec<f64> {
        let mut ws = Workspace::new(m);
        forward_kinematics(m, &mut ws, q).expect("fk");
        let mut tau = vec![0.0; m.dof()];
        gravity_torque(m, &mut ws, g, &mut tau);
        tau
    }

    fn per_kg(m: &RobotModel, q: &[f64], frame: &str, com: [f64; 3], g: &Vector3<f64>) -> Vec<f64> {
        let mut ws = Workspace::new(m);
        forward_kinematics(m, &mut ws, q).expect("fk");
        let mut j = Matrix6xX::zeros(m.dof());
        let f = m.frame_id(frame).expect("frame");
        frame_jacobian(
            m,
            &ws,
            f,
            Some(&Vector3::from(com)),
            Reference::Base,
            &mut j,
        );
        let mut u = vec![0.0; m.dof()];
        torque_per_kg(&j, g, &mut u);
        u
    }

    /// A payload of m kg at a point of the last link adds exactly the gravity torque
    /// of that mass as a link: τ_g(robot whose last link weighs m at that COM) −
    /// τ_g(robot whose last link weighs nothing) = m·u.
    #[test]
    fn payload_torque_is_the_gravity_torque_of_that_mass_as_a_link() {
        let com = [0.12, -0.03, 0.05];
        let bare = model(0.0, com);
        let loaded = model(3.7, com);
        for (q, g) in [
            ([0.3, -0.7, 1.1], Vector3::new(0.0, 0.0, -9.81)),
            ([-1.2, 0.4, -2.0], Vector3::new(1.0, -2.0, -9.0)),
        ] {
            let u = per_kg(&bare, &q, "l3", com, &g);
            let with = gravity(&loaded, &q, &g);
            let without = gravity(&bare, &q, &g);
            for i in 0..3 {
                let tp = 3.7 * u[i];
                assert!(
                    (with[i] - without[i] - tp).abs() < 1e-12,
                    "joint {i}: {} vs {tp}",
                    with[i] - without[i]
                );
            }
        }
    }

    #[test]
    fn load_ratios_pick_the_most_loaded_joint() {
        let mut r = [0.0; 3];
        let (max, at) = load_ratios(&[10.0, -45.0, 5.0], &[80.0, 60.0, 20.0], &mut r);
        assert_eq!(r, [0.125, 0.75, 0.25]);
        assert_eq!((max, at), (0.75, 1));
        // Ties: the first joint.
        let (max, at) = load_ratios(&[-30.0, 30.0], &[60.0, 60.0], &mut r[..2]);
        assert_eq!((max, at), (0.5, 0));
    }

    /// The closed form equals a finite search (masses in steps of 1 g until a limit
    /// is crossed), on the test arm at several configurations.
    #[test]
    fn capacity_matches_a_search_and_the_closed_form() {
        let m = model(0.8, [0.05, 0.0, 0.0]);
        let limits = [80.0, 60.0, 20.0];
        let g = Vector3::new(0.0, 0.0, -9.81);
        for q in [
            [0.3, -0.7, 1.1],
            [0.0, 0.0, 0.0],
            [2.0, 1.3, -0.4],
            [0.0, 1.0, 0.0],
        ] {
            let tau = gravity(&m, &q, &g);
            let u = per_kg(&m, &q, "l3", [0.1, 0.0, 0.0], &g);
            let (cap, joint) = payload_capacity(&tau, &u, &limits);
            let within = |mass: f64| (0..3).all(|i| (tau[i] + mass * u[i]).abs() <= limits[i]);
            assert!(within(0.0));
            let step = 1e-3;
            let mut mass = 0.0;
            while within(mass + step) && mass < 1e4 {
                mass += step;
            }
            assert!(cap.is_finite(), "{q:?}");
            assert!(
                cap >= mass && cap < mass + step,
                "{q:?}: {cap} vs search {mass}"
            );
            let j = joint.expect("bounded");
            let t = tau[j] + cap * u[j];
            assert!(
                (t.abs() - limits[j]).abs() < 1e-9,
                "{q:?}: joint {j} at {t}"
            );
        }
    }

    #[test]
    fn capacity_edge_cases() {
        // u = 0 everywhere: unbounded.
        assert_eq!(
            payload_capacity(&[1.0, 2.0], &[0.0, 0.0], &[5.0, 5.0]),
            (f64::INFINITY, None)
        );
        // Already over a limit: 0, naming the most loaded joint.
        assert_eq!(
            payload_capacity(&[6.0, -12.0, 1.0], &[1.0, 1.0, 1.0], &[5.0, 10.0, 1.0]),
            (0.0, Some(0))
        );
        assert_eq!(
            payload_capacity(&[6.0, -12.0], &[1.0, 1.0], &[5.0, 5.0]),
            (0.0, Some(1))
        );
        // Both signs of u: (T − τ)/u and (T + τ)/(−u).
        assert_eq!(
            payload_capacity(&[1.0, 0.0], &[2.0, 0.0], &[5.0, 5.0]),
            (2.0, Some(0))
        );
        assert_eq!(
            payload_capacity(&[1.0, 0.0], &[-2.0, 0.0], &[5.0, 5.0]),
            (3.0, Some(0))
        );
        assert_eq!(
            payload_capacity(&[1.0, 0.0], &[-2.0, 4.0], &[5.0, 4.0]),
            (1.0, Some(1))
        );
    }
}
