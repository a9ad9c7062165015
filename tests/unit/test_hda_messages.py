"""HDA messages: lidar point cloud, safety map, selected site, lidar truth, descent (topics.py and
conversions.py), round trips, wire layout, bad inputs and an independent MCAP decoder."""

from __future__ import annotations

import math
import re
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__PointField as PointField

import msgs_config.conversions as cv
import msgs_config.topics as tp
from msgs_config import BagReader, BagWriter
from msgs_config.conversions import TYPESTORE
from tests.conftest import bits, rand_vec, raw

PC2 = "sensor_msgs/msg/PointCloud2"
GRID = "nav_msgs/msg/OccupancyGrid"
PT = "geometry_msgs/msg/PointStamped"

SPECIAL = [0.0, -0.0, 5e-324, 1.7976931348623157e308, 0.1, 1 / 3, -math.pi, math.inf, -math.inf]








def cloud(rng: np.random.Generator, n: int) -> np.ndarray:
    """Sensor-frame points of a lidar frame: ranges up to 2 km, both signs."""
    return rng.uniform(-2000.0, 2000.0, size=(n, 3))


# ------------------------------------------------------------------------------- topics


def test_hda_topic_specs_and_order() -> None:
    specs = tp.hda_topics()
    got = [(s.name, s.msgtype, s.qos, s.frame_id) for s in specs]
    assert got == [
        ("/edl/hda/lidar/points", PC2, "lockstep", "lidar"),
        ("/edl/hda/lidar/truth", "sensor_msgs/msg/JointState", "lockstep", "site_enu"),
        ("/edl/hda/safety_map", GRID, "latched", "site_enu"),
        ("/edl/hda/site", PT, "lockstep", "site_enu"),
        # the guidance topic's frame: the descent output is mostly powered-descent guidance
        ("/edl/gnc/descent", "sensor_msgs/msg/JointState", "lockstep", "guidance"),
    ]
    assert tp.descent_topic().frame_id == tp.guidance_topic().frame_id
    assert tp.descent_topic().msgtype == tp.rcs_topic().msgtype == tp.guidance_topic().msgtype
    assert tp.lidar_truth_topic().msgtype == tp.radar_truth_topic().msgtype
    assert (tp.SITE_FRAME_ID, tp.LIDAR_FRAME_ID) == ("site_enu", "lidar")
    assert tp.safety_map_topic().qos_profile.durability == "transient_local"
    for s in specs:
        assert s.msgtype in TYPESTORE.fielddefs
        assert s.description
    assert len({s.name for s in specs}) == len(specs)
    # not added to the recorded topic lists (left to the integrator)
    names = {s.name for s in specs}
    assert not names & {s.name for s in tp.run_topics(["lander"], [], True, 3)}


def test_hda_field_lists() -> None:
    assert tp.LIDAR_TRUTH_FIELDS == (
        "x_m", "y_m", "z_m", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22",
        "powered",
    )
    assert tp.DESCENT_FIELDS == (
        "thrust_N", "throttle", "thrust_cmd_x_N", "thrust_cmd_y_N", "thrust_cmd_z_N",
        "torque_x_Nm", "torque_y_Nm", "torque_z_Nm", "mass_flow_kgps", "t_go_s", "phase",
        "site_x_m", "site_y_m", "site_z_m", "retargets",
    )
    assert tp.DESCENT_PHASE_CODES == {
        "coast": 0, "divert": 1, "approach": 2, "terminal": 3, "touchdown": 4,
    }


@pytest.mark.parametrize(
    ("spec", "fields"),
    [(tp.lidar_truth_topic(), tp.LIDAR_TRUTH_FIELDS), (tp.descent_topic(), tp.DESCENT_FIELDS)],
)
def test_named_array_round_trip_bit_exact(spec: tp.TopicSpec, fields: tuple[str, ...]) -> None:
    rng = np.random.default_rng(10)
    for i in range(20):
        vals = rand_vec(rng, len(fields))
        data = cv.encode_named(i, spec.frame_id, fields, vals)
        t, d = cv.decode_named(data)
        assert t == i and tuple(d) == fields
        np.testing.assert_array_equal(bits(list(d.values())), bits(vals))
        msg = raw(data, spec.msgtype)
        assert msg.header.frame_id == spec.frame_id
        assert len(msg.velocity) == 0 and len(msg.effort) == 0


