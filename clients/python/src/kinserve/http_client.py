"""The HTTP/JSON transport (``requests``)."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Dict, List, Optional, Union
from urllib.parse import quote

import numpy as np
import numpy.typing as npt
import requests

from . import errors
from ._base import ClientBase, Spec, client_error
from .types import (
    ComputeResult,
    Deleted,
    FkResult,
    FrameVelocityResult,
    IkResult,
    IkSolution,
    InverseVelocityResult,
    JacobianDerivativeResult,
    JacobianResult,
    Joint,
    LimitViolation,
    NamedState,
    PlanningGroup,
    Robot,
    SingularityResult,
    StaticTorqueResult,
    UploadResult,
)

__all__ = ["HttpClient"]

_PATH = {
    "fk": "fk",
    "jacobian": "jacobian",
    "inverse_velocity": "inverse-velocity",
    "singularity": "singularity",
    "static_torque": "static-torque",
    "frame_velocity": "frame-velocity",
    "jacobian_derivative": "jacobian-derivative",
}


def _robot(d: Dict[str, Any]) -> Robot:
    return Robot(
        id=d["id"],
        name=d["name"],
        robot_name=d["robot_name"],
        dof=int(d["dof"]),
        joints=[
            Joint(
                j["name"],
                j["type"],
                _opt_float(j.get("lower")),
                _opt_float(j.get("upper")),
                _opt_float(j.get("velocity_limit")),
                _opt_float(j.get("effort_limit")),
            )
            for j in d["joints"]
        ],
        frames=list(d["frames"]),
        tips=list(d["tips"]),
        mass=float(d["mass"]),
        bundled=bool(d["bundled"]),
        format=d["format"],
        groups=[PlanningGroup(g["name"], list(g["joints"]), g.get("tip")) for g in d.get("groups", [])],
        states=[NamedState(st["name"], st["group"], [float(v) for v in st["q"]]) for st in d.get("states", [])],
        passive_joints=list(d.get("passive_joints", [])),
        warnings=list(d.get("warnings", [])),
        nq=int(d.get("nq", d["dof"])),
        nv=int(d.get("nv", d["dof"])),
        q_names=list(d.get("q_names", [])),
        v_names=list(d.get("v_names", [])),
    )


def _opt_float(v: Any) -> Optional[float]:
    """A JSON number or `null` (a JSON integer such as `87` as float: the same value gRPC's
    double gives)."""
    return None if v is None else float(v)


def _f64(v: Any) -> npt.NDArray[Any]:
    return np.asarray(v, dtype=np.float64)


def _per_config(v: Any, dtype: Any = np.float64, null: float = math.nan) -> Any:
    """A per-configuration scalar list (batched) or scalar (unbatched); JSON `null`
    (condition_number at sigma_min = 0) becomes `null`'s value."""
    if isinstance(v, list):
        return np.asarray([null if x is None else x for x in v], dtype=dtype)
    return np.asarray(null if v is None else v, dtype=dtype)[()]


def _json_spec(spec: Spec) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in spec.items():
        if v is None:
            continue
        out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


def _q_common(common: Dict[str, Any]) -> Dict[str, Any]:
    """The request-wide options as JSON members (a state q is sent as q itself)."""
    out = {k: v for k, v in common.items() if k != "q_state"}
    if common.get("q_state") is not None:
        out["fill_from"] = None
    return out


def _limit_report(d: Dict[str, Any]) -> Dict[str, Any]:
    """The answer's joint values outside their limits, as result fields."""
    return {
        "out_of_limits": [
            LimitViolation(
                configuration=int(v["configuration"]),
                joint=str(v["joint"]),
                value=float(v["value"]),
                lower=-math.inf if v["lower"] is None else float(v["lower"]),
                upper=math.inf if v["upper"] is None else float(v["upper"]),
            )
            for v in d.get("out_of_limits", [])
        ],
        "out_of_limits_total": int(d.get("out_of_limits_total", 0)),
    }


