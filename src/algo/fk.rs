//! Forward kinematics: `base_from_joint` for every moving joint, then any frame.

use crate::error::Result;
use crate::math::lanes::{self, F4, LANES, Real};
use crate::math::{Pose, PoseL};
use crate::model::{Joint, JointType, PlacementShape, RobotModel};
use crate::workspace::Workspace;

/// Computes the pose of every moving joint at configuration `q` into
/// `ws.base_from_joint`.
///
/// * `q` — the joint configuration (dim `model.nq()`, q order of the model; a ball's
///   quaternion is normalised on the fly, so it need not be exactly unit).
///
/// # Errors
/// [`crate::Error::JointCount`] when `q.len() != model.nq()`,
/// [`crate::Error::NonFinite`] when q has NaN/Inf.
pub fn forward_kinematics(model: &RobotModel, ws: &mut Workspace, q: &[f64]) -> Result<()> {
    model.check_q(q)?;
    ws.fit(model);
    forward_kinematics_unchecked(model, ws, q);
    Ok(())
}

/// [`forward_kinematics`] without the checks: `q.len() == model.nq()` and `ws` fits.
///
/// The joint angles' sines and cosines are computed four at a time
/// (`lanes::sin_cos4`), then the poses are composed by `compose_joint`: the
/// arithmetic of every lane of `forward_kinematics_lanes`, so both give the same bits.
#[inline]
#[allow(unsafe_code)] // the one kind of unsafe here: calling an AVX2 function after checking for AVX2
pub fn forward_kinematics_unchecked(model: &RobotModel, ws: &mut Workspace, q: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if lanes::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { fk_scalar_avx2(model, ws, q) };
        return;
    }
    fk_scalar(model, ws, q);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fk_scalar_avx2(model: &RobotModel, ws: &mut Workspace, q: &[f64]) {
    fk_scalar(model, ws, q);
}

#[inline(always)]
fn fk_scalar(model: &RobotModel, ws: &mut Workspace, q: &[f64]) {
    let joints = &model.joints;
    let trig = &mut ws.joint_trig;
    for (t, j) in trig.iter_mut().zip(joints) {
        t[0] = joint_value(j, q[j.q_index]);
    }
    // Sines and cosines of the rotating joints only, four joints at a time.
    for group in model.rotating.chunks(LANES) {
        let mut v = F4::default();
        for (i, &k) in group.iter().enumerate() {
            v.0[i] = trig[k][0];
        }
        let (s, c) = lanes::sin_cos4(v);
        for (i, &k) in group.iter().enumerate() {
            trig[k][1] = s.0[i];
            trig[k][2] = c.0[i];
        }
    }
    let poses = &mut ws.base_from_joint;
    // The previous joint's pose, kept in registers: it is usually the parent, and
    // reading it back from memory right after writing it stalls the chain.
    let mut prev = PoseL::default();
    for (k, j) in joints.iter().enumerate() {
        let [value, s, c] = trig[k];
        let mut pose = PoseL::default();
        let parent = match j.parent {
            Some(p) if p + 1 == k => Some(&prev),
            // Parents come before their children (depth-first order).
            p => p.map(|p| &poses[p]),
        };
        if j.jtype == JointType::Ball {
            let w: [f64; 4] = std::array::from_fn(|i| q[j.q_index + i]);
            compose_ball(j, parent, w, quaternion_scale(&w), &mut pose);
        } else {
            compose_joint(j, parent, value, s, c, &mut pose);
        }
        poses[k] = pose;
        prev = pose;
    }
}

/// The value of joint `j` when its q entry is `qv`: `multiplier·qv + offset`.
#[inline(always)]
fn joint_value<T: Real>(j: &Joint, qv: T) -> T {
    T::splat(j.multiplier) * qv + T::splat(j.offset)
}

/// `r · v` for a rotation on lanes and a vector on lanes.
#[inline(always)]
pub(crate) fn rot_vec<T: Real>(r: &[T; 9], v: [T; 3]) -> [T; 3] {
    [
        r[0] * v[0] + r[3] * v[1] + r[6] * v[2],
        r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
        r[2] * v[0] + r[5] * v[1] + r[8] * v[2],
    ]
}

#[inline(always)]
fn splat3<T: Real>(v: &nalgebra::Vector3<f64>) -> [T; 3] {
    [T::splat(v.x), T::splat(v.y), T::splat(v.z)]
}

#[inline(always)]
fn col<T: Real>(m: &nalgebra::Matrix3<f64>, c: usize) -> [T; 3] {
    [
        T::splat(m[(0, c)]),
        T::splat(m[(1, c)]),
        T::splat(m[(2, c)]),
    ]
}

