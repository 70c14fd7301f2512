//! The JSON answers of the kinematics operations, written by hand ([`AnswerWriter`]).

use super::*;

// ---------- responses ----------

/// A per-configuration scalar list: `[v…]` when batched, `v` when not.
pub(super) struct PerConfig<'a, T: Serialize>(&'a [T], bool);

impl<T: Serialize> Serialize for PerConfig<'_, T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // serde_json writes non-finite f64 as `null` (condition_number at σ_min = 0).
        if self.1 {
            self.0.serialize(s)
        } else {
            match self.0.first() {
                Some(v) => v.serialize(s),
                None => s.serialize_none(),
            }
        }
    }
}

/// Why an answer could not be written: a serde_json error (which writing to a `Vec`
/// does not give) or a non-finite number in a number array (which the service does not
/// produce).
pub(super) enum WriteError {
    Json(serde_json::Error),
    NonFinite(json::NonFiniteOutput),
}

impl From<serde_json::Error> for WriteError {
    fn from(e: serde_json::Error) -> Self {
        WriteError::Json(e)
    }
}

impl From<json::NonFiniteOutput> for WriteError {
    fn from(e: json::NonFiniteOutput) -> Self {
        WriteError::NonFinite(e)
    }
}

impl From<WriteError> for ApiError {
    fn from(e: WriteError) -> Self {
        match e {
            WriteError::Json(e) => ApiError {
                code: ErrorCode::Internal,
                message: format!("cannot encode the response: {e}"),
            },
            WriteError::NonFinite(e) => Error::Numerical {
                message: e.to_string(),
            }
            .into(),
        }
    }
}

/// Writes the parts of a compute answer into one JSON document.
pub(super) struct AnswerWriter<'a> {
    w: JsonWriter,
    r: &'a ComputeResponse,
}