def _fk(d: Dict[str, Any]) -> FkResult:
    return FkResult(
        frames=list(d["frames"]),
        poses=_f64(d["poses"]),
        pose_format=d.get("pose_format", "matrix"),
        relative_to=d.get("relative_to"),
    )


def _jacobian(d: Dict[str, Any]) -> JacobianResult:
    return JacobianResult(
        frame=d["frame"],
        reference=d["reference"],
        rows=list(d["rows"]),
        columns=list(d["columns"]),
        jacobians=_f64(d["jacobians"]),
    )


def _velocity(d: Dict[str, Any]) -> InverseVelocityResult:
    return InverseVelocityResult(
        frames=list(d["frames"]),
        rows=list(d["rows"]),
        qdot=_f64(d["qdot"]),
        rank=_per_config(d["rank"], np.uint32),
        sigma_min=_per_config(d["sigma_min"]),
        damping=float(d["damping"]),
        residual=_per_config(d["residual"]),
        applied_damping=_per_config(d["applied_damping"]) if "applied_damping" in d else None,
        scale=_per_config(d["scale"]) if "scale" in d else None,
        limiting_joint=_joints(d["limiting_joint"]) if "limiting_joint" in d else None,
        joint_names=list(d.get("joint_names", [])),
        group=d.get("group"),
    )


def _joints(v: Any) -> Union[List[Optional[str]], Optional[str]]:
    """`limiting_joint`: a list of names or `null` (batched), or one (unbatched)."""
    if isinstance(v, list):
        return [None if x is None else str(x) for x in v]
    return None if v is None else str(v)


def _singularity(d: Dict[str, Any]) -> SingularityResult:
    det = d.get("determinant")
    return SingularityResult(
        frame=d["frame"],
        rows=list(d["rows"]),
        threshold=float(d["threshold"]),
        singular_values=_f64(d["singular_values"]),
        manipulability=_per_config(d["manipulability"]),
        condition_number=_per_config(d["condition_number"], null=math.inf),
        determinant=None if det is None else _per_config(det),
        singular=_per_config(d["singular"], np.bool_),
        lost_direction=_f64(d["lost_direction"]),
        null_motion=_f64(d["null_motion"]),
        manipulability_gradient=_f64(d["manipulability_gradient"]) if "manipulability_gradient" in d else None,
        ellipsoid_axes=_f64(d["ellipsoid_axes"]) if "ellipsoid_axes" in d else None,
    )


def _torque(d: Dict[str, Any]) -> StaticTorqueResult:
    g = d.get("gravity")
    gt = d.get("gravity_torque")
    return StaticTorqueResult(
        reference=d["reference"],
        torque=_f64(d["torque"]),
        frame=d.get("frame"),
        gravity_torque=None if gt is None else _f64(gt),
        gravity=None if g is None else _f64(g),
        payload_torque=None if d.get("payload_torque") is None else _f64(d["payload_torque"]),
        load_ratio=None if "load_ratio" not in d else _f64(d["load_ratio"]),
        max_load_ratio=None if "max_load_ratio" not in d else _per_config(d["max_load_ratio"]),
        limiting_joint=d.get("limiting_joint"),
        within_limits=None if "within_limits" not in d else _per_config(d["within_limits"], np.bool_),
        payload_capacity=None
        if "payload_capacity" not in d
        else _per_config(d["payload_capacity"], null=math.inf),
        capacity_joint=d.get("capacity_joint"),
    )


def _frame_velocity(d: Dict[str, Any]) -> FrameVelocityResult:
    return FrameVelocityResult(
        frames=list(d["frames"]),
        reference=d["reference"],
        twists=_f64(d["twists"]),
    )


def _jacobian_derivative(d: Dict[str, Any]) -> JacobianDerivativeResult:
    return JacobianDerivativeResult(
        frame=d["frame"],
        reference=d["reference"],
        rows=list(d["rows"]),
        columns=list(d["columns"]),
        jacobian_derivatives=_f64(d["jacobian_derivatives"]),
        drift=_f64(d["drift"]),
    )