/// Column `c` of a rotation on lanes.
#[inline(always)]
fn rcol<T: Real>(r: &[T; 9], c: usize) -> [T; 3] {
    [r[3 * c], r[3 * c + 1], r[3 * c + 2]]
}

/// `a·x + b·y` for vectors `a`, `b` and lanes `x`, `y`.
#[inline(always)]
fn mix<T: Real>(a: [T; 3], x: T, b: [T; 3], y: T) -> [T; 3] {
    [
        a[0] * x + b[0] * y,
        a[1] * x + b[1] * y,
        a[2] * x + b[2] * y,
    ]
}

/// `pp.p + pp.r · pos`, the terms of the zero components of `pos` left out.
#[inline(always)]
fn place_point<T: Real>(
    pp: &PoseL<T>,
    pos: &nalgebra::Vector3<f64>,
    shape: &PlacementShape,
) -> [T; 3] {
    let mut t = pp.p;
    for i in 0..3 {
        if shape.translation[i] {
            let (c, v) = (rcol(&pp.r, i), T::splat(pos[i]));
            t = [t[0] + c[0] * v, t[1] + c[1] * v, t[2] + c[2] * v];
        }
    }
    t
}

/// `parent · c` for a constant placement `c` of shape `shape` (`None` parent: the base).
#[inline(always)]
pub(crate) fn compose_fixed<T: Real>(
    parent: Option<&PoseL<T>>,
    c: &Pose,
    shape: &PlacementShape,
) -> PoseL<T> {
    let mut out = PoseL {
        r: [T::splat(0.0); 9],
        p: [T::splat(0.0); 3],
    };
    match (parent, shape.permutation) {
        (None, _) => {
            for k in 0..3 {
                set_col(&mut out.r, k, col(&c.rot, k));
            }
            out.p = splat3(&c.pos);
        }
        (Some(pp), Some((axis, sign))) => {
            // Column k of the rotation is sign[k]·e_axis[k]: a signed column of the parent's.
            for k in 0..3 {
                let (v, g) = (rcol(&pp.r, axis[k]), T::splat(sign[k]));
                set_col(&mut out.r, k, [v[0] * g, v[1] * g, v[2] * g]);
            }
            out.p = place_point(pp, &c.pos, shape);
        }
        (Some(pp), None) => {
            for k in 0..3 {
                set_col(&mut out.r, k, rot_vec(&pp.r, col(&c.rot, k)));
            }
            out.p = place_point(pp, &c.pos, shape);
        }
    }
    out
}

/// `base_from_joint` of joint `j` into `out`, from its parent's pose (`None`: the
/// base), its value and, for a rotational joint, the sine and cosine of that value.
///
/// The joint's [`PlacementShape`] decides the arithmetic: with a signed permutation
/// as placement rotation (the usual case), each new column is two products of the
/// parent's columns instead of nine.
#[inline(always)]
pub(crate) fn compose_joint<T: Real>(
    j: &Joint,
    parent: Option<&PoseL<T>>,
    value: T,
    s: T,
    c: T,
    out: &mut PoseL<T>,
) {
    let pl = &j.placement;
    let rotational = j.jtype.is_rotational();
    if let (Some(pp), Some((axis, sign)), true) = (parent, j.shape.permutation, rotational) {
        // placement.rot · Rot_z(value) has columns
        // (sign0·c·e_a0 + sign1·s·e_a1, sign1·c·e_a1 − sign0·s·e_a0, sign2·e_a2).
        let (g0, g1, g2) = (T::splat(sign[0]), T::splat(sign[1]), T::splat(sign[2]));
        let (a0, a1, a2) = (
            rcol(&pp.r, axis[0]),
            rcol(&pp.r, axis[1]),
            rcol(&pp.r, axis[2]),
        );
        set_col(&mut out.r, 0, mix(a0, g0 * c, a1, g1 * s));
        set_col(&mut out.r, 1, mix(a1, g1 * c, a0, -(g0 * s)));
        set_col(&mut out.r, 2, [a2[0] * g2, a2[1] * g2, a2[2] * g2]);
        out.p = place_point(pp, &pl.pos, &j.shape);
        return;
    }
    let (c0, c1, c2): ([T; 3], [T; 3], [T; 3]) =
        (col(&pl.rot, 0), col(&pl.rot, 1), col(&pl.rot, 2));
    let (m0, m1, local) = if rotational {
        // placement.rot · Rot_z(value), column by column.
        (
            [
                c0[0] * c + c1[0] * s,
                c0[1] * c + c1[1] * s,
                c0[2] * c + c1[2] * s,
            ],
            [
                c1[0] * c - c0[0] * s,
                c1[1] * c - c0[1] * s,
                c1[2] * c - c0[2] * s,
            ],
            splat3(&pl.pos),
        )
    } else {
        let p = splat3::<T>(&pl.pos);
        (
            c0,
            c1,
            [
                p[0] + c2[0] * value,
                p[1] + c2[1] * value,
                p[2] + c2[2] * value,
            ],
        )
    };
    match parent {
        None => {
            set_col(&mut out.r, 0, m0);
            set_col(&mut out.r, 1, m1);
            set_col(&mut out.r, 2, c2);
            out.p = local;
        }
        Some(pp) => {
            set_col(&mut out.r, 0, rot_vec(&pp.r, m0));
            set_col(&mut out.r, 1, rot_vec(&pp.r, m1));
            set_col(&mut out.r, 2, rot_vec(&pp.r, c2));
            let t = rot_vec(&pp.r, local);
            out.p = [t[0] + pp.p[0], t[1] + pp.p[1], t[2] + pp.p[2]];
        }
    }
}

