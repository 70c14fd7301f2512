"""The client uploads again what a server does not have: two real kinserve processes
(no model store), an upload on one, then calls on the other (HTTP) or on the same
address after a restart (gRPC); each call succeeds after one re-upload, by name and by
content id."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator, List, Tuple

import numpy as np
import pytest

import kinserve
from conftest import REPO, Server, start_server, stop_server

SRDF = """<robot name="planar_3r"><group name="arm"><chain base_link="base_link" tip_link="tip"/></group>
<group_state name="bent" group="arm"><joint name="joint1" value="0.1"/><joint name="joint2" value="0.2"/>
<joint name="joint3" value="0.3"/></group_state></robot>"""


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Tuple[Server, Server]]:
    tmp = tmp_path_factory.mktemp("reupload")
    a = start_server(tmp, [], "a")
    b = start_server(tmp, [], "b")
    yield a, b
    assert stop_server(a) == 0
    assert stop_server(b) == 0


def count_uploads(c: kinserve.HttpClient | kinserve.GrpcClient) -> List[str]:
    """The names ``c`` uploads from now on (its own uploads and its re-uploads)."""
    names: List[str] = []
    inner = c._upload

    def counted(name: str, *args: Any, **kwargs: Any) -> Any:
        names.append(name)
        return inner(name, *args, **kwargs)

    c._upload = counted  # type: ignore[method-assign]
    return names


def test_http_client_uploads_again_on_another_server(pair: Tuple[Server, Server]) -> None:
    a, b = pair
    urdf = (REPO / "robots" / "planar_3r.urdf").read_text()
    q = np.array([[0.1, 0.2, 0.3], [0.4, -0.5, 0.6]])
    with kinserve.HttpClient(a.http_url) as c, kinserve.HttpClient(b.http_url) as on_b:
        # With its SRDF: another content id than the bundled planar_3r.
        up = c.upload("py_moving_3r", urdf=urdf, srdf=SRDF)
        expected = c.fk("py_moving_3r", q).poses
        uploads = count_uploads(c)
        # The same client, now talking to a server that never saw the robot.
        c.base_url = b.http_url
        np.testing.assert_array_equal(c.fk("py_moving_3r", q).poses, expected)
        assert uploads == ["py_moving_3r"], "one re-upload"
        assert on_b.robot("py_moving_3r").id == up.robot.id, "the same content, the same id"
        assert on_b.robot("py_moving_3r").states[0].name == "bent", "with its SRDF"
        # Known now: no more uploads.
        c.jacobian("py_moving_3r", q)
        assert uploads == ["py_moving_3r"]
        # By content id: deleted behind the client's back, the id is unknown there.
        on_b.delete("py_moving_3r")
        with pytest.raises(kinserve.NotFound) as e:
            on_b.fk(up.robot.id, q)
        assert e.value.code == "unknown_robot_id" and up.robot.id in e.value.message
        r = c.compute(up.robot.id, q, fk={}, singularity={})
        np.testing.assert_array_equal(r.fk.poses, expected)  # type: ignore[union-attr]
        assert uploads == ["py_moving_3r"] * 2
        # A robot the client did not upload is not found, as before; nothing is sent.
        with pytest.raises(kinserve.NotFound):
            c.fk("py_never_uploaded", q)
        assert len(uploads) == 2
        # A deleted robot is forgotten: not uploaded again.
        c.delete("py_moving_3r")
        assert c.kept_uploads() == []
        with pytest.raises(kinserve.NotFound):
            c.fk("py_moving_3r", q)
        assert len(uploads) == 2


def test_grpc_client_uploads_again_after_a_restart(pair: Tuple[Server, Server], tmp_path: Path) -> None:
    a, _ = pair
    # A server of its own, restarted on the same ports (no model store: it forgets).
    srv = start_server(tmp_path, [], "restarted")
    ports = (int(srv.http_url.rsplit(":", 1)[1]), int(srv.grpc_target.rsplit(":", 1)[1]))
    # The bundled 2R arm under another model name: another content id than the bundled
    # one (which the restarted server has, so an id of the same content would be found).
    dh = (REPO / "robots" / "planar_2r.dh.json").read_text().replace('"name": "planar_2r"', '"name": "py_2r"', 1)
    q = np.array([0.3, -0.7])
    with kinserve.GrpcClient(srv.grpc_target, timeout=10) as g:
        up = g.upload("py_restarted_2r", dh=dh)
        expected = g.ik("py_restarted_2r", g.fk("py_restarted_2r", q).poses[0], rng_seed=1)
        assert stop_server(srv) == 0
        srv = start_server(tmp_path, [], "restarted-again", ports=ports)
        try:
            uploads = count_uploads(g)
            again = g.ik("py_restarted_2r", g.fk("py_restarted_2r", q).poses[0], rng_seed=1)
            np.testing.assert_array_equal(again.q, expected.q)
            assert uploads == ["py_restarted_2r"], "one re-upload"
            assert g.robot("py_restarted_2r").id == up.robot.id
            # By id, after another restart.
            assert stop_server(srv) == 0
            srv = start_server(tmp_path, [], "restarted-thrice", ports=ports)
            v = g.inverse_velocity(up.robot.id, q, [0.1, 0.0], rows=["vx", "vy"])
            assert v.qdot.shape == (2,)
            assert uploads == ["py_restarted_2r"] * 2
        finally:
            assert stop_server(srv) == 0