_PARSE = {
    "fk": _fk,
    "jacobian": _jacobian,
    "inverse_velocity": _velocity,
    "singularity": _singularity,
    "static_torque": _torque,
    "frame_velocity": _frame_velocity,
    "jacobian_derivative": _jacobian_derivative,
}


class HttpClient(ClientBase):
    """kinserve over HTTP/JSON.

    >>> kin = HttpClient("http://127.0.0.1:8080")            # doctest: +SKIP
    >>> kin.fk("planar_2r", [[0.3, -1.1], [0, 0]]).poses.shape  # doctest: +SKIP
    (2, 1, 4, 4)

    Args:
        base_url: ``http://host:port`` of the server's HTTP listener.
        admin_token: sent as ``Authorization: Bearer …`` on uploads and deletes.
        timeout: seconds per request (connect and read).
        session: a ``requests.Session`` to use (one is made otherwise).
    """

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8080",
        *,
        admin_token: Optional[str] = None,
        timeout: Optional[float] = 60.0,
        session: Optional[requests.Session] = None,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.admin_token = admin_token
        self.timeout = timeout
        self._session = session or requests.Session()

    # ---------------------------------------------------------------- plumbing

    def _request(self, method: str, path: str, body: Optional[Dict[str, Any]] = None, admin: bool = False) -> Any:
        headers = {"accept": "application/json"}
        data: Optional[bytes] = None
        if body is not None:
            try:
                # JSON cannot carry NaN or infinity: refuse them here rather than send
                # invalid JSON.
                data = json.dumps(body, allow_nan=False).encode()
            except ValueError as e:
                raise client_error(f"the request holds NaN or infinity, which JSON cannot carry ({e})") from e
            headers["content-type"] = "application/json"
        if admin and self.admin_token is not None:
            headers["authorization"] = f"Bearer {self.admin_token}"
        try:
            resp = self._session.request(
                method, self.base_url + path, data=data, headers=headers, timeout=self.timeout
            )
        except requests.Timeout as e:
            raise errors.DeadlineExceeded(f"no answer within {self.timeout} s: {e}", code="transport") from e
        except requests.RequestException as e:
            raise errors.Unavailable(f"cannot reach {self.base_url}: {e}", code="transport") from e
        if resp.status_code >= 400:
            raise self._error(resp)
        try:
            return resp.json()
        except ValueError as e:
            raise errors.KinserveError(
                f"the server answered HTTP {resp.status_code} with a body that is not JSON", code="transport",
                status=resp.status_code,
            ) from e

    @staticmethod
    def _error(resp: requests.Response) -> errors.KinserveError:
        code: Optional[str] = None
        message = resp.text.strip() or resp.reason or f"HTTP {resp.status_code}"
        try:
            err = resp.json().get("error", {})
            code = err.get("code")
            message = err.get("message", message)
        except (ValueError, AttributeError):
            pass
        retry: Optional[float] = None
        ra = resp.headers.get("retry-after")
        if ra is not None:
            try:
                retry = float(ra)
            except ValueError:
                retry = None
        return errors.from_http(resp.status_code, code, message, retry)

    @staticmethod
    def _p(robot: str) -> str:
        return "/v1/robots/" + quote(robot, safe="")

    # ---------------------------------------------------------------- model cache

    def robots(self) -> List[Robot]:
        return [_robot(d) for d in self._request("GET", "/v1/robots")["robots"]]

    def robot(self, robot: str) -> Robot:
        return _robot(self._request("GET", self._p(robot)))

    def _upload(
        self,
        name: str,
        format: str,
        text: str,
        replace: bool,
        srdf: Optional[str] = None,
        srdf_lenient: bool = False,
        floating_base: bool = False,
    ) -> UploadResult:
        body: Dict[str, Any] = {"name": name, format: text}
        if srdf is not None:
            body["srdf"] = srdf
        if srdf_lenient:
            body["srdf_lenient"] = True
        if floating_base:
            body["floating_base"] = True
        if replace:
            body["replace"] = True
        d = self._request("POST", "/v1/robots", body, admin=True)
        return UploadResult(robot=_robot(d), outcome=d["outcome"])

    def _delete(self, robot: str) -> Deleted:
        d = self._request("DELETE", self._p(robot), admin=True)
        return Deleted(name=d["deleted"], id=d["id"])

    # ---------------------------------------------------------------- kinematics

    def _call(
        self, op: str, robot: str, q: npt.NDArray[np.float64], batched: bool, spec: Spec, common: Dict[str, Any]
    ) -> Any:
        body = {"q": q.tolist(), **_json_spec({**spec, **_q_common(common)})}
        if common.get("q_state") is not None:
            body["q"] = common["q_state"]
        d = self._request("POST", f"{self._p(robot)}/{_PATH[op]}", body)
        out: Any = _PARSE[op](d)
        return dataclasses.replace(out, robot_id=str(d.get("robot_id", "")), **_limit_report(d))

    def _compute(
        self, robot: str, q: npt.NDArray[np.float64], batched: bool, specs: Dict[str, Spec], common: Dict[str, Any]
    ) -> ComputeResult:
        body: Dict[str, Any] = {"q": common.get("q_state") or q.tolist(), **_json_spec(_q_common(common))}
        for op, spec in specs.items():
            body[op] = _json_spec(spec)
        d = self._request("POST", f"{self._p(robot)}/compute", body)
        parts: Dict[str, Any] = {op: _PARSE[op](d[op]) for op in specs if op in d}
        rid = str(d.get("robot_id", ""))
        parts = {op: dataclasses.replace(p, robot_id=rid) for op, p in parts.items()}
        return ComputeResult(robot=d["robot"], robot_id=rid, **parts, **_limit_report(d))

    def _ik(self, robot: str, targets: npt.NDArray[np.float64], fmt: str, batched: bool, spec: Spec) -> IkResult:
        body: Dict[str, Any] = {"targets": targets.tolist()}
        tol = {k: spec.pop(f"{k}_tolerance") for k in ("position", "orientation")}
        if any(v is not None for v in tol.values()):
            body["tolerance"] = {k: v for k, v in tol.items() if v is not None}
        if not spec.get("trajectory"):
            spec.pop("trajectory", None)
        body.update(_json_spec(spec))
        d = self._request("POST", f"{self._p(robot)}/ik", body)

        def sols(v: Any) -> List[IkSolution]:
            return [IkSolution(_f64(s["q"]), float(s["position_error"]), float(s["orientation_error"])) for s in v]

        solutions: Any = None
        if "solutions" in d:
            solutions = [sols(v) for v in d["solutions"]] if batched else sols(d["solutions"])
        return IkResult(
            robot_id=str(d.get("robot_id", "")),
            frames=list(d["frames"]),
            rows=list(d["rows"]),
            position_tolerance=float(d["tolerance"]["position"]),
            orientation_tolerance=float(d["tolerance"]["orientation"]),
            q=_f64(d["q"]),
            converged=_per_config(d["converged"], dtype=bool),
            position_error=_per_config(d["position_error"]),
            orientation_error=_per_config(d["orientation_error"]),
            iterations=_per_config(d["iterations"], dtype=np.int64),
            attempts=_per_config(d["attempts"], dtype=np.int64),
            solutions=solutions,
            joint_names=list(d.get("joint_names", [])),
            group=d.get("group"),
        )

    def close(self) -> None:
        self._session.close()

    def ready(self) -> bool:
        """Whether the server is ready (``GET /readyz`` answers 200)."""
        try:
            return self._session.get(self.base_url + "/readyz", timeout=self.timeout).status_code == 200
        except requests.RequestException:
            return False