impl AnswerWriter<'_> {
    /// `key` = the number array `data` of per-configuration shape `dims`.
    fn nested(&mut self, key: &str, data: &[f64], dims: &[usize]) -> Result<(), WriteError> {
        self.w.key(key);
        let shape = batch_shape(self.r.batched, self.r.batch, dims);
        Ok(self.w.nested(key, data, &shape)?)
    }

    /// `key` = `value` (serde_json).
    fn field<T: Serialize + ?Sized>(&mut self, key: &str, value: &T) -> Result<(), WriteError> {
        self.w.key(key);
        Ok(self.w.value(value)?)
    }

    /// `key` = a per-configuration scalar list.
    fn per_config<T: Serialize>(&mut self, key: &str, v: &[T]) -> Result<(), WriteError> {
        self.field(key, &PerConfig(v, self.r.batched))
    }

    /// The answer's own fields, at its top level (`robot` given): the robot, and the
    /// joint values outside their limits when there are any.
    fn robot(&mut self, robot: Option<&str>) -> Result<(), WriteError> {
        match robot {
            Some(r) => {
                self.field("robot", r)?;
                self.field("robot_id", &self.r.robot_id)?;
                self.out_of_limits()
            }
            None => Ok(()),
        }
    }

    /// `out_of_limits` (objects: configuration, joint, value, lower, upper) and
    /// `out_of_limits_total`, when q has values outside their limits (`limits: warn`).
    fn out_of_limits(&mut self) -> Result<(), WriteError> {
        #[derive(Serialize)]
        struct Violation<'a> {
            configuration: usize,
            joint: &'a str,
            value: f64,
            lower: f64,
            upper: f64,
        }
        if self.r.out_of_limits_total == 0 {
            return Ok(());
        }
        let list: Vec<Violation<'_>> = self
            .r
            .out_of_limits
            .iter()
            .map(|v| Violation {
                configuration: v.configuration,
                joint: &v.joint,
                value: v.value,
                lower: v.lower,
                upper: v.upper,
            })
            .collect();
        self.field("out_of_limits", &list)?;
        self.field("out_of_limits_total", &self.r.out_of_limits_total)
    }

    fn fk(&mut self, fk: &FkOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frames", &fk.frames)?;
        if let Some(b) = &fk.relative_to {
            self.field("relative_to", b)?;
        }
        match fk.format {
            PoseFormat::Matrix => self.nested("poses", &fk.poses, &[fk.frames.len(), 4, 4])?,
            PoseFormat::XyzQuat => {
                self.field("pose_format", fk.format.as_str())?;
                self.nested("poses", &fk.poses, &[fk.frames.len(), 7])?;
            }
        }
        self.w.end_object();
        Ok(())
    }

    fn jacobian(&mut self, j: &JacobianOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frame", &j.frame)?;
        self.field("reference", j.reference.as_str())?;
        self.field("rows", &j.rows)?;
        self.field("columns", &j.columns)?;
        self.nested("jacobians", &j.jacobians, &[j.rows.len(), self.r.dof])?;
        self.w.end_object();
        Ok(())
    }

    fn velocity(&mut self, v: &VelocityOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frames", &v.frames)?;
        self.field("rows", &v.rows)?;
        self.field("joint_names", &v.joint_names)?;
        if let Some(g) = &v.group {
            self.field("group", g)?;
        }
        self.nested("qdot", &v.qdot, &[self.r.dof])?;
        self.per_config("rank", &v.rank)?;
        self.per_config("sigma_min", &v.sigma_min)?;
        self.field("damping", &v.damping)?;
        self.per_config("residual", &v.residual)?;
        if let Some(d) = &v.applied_damping {
            self.per_config("applied_damping", d)?;
        }
        if let Some(s) = &v.scale {
            self.per_config("scale", s)?;
        }
        if let Some(j) = &v.limiting_joint {
            self.per_config("limiting_joint", j)?;
        }
        self.w.end_object();
        Ok(())
    }

    fn singularity(&mut self, s: &SingularityOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frame", &s.frame)?;
        self.field("rows", &s.rows)?;
        self.field("threshold", &s.threshold)?;
        self.nested("singular_values", &s.singular_values, &[s.k])?;
        self.per_config("manipulability", &s.manipulability)?;
        // `null` where σ_min = 0 (serde_json writes non-finite f64 as `null`).
        self.per_config("condition_number", &s.condition_number)?;
        if let Some(d) = &s.determinant {
            self.per_config("determinant", d)?;
        }
        self.per_config("singular", &s.singular)?;
        self.nested("lost_direction", &s.lost_direction, &[s.rows.len()])?;
        self.nested("null_motion", &s.null_motion, &[self.r.dof])?;
        if let Some(a) = &s.ellipsoid_axes {
            self.nested("ellipsoid_axes", a, &[s.k, s.rows.len()])?;
        }
        if let Some(g) = &s.manipulability_gradient {
            self.nested("manipulability_gradient", g, &[self.r.dof])?;
        }
        self.w.end_object();
        Ok(())
    }

    fn torque(&mut self, t: &TorqueOut, robot: Option<&str>) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("reference", t.reference.as_str())?;
        self.nested("torque", &t.torque, &[self.r.dof])?;
        if let Some(f) = &t.frame {
            self.field("frame", f)?;
        }
        if let Some(g) = &t.gravity_torque {
            self.nested("gravity_torque", g, &[self.r.dof])?;
        }
        if let Some(g) = &t.gravity {
            self.field("gravity", g)?;
        }
        if let Some(p) = &t.payload_torque {
            self.nested("payload_torque", p, &[self.r.dof])?;
        }
        if let Some(l) = &t.limits {
            self.nested("load_ratio", &l.load_ratio, &[self.r.dof])?;
            self.per_config("max_load_ratio", &l.max_load_ratio)?;
            self.per_config("limiting_joint", &l.limiting_joint)?;
            self.per_config("within_limits", &l.within_limits)?;
        }
        if let Some(c) = &t.capacity {
            // `null` where no joint bounds it (+inf; serde_json writes it as `null`).
            self.per_config("payload_capacity", &c.payload_capacity)?;
            self.per_config("capacity_joint", &c.capacity_joint)?;
        }
        self.w.end_object();
        Ok(())
    }

    fn frame_velocity(
        &mut self,
        f: &FrameVelocityOut,
        robot: Option<&str>,
    ) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frames", &f.frames)?;
        self.field("reference", f.reference.as_str())?;
        self.nested("twists", &f.twists, &[f.frames.len(), 6])?;
        self.w.end_object();
        Ok(())
    }

    fn jacobian_derivative(
        &mut self,
        d: &JacobianDerivativeOut,
        robot: Option<&str>,
    ) -> Result<(), WriteError> {
        self.w.begin_object();
        self.robot(robot)?;
        self.field("frame", &d.frame)?;
        self.field("reference", d.reference.as_str())?;
        self.field("rows", &d.rows)?;
        self.field("columns", &d.columns)?;
        let m = d.rows.len();
        self.nested(
            "jacobian_derivatives",
            &d.jacobian_derivatives,
            &[m, self.r.dof],
        )?;
        self.nested("drift", &d.drift, &[m])?;
        self.w.end_object();
        Ok(())
    }
}