/// `2 / ‖w‖²` of a quaternion `w` (0 for the zero quaternion, which then gives the
/// identity): the scale that makes [`compose_ball`]'s rotation that of `w / ‖w‖`.
#[inline(always)]
fn quaternion_scale(w: &[f64; 4]) -> f64 {
    let n2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3];
    if n2 > 0.0 { 2.0 / n2 } else { 0.0 }
}

/// `base_from_joint` of ball joint `j` into `out`: `parent · placement · R(w)`, R the
/// rotation of the quaternion `w = [qw, qx, qy, qz]` scaled by `s` = 2/‖w‖²
/// (`R = I + s·(w₀[v]× + [v]×²)`, v = (qx, qy, qz): exactly a rotation for any
/// non-zero w).
#[inline(always)]
pub(crate) fn compose_ball<T: Real>(
    j: &Joint,
    parent: Option<&PoseL<T>>,
    w: [T; 4],
    s: T,
    out: &mut PoseL<T>,
) {
    let [qw, x, y, z] = w;
    let one = T::splat(1.0);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (qw * x, qw * y, qw * z);
    let r = [
        [one - s * (yy + zz), s * (xy + wz), s * (xz - wy)],
        [s * (xy - wz), one - s * (xx + zz), s * (yz + wx)],
        [s * (xz + wy), s * (yz - wx), one - s * (xx + yy)],
    ];
    let pl = &j.placement;
    let pr: [T; 9] = std::array::from_fn(|k| T::splat(pl.rot[(k % 3, k / 3)]));
    let local = splat3::<T>(&pl.pos);
    let m: [[T; 3]; 3] = std::array::from_fn(|c| rot_vec(&pr, r[c]));
    match parent {
        None => {
            for (c, v) in m.into_iter().enumerate() {
                set_col(&mut out.r, c, v);
            }
            out.p = local;
        }
        Some(pp) => {
            for (c, v) in m.into_iter().enumerate() {
                set_col(&mut out.r, c, rot_vec(&pp.r, v));
            }
            let t = rot_vec(&pp.r, local);
            out.p = [t[0] + pp.p[0], t[1] + pp.p[1], t[2] + pp.p[2]];
        }
    }
}

#[inline(always)]
fn set_col<T: Copy>(r: &mut [T; 9], c: usize, v: [T; 3]) {
    r[3 * c] = v[0];
    r[3 * c + 1] = v[1];
    r[3 * c + 2] = v[2];
}

