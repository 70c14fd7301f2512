//! Small rigid-body helpers: the skew operator, rigid transforms ([`Pose`]), the same
//! transforms on lanes ([`PoseL`]) and the lane arithmetic itself (`lanes`, crate-internal).
//!
//! Conventions (see `docs/conventions.md`): a [`Pose`] named `a_from_b` maps coordinates
//! in frame `b` to coordinates in frame `a`; its rotation's columns are `b`'s axes
//! expressed in `a`, its translation is `b`'s origin expressed in `a`.

use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, Vector3};

pub(crate) mod lanes;

use lanes::F4;

/// The skew operator S(v): `skew(a) * b == a.cross(&b)`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A rigid transform `a_from_b`: `x_a = rot * x_b + pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// 3×3 rotation, columns = frame b's axes expressed in frame a.
    pub rot: Matrix3<f64>,
    /// Origin of frame b expressed in frame a (metres).
    pub pos: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub(crate) const IDENTITY: Pose = Pose {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Builds a pose from a rotation and a translation.
    pub fn new(rot: Matrix3<f64>, pos: Vector3<f64>) -> Self {
        Self { rot, pos }
    }

    /// A pure translation.
    pub(crate) fn translation(x: f64, y: f64, z: f64) -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::new(x, y, z),
        }
    }

    /// URDF `<origin xyz rpy>`: R = Rz(yaw) · Ry(pitch) · Rx(roll) (fixed axes x, y, z).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self {
            rot: *r.matrix(),
            pos: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// Rotation about x by `a` radians.
    pub(crate) fn rot_x(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Self {
            rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            pos: Vector3::zeros(),
        }
    }

    /// Rotation about z by `a` radians.
    pub(crate) fn rot_z(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Self {
            rot: Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            pos: Vector3::zeros(),
        }
    }

    /// Composition `self * other` (`a_from_b * b_from_c = a_from_c`).
    #[inline]
    pub fn mul(&self, other: &Pose) -> Pose {
        Pose {
            rot: self.rot * other.rot,
            pos: self.rot * other.pos + self.pos,
        }
    }

    /// Maps a point given in frame b to frame a.
    #[inline]
    pub(crate) fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.pos
    }

    /// The inverse transform `b_from_a`.
    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    /// The 4×4 homogeneous matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.pos);
        m
    }

    /// Writes the 4×4 homogeneous matrix rows first into `out` (16 values).
    #[inline]
    pub fn write_row_major(&self, out: &mut [f64]) {
        for r in 0..3 {
            out[4 * r] = self.rot[(r, 0)];
            out[4 * r + 1] = self.rot[(r, 1)];
            out[4 * r + 2] = self.rot[(r, 2)];
            out[4 * r + 3] = self.pos[r];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }

    /// Builds a pose from a 4×4 homogeneous matrix given rows first; `None` unless the
    /// upper-left block is a rotation (orthonormal, det +1, within [`ROTATION_TOLERANCE`])
    /// and the last row is `[0, 0, 0, 1]`.
    pub(crate) fn from_rows(rows: &[[f64; 4]; 4]) -> Option<Pose> {
        let rot = Matrix3::new(
            rows[0][0], rows[0][1], rows[0][2], rows[1][0], rows[1][1], rows[1][2], rows[2][0],
            rows[2][1], rows[2][2],
        );
        let pos = Vector3::new(rows[0][3], rows[1][3], rows[2][3]);
        let last_ok = rows[3] == [0.0, 0.0, 0.0, 1.0];
        let ortho = (rot.transpose() * rot - Matrix3::identity()).amax() < ROTATION_TOLERANCE;
        let det_ok = (rot.determinant() - 1.0).abs() < ROTATION_TOLERANCE;
        (last_ok && ortho && det_ok).then_some(Pose { rot, pos })
    }

    /// Unit quaternion `[w, x, y, z]` of the rotation, with `w ≥ 0`: Shepperd's closed
    /// form (the largest of 4w², 4x², 4y², 4z² from the trace and diagonal, the others
    /// from the off-diagonal sums), for an orthonormal `rot` (no iteration; nalgebra's
    /// `from_matrix` projects iteratively and costs ~10× more).
    pub fn quaternion_wxyz(&self) -> [f64; 4] {
        let r = &self.rot;
        let (m00, m11, m22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
        let trace = m00 + m11 + m22;
        let q = if trace >= m00.max(m11).max(m22) {
            let s = 2.0 * (1.0 + trace).sqrt(); // 4w
            [
                0.25 * s,
                (r[(2, 1)] - r[(1, 2)]) / s,
                (r[(0, 2)] - r[(2, 0)]) / s,
                (r[(1, 0)] - r[(0, 1)]) / s,
            ]
        } else if m00 >= m11 && m00 >= m22 {
            let s = 2.0 * (1.0 + m00 - m11 - m22).sqrt(); // 4x
            [
                (r[(2, 1)] - r[(1, 2)]) / s,
                0.25 * s,
                (r[(0, 1)] + r[(1, 0)]) / s,
                (r[(0, 2)] + r[(2, 0)]) / s,
            ]
        } else if m11 >= m22 {
            let s = 2.0 * (1.0 + m11 - m00 - m22).sqrt(); // 4y
            [
                (r[(0, 2)] - r[(2, 0)]) / s,
                (r[(0, 1)] + r[(1, 0)]) / s,
                0.25 * s,
                (r[(1, 2)] + r[(2, 1)]) / s,
            ]
        } else {
            let s = 2.0 * (1.0 + m22 - m00 - m11).sqrt(); // 4z
            [
                (r[(1, 0)] - r[(0, 1)]) / s,
                (r[(0, 2)] + r[(2, 0)]) / s,
                (r[(1, 2)] + r[(2, 1)]) / s,
                0.25 * s,
            ]
        };
        if q[0] < 0.0 { q.map(|v| -v) } else { q }
    }
}

/// How far from 1 the norm of a given quaternion may be (it is then normalised): IK
/// targets and DH base / tool transforms as `[x, y, z, w, qx, qy, qz]`.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

impl Pose {
    /// The pose `[x, y, z, w, qx, qy, qz]`, its quaternion normalised; `Err(norm)` when
    /// the quaternion's norm is farther than [`QUATERNION_NORM_TOLERANCE`] from 1.
    pub fn from_xyz_quat(v: &[f64; 7]) -> std::result::Result<Pose, f64> {
        let norm = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]).sqrt();
        if norm.is_nan() || (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(norm);
        }
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            v[3], v[4], v[5], v[6],
        ));
        Ok(Pose::new(
            *q.to_rotation_matrix().matrix(),
            Vector3::new(v[0], v[1], v[2]),
        ))
    }
}