# ------------------------------------------------------------------------- point cloud


def test_point_cloud_round_trip_float32() -> None:
    rng = np.random.default_rng(1)
    for n in (0, 1, 7, 128 * 128):
        pts = cloud(rng, n)
        data = cv.encode_point_cloud(123_456_789_012 + n, "lidar", pts)
        assert data[:4] == b"\x00\x01\x00\x00"
        t, frame, out = cv.decode_point_cloud(data)
        assert (t, frame) == (123_456_789_012 + n, "lidar")
        assert out.dtype == np.float64 and out.shape == (n, 3)
        # exactly the float32-rounded values; error below 0.1 mm for |coordinate| < 2 km
        np.testing.assert_array_equal(out, pts.astype(np.float32).astype(np.float64))
        if n:
            assert np.abs(out - pts).max() < 1e-4
    # float32-representable inputs come back bit-exactly, -0.0 included
    exact = np.array([[0.5, -0.0, 1999.875], [-1.0, 2.0**-20, 1024.0]])
    np.testing.assert_array_equal(bits(cv.decode_point_cloud(
        cv.encode_point_cloud(0, "lidar", exact))[2]), bits(exact))


def test_point_cloud_layout() -> None:
    pts = np.array([[1.0, 2.0, 3.0], [-4.5, 0.25, 1500.0], [0.1, 0.2, 0.3]])
    data = cv.encode_point_cloud(2_500_000_000, "lidar", np.asfortranarray(pts))
    msg = raw(data, PC2)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 500_000_000)
    assert msg.header.frame_id == "lidar"
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (1, 3, 12, 36)
    assert (msg.is_bigendian, msg.is_dense) == (False, True)
    assert [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] == [
        ("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1),
    ]
    assert msg.fields[0].datatype == PointField.FLOAT32
    # data: little-endian float32, row-major (point i at bytes 12 i .. 12 i + 11)
    expected = struct.pack("<9f", *pts.ravel())
    assert len(msg.data) == 12 * 3
    assert bytes(msg.data) == expected
    # data then is_dense (the last byte of the CDR), then zeros to a multiple of 4 (DDS padding)
    assert data.endswith(expected + b"\x01" + b"\x00" * (-(data.index(expected) + 37) % 4))
    assert len(data) % 4 == 0


def test_point_cloud_bad_inputs() -> None:
    shape_msg = re.escape("points_xyz must have shape (n, 3), got (4, 2)")
    with pytest.raises(ValueError, match=shape_msg):
        cv.encode_point_cloud(0, "lidar", np.zeros((4, 2)))
    with pytest.raises(ValueError, match=re.escape("got (3,)")):
        cv.encode_point_cloud(0, "lidar", [1.0, 2.0, 3.0])
    pts = np.zeros((5, 3))
    pts[3, 1] = math.nan
    pts[4, 2] = math.inf
    with pytest.raises(ValueError, match=r"2 non-finite point\(s\) \(first: row 3 .*is_dense"):
        cv.encode_point_cloud(0, "lidar", pts)
    with pytest.raises(ValueError, match=r"row 0 .* overflows float32"):
        cv.encode_point_cloud(0, "lidar", [[1e39, 0.0, 0.0]])
    with pytest.raises(TypeError, match="integer nanoseconds"):
        cv.encode_point_cloud(0.5, "lidar", pts[:1])  # type: ignore[arg-type]


def _pc2(**overrides: Any) -> bytes:
    """A PointCloud2 built directly with the typestore (2 points), with fields overridden."""
    pf = PointField
    base = raw(cv.encode_point_cloud(5, "lidar", [[1, 2, 3], [4, 5, 6]]), PC2)
    kw: dict[str, Any] = {k: getattr(base, k) for k in
          ("header", "height", "width", "fields", "is_bigendian", "point_step", "row_step",
           "data", "is_dense")}
    if overrides.pop("float64", False):
        kw["fields"] = [pf(name=n, offset=o, datatype=pf.FLOAT64, count=1)
                        for n, o in (("x", 0), ("y", 8), ("z", 16))]
    kw.update(overrides)
    return bytes(TYPESTORE.serialize_cdr(TYPESTORE.types[PC2](**kw), PC2))


def test_point_cloud_decode_validates_layout() -> None:
    pf = PointField
    assert cv.decode_point_cloud(_pc2())[2].tolist() == [[1, 2, 3], [4, 5, 6]]
    xyz = [pf(name=n, offset=o, datatype=7, count=1) for n, o in (("x", 0), ("y", 4), ("z", 8))]
    cases: list[tuple[dict[str, Any], str]] = [
        ({"float64": True, "point_step": 24, "row_step": 48}, "fields must be"),
        ({"fields": xyz[:2]}, "fields must be"),
        ({"fields": [xyz[1], xyz[0], xyz[2]]}, "fields must be"),
        ({"fields": [*xyz, pf(name="intensity", offset=12, datatype=7, count=1)]},
         "fields must be"),
        ({"fields": [xyz[0], xyz[1], pf(name="z", offset=8, datatype=7, count=2)]},
         "fields must be"),
        ({"is_bigendian": True}, "is_bigendian"),
        ({"point_step": 16, "row_step": 32}, "point_step must be 12, got 16"),
        ({"row_step": 36}, "row_step must be point_step . width = 24, got 36"),
        ({"data": np.zeros(20, dtype=np.uint8)}, "data has 20 bytes, expected .* 24"),
        ({"height": 2}, "data has 24 bytes, expected .* 48"),
    ]
    for overrides, pattern in cases:
        with pytest.raises(ValueError, match=pattern):
            cv.decode_point_cloud(_pc2(**overrides))
    # an organised cloud (height > 1) with the right layout decodes row-major
    data = np.frombuffer(np.arange(12, dtype="<f4").tobytes(), dtype=np.uint8)
    out = cv.decode_point_cloud(_pc2(height=2, data=data))[2]
    np.testing.assert_array_equal(out, np.arange(12.0).reshape(4, 3))


# -------------------------------------------------------------------------- safety map


def test_safety_cost_from_margin() -> None:
    margin = np.array([[1.0, 0.5, 0.004, 0.006], [1e-9, math.nan, -0.3, 0.995]])
    safe = np.array([[True, True, True, True], [True, False, False, True]])
    known = np.array([[True, True, True, True], [True, True, False, True]])
    cost = cv.safety_cost_from_margin(margin, safe, known)
    assert cost.dtype == np.int8 and cost.shape == (2, 4)
    # 100 (1 - 0.995) = 0.5000000000000004 rounds to 1; 99.6 -> 100 -> clipped to 99
    assert cost.tolist() == [[0, 50, 99, 99], [99, 100, -1, 1]]
    assert cv.safety_cost_from_margin(np.array([2.0]), [True], [True]).tolist() == [0]
    with pytest.raises(ValueError, match="same shape"):
        cv.safety_cost_from_margin(np.ones((2, 2)), np.ones((2, 3), bool), np.ones((2, 2), bool))
    with pytest.raises(ValueError, match="finite at every known safe cell"):
        cv.safety_cost_from_margin([math.nan], [True], [True])
    # nan margin is fine where the cell is unknown or unsafe
    assert cv.safety_cost_from_margin([math.nan, math.nan], [True, False], [False, True]).tolist() \
        == [-1, 100]


def test_safety_map_round_trip() -> None:
    rng = np.random.default_rng(2)
    for k in range(10):
        ny, nx = 3 + k, 5 + 2 * k  # never square: a transposition would show
        cost = rng.integers(-1, 101, size=(ny, nx))
        x0, y0 = rand_vec(rng, 2)
        t = 10**9 * k + 17
        data = cv.encode_safety_map(t, "site_enu", x0, y0, 0.5, cost)
        t2, frame, x2, y2, cell, out = cv.decode_safety_map(data)
        assert (t2, frame, cell) == (t, "site_enu", 0.5)
        assert bits(x2) == bits(x0) and bits(y2) == bits(y0)  # float64 bit-exact
        assert out.dtype == np.int8 and out.shape == (ny, nx)
        np.testing.assert_array_equal(out, cost)
    # the resolution is float32 on the wire
    cell = cv.decode_safety_map(cv.encode_safety_map(0, "site_enu", 0, 0, 0.1, [[0]]))[4]
    assert cell == float(np.float32(0.1)) == 0.10000000149011612
    # empty grid
    t, _, _, _, _, out = cv.decode_safety_map(
        cv.encode_safety_map(3, "site_enu", 0, 0, 1, np.zeros((0, 4), np.int8)))
    assert t == 3 and out.shape == (0, 4)


def test_safety_map_layout_and_row_order() -> None:
    ny, nx = 3, 4
    cost = np.zeros((ny, nx), dtype=np.int16)
    cost[0, :] = 7  # south row (lowest y)
    cost[:, 0] = -1  # west column (lowest x)
    cost[2, 3] = 100  # north-east corner
    data = cv.encode_safety_map(61_000_000_123, "site_enu", -12.5, 250.25, 0.5, cost)
    msg = raw(data, GRID)
    assert msg.header.frame_id == "site_enu"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (61, 123)
    info = msg.info
    assert info.map_load_time == msg.header.stamp
    assert (info.width, info.height, info.resolution) == (nx, ny, 0.5)
    p, o = info.origin.position, info.origin.orientation
    assert (p.x, p.y, p.z) == (-12.5, 250.25, 0.0)
    assert (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 1.0)
    d = np.asarray(msg.data)
    assert d.dtype == np.int8 and d.size == nx * ny
    # row-major, row 0 = south: data[j * nx + i] = cost[j, i]
    assert d[:nx].tolist() == [-1, 7, 7, 7]
    assert d[(ny - 1) * nx + nx - 1] == 100
    assert d.tolist() == cost.ravel().tolist()
    # the int8 bytes on the wire: -1 is 0xff, 100 is 0x64, at the very end of the CDR
    assert data[-nx * ny:] == bytes([0xFF, 7, 7, 7, 0xFF, 0, 0, 0, 0xFF, 0, 0, 100])
    assert struct.unpack("<I", data[-nx * ny - 4:-nx * ny])[0] == nx * ny  # sequence length
    out = cv.decode_safety_map(data)[5]
    assert out[0].tolist() == [-1, 7, 7, 7] and out[2, 3] == 100


def test_safety_map_matches_elevation_map_indexing() -> None:
    """cost[j, i] uses the indexing of ElevationMap.heights[j, i] (j north, i east): a point
    dropped into an elevation map lands in the cell that the decoded grid geometry puts it in."""
    from sensors_hda.hazard import ElevationMap

    emap = ElevationMap(100.0, -40.0, nx=8, ny=6, cell_m=0.5)
    x, y = 102.3, -38.1
    emap.add_points_E(np.array([[x, y, 5.0]]))
    known = emap.count > 0
    cost = cv.safety_cost_from_margin(np.ones(known.shape), known, known)
    assert cost.shape == (emap.ny, emap.nx)
    data = cv.encode_safety_map(0, "site_enu", emap.x_min_m, emap.y_min_m, emap.cell_m, cost)
    _, _, gx, gy, gc, out = cv.decode_safety_map(data)
    ((j, i),) = np.argwhere(out == 0)
    assert (int(i), int(j)) == (math.floor((x - gx) / gc), math.floor((y - gy) / gc)) == (4, 3)
    assert gx + (i + 0.5) * gc == emap.x_m[i] and gy + (j + 0.5) * gc == emap.y_m[j]


def test_safety_map_bad_inputs() -> None:
    ok = np.zeros((2, 2), dtype=np.int8)
    enc = cv.encode_safety_map
    with pytest.raises(ValueError, match=re.escape("2-D (ny, nx) array, got shape (4,)")):
        enc(0, "site_enu", 0, 0, 1, np.zeros(4, dtype=int))
    with pytest.raises(ValueError, match=re.escape("got shape (1, 2, 2)")):
        enc(0, "site_enu", 0, 0, 1, np.zeros((1, 2, 2), dtype=int))
    with pytest.raises(ValueError, match=r"integer array .* got dtype float64"):
        enc(0, "site_enu", 0, 0, 1, np.zeros((2, 2)))
    for bad, shown in ((101, "101"), (-2, "-2"), (127, "127")):
        cost = ok.astype(np.int16)
        cost[1, 0] = bad
        pattern = rf"cost out of range: 1 value.* cost\[1, 0\] = {shown}"
        with pytest.raises(ValueError, match=pattern):
            enc(0, "site_enu", 0, 0, 1, cost)
    with pytest.raises(ValueError, match=r"cost out of range.*= 255"):
        enc(0, "site_enu", 0, 0, 1, np.full((2, 2), 255, dtype=np.uint8))
    with pytest.raises(ValueError, match="cost out of range"):
        enc(0, "site_enu", 0, 0, 1, np.full((2, 2), 2**64 - 1, dtype=np.uint64))
    for cell in (0.0, -0.5, math.nan, math.inf, 1e-50, 1e39):
        with pytest.raises(ValueError, match="cell_m must be a positive finite float32"):
            enc(0, "site_enu", 0, 0, cell, ok)
    with pytest.raises(ValueError, match="x_min_m and y_min_m must be finite"):
        enc(0, "site_enu", math.nan, 0, 1, ok)


def _grid(**info_overrides: Any) -> bytes:
    base = raw(cv.encode_safety_map(5, "site_enu", 1.0, 2.0, 0.5, np.zeros((2, 3), np.int8)), GRID)
    data = info_overrides.pop("data", base.data)
    info = base.info
    kw = {k: getattr(info, k) for k in ("map_load_time", "resolution", "width", "height", "origin")}
    kw.update(info_overrides)
    msg = TYPESTORE.types[GRID](header=base.header, info=TYPESTORE.types[
        "nav_msgs/msg/MapMetaData"](**kw), data=data)
    return bytes(TYPESTORE.serialize_cdr(msg, GRID))


def test_safety_map_decode_validates() -> None:
    assert cv.decode_safety_map(_grid())[5].shape == (2, 3)
    with pytest.raises(ValueError, match=r"data has 6 cells, expected width \* height = 8"):
        cv.decode_safety_map(_grid(width=4))
    ty = TYPESTORE.types
    rotated = ty["geometry_msgs/msg/Pose"](
        position=ty["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
        orientation=ty["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.7071, w=0.7071))
    with pytest.raises(ValueError, match="orientation must be identity"):
        cv.decode_safety_map(_grid(origin=rotated))
    bad = np.array([0, 0, -5, 0, 0, -128], dtype=np.int8)
    with pytest.raises(ValueError, match=re.escape("cost out of range (expected -1 unknown or "
                                                   "0..100): values [-128, -5]")):
        cv.decode_safety_map(_grid(data=bad))


# ------------------------------------------------------------------------ point stamped


def test_point_stamped_round_trip_bit_exact() -> None:
    rng = np.random.default_rng(3)
    cases = [rand_vec(rng, 3) for _ in range(30)] + [np.array(SPECIAL[i:i + 3])
                                                     for i in range(0, 9, 3)]
    for i, p in enumerate(cases):
        data = cv.encode_point_stamped(i - 5, "site_enu", p)
        t, frame, out = cv.decode_point_stamped(data)
        assert (t, frame) == (i - 5, "site_enu")
        assert out.dtype == np.float64
        np.testing.assert_array_equal(bits(out), bits(p))
    msg = raw(cv.encode_point_stamped(1, "site_enu", [1, 2, 3]), PT)
    assert (msg.point.x, msg.point.y, msg.point.z, msg.header.frame_id) == (1, 2, 3, "site_enu")
    assert np.isnan(cv.decode_point_stamped(
        cv.encode_point_stamped(0, "site_enu", [math.nan] * 3))[2]).all()
    with pytest.raises(ValueError, match=re.escape("xyz must have shape (3,), got (2,)")):
        cv.encode_point_stamped(0, "site_enu", [1.0, 2.0])


def test_encoding_is_deterministic() -> None:
    pts = [[1.0, 2.0, 3.0]]
    assert cv.encode_point_cloud(1, "lidar", pts) == cv.encode_point_cloud(
        1, "lidar", np.array(pts, dtype=np.float32))
    assert cv.encode_safety_map(1, "site_enu", 0, 0, 0.5, [[1, 2]]) == cv.encode_safety_map(
        1, "site_enu", 0.0, 0.0, np.float64(0.5), np.array([[1, 2]], dtype=np.int8))


# ------------------------------------------------------------------------------- bag


def _hda_messages() -> list[tuple[str, int, bytes, Any]]:
    rng = np.random.default_rng(4)
    out: list[tuple[str, int, bytes, Any]] = []
    for k in range(5):
        t = k * 50_000_000
        pts = cloud(rng, 100 + k)
        cost = rng.integers(-1, 101, size=(4 + k, 6))
        site = rand_vec(rng, 3)
        truth = rand_vec(rng, len(tp.LIDAR_TRUTH_FIELDS))
        desc = rand_vec(rng, len(tp.DESCENT_FIELDS))
        out += [
            (tp.lidar_points_topic().name, t, cv.encode_point_cloud(t, "lidar", pts), pts),
            (tp.lidar_truth_topic().name, t,
             cv.encode_named(t, "site_enu", tp.LIDAR_TRUTH_FIELDS, truth), truth),
            (tp.safety_map_topic().name, t,
             cv.encode_safety_map(t, "site_enu", -10.0 - k, 20.0 + k, 0.5, cost), cost),
            (tp.selected_site_topic().name, t, cv.encode_point_stamped(t, "site_enu", site), site),
            (tp.descent_topic().name, t,
             cv.encode_named(t, tp.descent_topic().frame_id, tp.DESCENT_FIELDS, desc), desc),
        ]
    return out


def test_bag_round_trip_rosbags_and_mcap_ros2(tmp_path: Path) -> None:
    path = tmp_path / "hda"
    msgs = _hda_messages()
    with BagWriter(path, tp.hda_topics()) as bw:
        for topic, t, data, _ in msgs:
            bw.write(topic, t, data)

    with BagReader(path) as br:
        assert br.topics == {s.name: s.msgtype for s in tp.hda_topics()}
        got = [(topic, t, bytes(data)) for topic, t, data in br.messages()]
        assert sorted(got) == sorted((m[0], m[1], m[2]) for m in msgs)
        q = br.offered_qos("/edl/hda/safety_map")[0]
        assert (q.durability.name, q.reliability.name) == ("TRANSIENT_LOCAL", "RELIABLE")

    # independent decoder: mcap + mcap_ros2 (its own CDR reader and the schema in the file)
    expected = {(m[0], m[1]): m[3] for m in msgs}
    seen = 0
    with (path / "hda.mcap").open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages(log_time_order=True):
            topic, t = channel.topic, message.log_time
            value = expected[(topic, t)]
            seen += 1
            assert ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec == t
            if topic == "/edl/hda/lidar/points":
                assert schema is not None and schema.name == PC2
                assert [(f.name, f.offset, f.datatype, f.count) for f in ros.fields] == [
                    ("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1)]
                assert (ros.height, ros.width, ros.point_step) == (1, len(value), 12)
                assert ros.row_step == 12 * len(value) == len(ros.data)
                assert ros.is_dense and not ros.is_bigendian
                pts = np.frombuffer(bytes(ros.data), dtype="<f4").reshape(-1, 3)
                np.testing.assert_array_equal(pts, value.astype(np.float32))
            elif topic == "/edl/hda/safety_map":
                assert ros.header.frame_id == "site_enu"
                assert (ros.info.height, ros.info.width) == value.shape
                assert ros.info.resolution == 0.5
                assert ros.info.map_load_time.sec * 10**9 + ros.info.map_load_time.nanosec == t
                grid = np.array(list(ros.data), dtype=np.int8)  # a list of ints here
                np.testing.assert_array_equal(grid.reshape(value.shape), value)
            elif topic == "/edl/hda/site":
                p = ros.point
                np.testing.assert_array_equal(bits([p.x, p.y, p.z]), bits(value))
            else:
                fields = (tp.LIDAR_TRUTH_FIELDS if topic == "/edl/hda/lidar/truth"
                          else tp.DESCENT_FIELDS)
                assert tuple(ros.name) == fields
                np.testing.assert_array_equal(bits(list(ros.position)), bits(value))
    assert seen == len(msgs)