/// Forward kinematics of up to four configurations at once, lane i = configuration
/// i: `poses[k]` = `base_from_joint` of moving joint k in every lane.
///
/// * `qs` — `count`·nq values, configuration-major, `1 ≤ count ≤ 4`; lanes past
///   `count` repeat the last configuration.
/// * `poses` — one entry per joint computed: joints `0..poses.len()`, at most
///   `model.num_moving_joints()` (a prefix holds every ancestor of its joints).
///
/// Lane i is bit-identical to [`forward_kinematics_unchecked`] of configuration i.
#[inline(always)]
pub(crate) fn forward_kinematics_lanes(
    model: &RobotModel,
    qs: &[f64],
    count: usize,
    poses: &mut [PoseL<F4>],
) {
    let n = model.nq();
    let last = count.clamp(1, LANES) - 1;
    for (k, j) in model.joints.iter().enumerate().take(poses.len()) {
        if j.jtype == JointType::Ball {
            let at = |i: usize, c: usize| qs[i.min(last) * n + j.q_index + c];
            let w: [F4; 4] = std::array::from_fn(|c| F4(std::array::from_fn(|i| at(i, c))));
            let s = F4(std::array::from_fn(|i| {
                quaternion_scale(&std::array::from_fn(|c| at(i, c)))
            }));
            let (done, rest) = poses.split_at_mut(k);
            compose_ball(j, j.parent.map(|p| &done[p]), w, s, &mut rest[0]);
            continue;
        }
        let qv = F4(std::array::from_fn(|i| qs[i.min(last) * n + j.q_index]));
        let v = joint_value(j, qv);
        let (s, c) = if j.jtype.is_rotational() {
            lanes::sin_cos4(v)
        } else {
            (F4::default(), F4::default())
        };
        // Parents come before their children (depth-first order).
        let (done, rest) = poses.split_at_mut(k);
        compose_joint(j, j.parent.map(|p| &done[p]), v, s, c, &mut rest[0]);
    }
}

/// `base_from_frame` of frame `frame` in every lane, after [`forward_kinematics_lanes`].
#[inline(always)]
pub(crate) fn frame_pose_lanes(model: &RobotModel, poses: &[PoseL<F4>], frame: usize) -> PoseL<F4> {
    let f = &model.frames[frame];
    compose_fixed(f.parent.map(|j| &poses[j]), &f.placement, &f.shape)
}

/// `base_from_frame` of frame `frame` after [`forward_kinematics`].
#[inline]
pub fn frame_pose(model: &RobotModel, ws: &Workspace, frame: usize) -> Pose {
    frame_pose_l(model, ws, frame).to_pose()
}

/// [`frame_pose`] as a [`PoseL<f64>`] (the arithmetic of [`frame_pose_lanes`]).
#[inline]
pub(crate) fn frame_pose_l(model: &RobotModel, ws: &Workspace, frame: usize) -> PoseL<f64> {
    let f = &model.frames[frame];
    compose_fixed(
        f.parent.map(|j| &ws.base_from_joint[j]),
        &f.placement,
        &f.shape,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pose;
    use crate::model::load_model_file;

    /// FK as the plain product of the placements and the joint motions (nalgebra,
    /// no shapes, libm's sin/cos): the fast paths must agree with it.
    fn fk_by_products(model: &RobotModel, q: &[f64]) -> Vec<Pose> {
        let mut poses: Vec<Pose> = Vec::with_capacity(model.joints.len());
        for j in &model.joints {
            let v = j.multiplier * q[j.q_index] + j.offset;
            let motion = if j.jtype.is_rotational() {
                Pose::rot_z(v)
            } else {
                Pose::translation(0.0, 0.0, v)
            };
            assert!(j.jtype != JointType::Ball, "bundled robots have no ball");
            let local = j.placement.mul(&motion);
            poses.push(match j.parent {
                Some(p) => poses[p].mul(&local),
                None => local,
            });
        }
        poses
    }

    #[test]
    fn fk_equals_the_product_of_placements_and_motions_on_every_robot() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
        let mut checked = 0;
        for entry in std::fs::read_dir(dir).expect("robots/") {
            let path = entry.expect("entry").path();
            let name = path.to_string_lossy().to_string();
            if !(name.ends_with(".urdf") || name.ends_with(".dh.json")) {
                continue;
            }
            let model = load_model_file(&path).expect("bundled model loads");
            let mut ws = Workspace::new(&model);
            for k in 0..20 {
                let q: Vec<f64> = (0..model.nq())
                    .map(|i| ((k * 7 + i * 3) as f64 * 0.731).sin() * 2.5)
                    .collect();
                forward_kinematics(&model, &mut ws, &q).expect("fk");
                let want = fk_by_products(&model, &q);
                for (j, w) in want.iter().enumerate() {
                    let got = ws.base_from_joint[j].to_pose();
                    let err = (got.rot - w.rot).amax().max((got.pos - w.pos).amax());
                    assert!(err < 1e-14, "{name} joint {j}: off by {err:e}");
                }
                for f in 0..model.frames.len() {
                    let fr = &model.frames[f];
                    let w = fr
                        .parent
                        .map_or(fr.placement, |p| want[p].mul(&fr.placement));
                    let got = frame_pose(&model, &ws, f);
                    let err = (got.rot - w.rot).amax().max((got.pos - w.pos).amax());
                    assert!(err < 1e-14, "{name} frame {}: off by {err:e}", fr.name);
                }
            }
            checked += 1;
        }
        assert!(checked >= 10, "only {checked} bundled robots found");
    }
}