/// Tolerance of a given rotation matrix's orthonormality (‖RᵀR − I‖_max) and of
/// det R = 1 (`Pose::from_rows`: DH base/tool transforms, IK targets).
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// A rotation whose third column is the unit vector `axis` (so that the rotation maps
/// z onto `axis`). Exactly the identity when `axis` is +z.
pub(crate) fn rotation_aligning_z_to(axis: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    if (axis - z).amax() == 0.0 {
        return Matrix3::identity();
    }
    match Rotation3::rotation_between(&z, axis) {
        Some(r) => *r.matrix(),
        // axis = -z: rotate by π about x.
        None => {
            *Rotation3::from_axis_angle(&Unit::new_unchecked(Vector3::x()), std::f64::consts::PI)
                .matrix()
        }
    }
}

/// A rigid transform on lanes: rotation columns first (`r[3c + i]` = row i of
/// column c), then the translation. `PoseL<f64>` holds the numbers of a [`Pose`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseL<T> {
    /// 3×3 rotation, column-major.
    pub r: [T; 9],
    /// Translation.
    pub p: [T; 3],
}

impl PoseL<f64> {
    /// From a [`Pose`].
    #[inline(always)]
    pub(crate) fn from_pose(p: &Pose) -> Self {
        let mut r = [0.0; 9];
        r.copy_from_slice(p.rot.as_slice());
        PoseL {
            r,
            p: [p.pos.x, p.pos.y, p.pos.z],
        }
    }

    /// To a [`Pose`].
    #[inline(always)]
    pub fn to_pose(&self) -> Pose {
        Pose {
            rot: Matrix3::from_column_slice(&self.r),
            pos: Vector3::new(self.p[0], self.p[1], self.p[2]),
        }
    }
}