/// The JSON answer of a compute request: the part `key` (with `robot` in it), or all
/// parts when None.
pub(super) fn write_answer(r: &ComputeResponse, key: Option<Op>) -> Result<Vec<u8>, ApiError> {
    let missing = || Error::Numerical {
        message: "the requested part is missing".into(),
    };
    // The bulk numbers at their longest, their brackets, and the names: one allocation,
    // no copy while writing.
    let numbers = r.fk.as_ref().map_or(0, |f| f.poses.len())
        + r.jacobian.as_ref().map_or(0, |j| j.jacobians.len())
        + r.inverse_velocity
            .as_ref()
            .map_or(0, |v| v.qdot.len() + 3 * v.rank.len())
        + r.singularity.as_ref().map_or(0, |s| {
            s.singular_values.len() + s.lost_direction.len() + s.null_motion.len() + 5 * r.batch
        })
        + r.static_torque.as_ref().map_or(0, |t| {
            t.torque.len()
                + t.gravity_torque.as_ref().map_or(0, Vec::len)
                + t.payload_torque.as_ref().map_or(0, Vec::len)
                + t.limits
                    .as_ref()
                    .map_or(0, |l| l.load_ratio.len() + 3 * r.batch)
                + t.capacity.as_ref().map_or(0, |_| 2 * r.batch)
        })
        + r.frame_velocity.as_ref().map_or(0, |f| f.twists.len())
        + r.jacobian_derivative
            .as_ref()
            .map_or(0, |d| d.jacobian_derivatives.len() + d.drift.len());
    let mut a = AnswerWriter {
        w: JsonWriter::with_capacity(numbers * (json::NUMBER_ROOM + 2) + 4096),
        r,
    };
    let robot = Some(r.robot.as_str());
    match key {
        None => {
            a.w.begin_object();
            a.field("robot", &r.robot)?;
            a.field("robot_id", &r.robot_id)?;
            a.out_of_limits()?;
            if let Some(fk) = &r.fk {
                a.w.key(Op::Fk.name());
                a.fk(fk, None)?;
            }
            if let Some(j) = &r.jacobian {
                a.w.key(Op::Jacobian.name());
                a.jacobian(j, None)?;
            }
            if let Some(v) = &r.inverse_velocity {
                a.w.key(Op::InverseVelocity.name());
                a.velocity(v, None)?;
            }
            if let Some(s) = &r.singularity {
                a.w.key(Op::Singularity.name());
                a.singularity(s, None)?;
            }
            if let Some(t) = &r.static_torque {
                a.w.key(Op::StaticTorque.name());
                a.torque(t, None)?;
            }
            if let Some(f) = &r.frame_velocity {
                a.w.key(Op::FrameVelocity.name());
                a.frame_velocity(f, None)?;
            }
            if let Some(d) = &r.jacobian_derivative {
                a.w.key(Op::JacobianDerivative.name());
                a.jacobian_derivative(d, None)?;
            }
            a.w.end_object();
        }
        Some(Op::Fk) => a.fk(r.fk.as_ref().ok_or_else(missing)?, robot)?,
        Some(Op::Jacobian) => a.jacobian(r.jacobian.as_ref().ok_or_else(missing)?, robot)?,
        Some(Op::InverseVelocity) => {
            a.velocity(r.inverse_velocity.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(Op::Singularity) => {
            a.singularity(r.singularity.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(Op::StaticTorque) => a.torque(r.static_torque.as_ref().ok_or_else(missing)?, robot)?,
        Some(Op::FrameVelocity) => {
            a.frame_velocity(r.frame_velocity.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(Op::JacobianDerivative) => {
            a.jacobian_derivative(r.jacobian_derivative.as_ref().ok_or_else(missing)?, robot)?
        }
        Some(other) => {
            return Err(Error::Numerical {
                message: format!("`{}` is not a part of a compute answer", other.name()),
            }
            .into());
        }
    }
    Ok(a.w.into_bytes())
}