impl PoseL<F4> {
    /// Lane `i` as a [`PoseL<f64>`].
    #[inline(always)]
    pub fn lane(&self, i: usize) -> PoseL<f64> {
        PoseL {
            r: std::array::from_fn(|k| self.r[k].0[i]),
            p: std::array::from_fn(|k| self.p[k].0[i]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rand_vec(rng: &mut ChaCha8Rng) -> Vector3<f64> {
        Vector3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        )
    }

    fn rand_rot(rng: &mut ChaCha8Rng) -> Matrix3<f64> {
        let axis = Unit::new_normalize(rand_vec(rng) + Vector3::new(1e-3, 0.0, 0.0));
        *Rotation3::from_axis_angle(&axis, rng.random_range(-3.0..3.0)).matrix()
    }

    #[test]
    fn skew_matches_notes() {
        // S(x̂), S(ŷ), S(ẑ) as written in the lecture notes.
        assert_eq!(
            skew(&Vector3::x()),
            Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
        );
        assert_eq!(
            skew(&Vector3::y()),
            Matrix3::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0)
        );
        assert_eq!(
            skew(&Vector3::z()),
            Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn skew_identities() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let (a, b) = (rand_vec(&mut rng), rand_vec(&mut rng));
            let (al, be) = (rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let r = rand_rot(&mut rng);
            let s = skew(&a);
            assert!((s + s.transpose()).amax() == 0.0, "S + Sᵀ = 0");
            assert!((s * b - a.cross(&b)).amax() < 1e-14, "S(a)b = a×b");
            assert!(
                (skew(&b).transpose() * a - a.cross(&b)).amax() < 1e-14,
                "S(b)ᵀa = a×b"
            );
            assert!(
                (skew(&(a * al + b * be)) - (skew(&a) * al + skew(&b) * be)).amax() < 1e-13,
                "linearity"
            );
            assert!(
                ((r * a).cross(&(r * b)) - r * a.cross(&b)).amax() < 1e-13,
                "R(a×b) = Ra×Rb"
            );
            assert!(
                (r * skew(&a) * r.transpose() - skew(&(r * a))).amax() < 1e-13,
                "R S(a) Rᵀ = S(Ra)"
            );
        }
    }

    #[test]
    fn rotation_derivative_is_skew_of_axis() {
        // dR/dθ = S(ê) R for a rotation about a fixed axis ê (the notes' "rotation about fixed axis").
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..50 {
            let e = Unit::new_normalize(rand_vec(&mut rng) + Vector3::new(0.0, 1e-3, 0.0));
            let th: f64 = rng.random_range(-3.0..3.0);
            let h = 1e-6;
            let r = |t: f64| *Rotation3::from_axis_angle(&e, t).matrix();
            let fd = (r(th + h) - r(th - h)) / (2.0 * h);
            assert!((fd - skew(&e) * r(th)).amax() < 1e-9);
        }
    }

    #[test]
    fn pose_inverse_and_rows_roundtrip() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let p = Pose::new(rand_rot(&mut rng), rand_vec(&mut rng));
        let id = p.mul(&p.inverse());
        assert!((id.rot - Matrix3::identity()).amax() < 1e-14 && id.pos.amax() < 1e-14);
        let mut flat = [0.0; 16];
        p.write_row_major(&mut flat);
        let rows = [
            [flat[0], flat[1], flat[2], flat[3]],
            [flat[4], flat[5], flat[6], flat[7]],
            [flat[8], flat[9], flat[10], flat[11]],
            [flat[12], flat[13], flat[14], flat[15]],
        ];
        assert_eq!(Pose::from_rows(&rows), Some(p));
        assert_eq!(p.to_matrix()[(0, 3)], p.pos.x);
        let q = p.quaternion_wxyz();
        assert!(q[0] >= 0.0 && (q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
    }

    /// Shepperd's quaternion is nalgebra's (up to sign) on random rotations and on the
    /// half turns, where each branch is taken.
    #[test]
    fn quaternions_of_rotations() {
        use nalgebra::UnitQuaternion;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut rots: Vec<Matrix3<f64>> = (0..200).map(|_| rand_rot(&mut rng)).collect();
        for axis in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, 1.0, 0.0),
        ] {
            let ax = nalgebra::Unit::new_normalize(axis);
            for angle in [std::f64::consts::PI, 3.0, -2.9, 1e-9, 0.0] {
                rots.push(*nalgebra::Rotation3::from_axis_angle(&ax, angle).matrix());
            }
        }
        for r in rots {
            let q = Pose::new(r, Vector3::zeros()).quaternion_wxyz();
            let n = UnitQuaternion::from_matrix(&r);
            let s = if n.w < 0.0 { -1.0 } else { 1.0 };
            let want = [s * n.w, s * n.i, s * n.j, s * n.k];
            let d = q
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            // at w = 0 either sign is right
            let flip = q
                .iter()
                .zip(&want)
                .map(|(a, b)| (a + b).abs())
                .fold(0.0, f64::max);
            assert!(
                q[0] >= 0.0 && (d < 1e-14 || (q[0].abs() < 1e-14 && flip < 1e-14)),
                "{q:?} vs {want:?}"
            );
            let back =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
            assert!((back.to_rotation_matrix().matrix() - r).amax() < 1e-14);
        }
    }

    #[test]
    fn aligning_rotation_maps_z_to_axis() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut axes = vec![Vector3::z(), -Vector3::z(), Vector3::x(), -Vector3::y()];
        for _ in 0..20 {
            axes.push(rand_vec(&mut rng).normalize());
        }
        for a in axes {
            let r = rotation_aligning_z_to(&a);
            assert!((r * Vector3::z() - a).amax() < 1e-14);
            assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
        }
    }
}
