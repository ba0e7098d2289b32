#!/usr/bin/env python3
"""Decodes the Foxglove channels of an Aviary recording with the official readers
(`mcap` + `mcap-protobuf-support`) and checks them against the raw channels of the same
file (decoded with `mcap-ros2-support`) and the recorded scenario:

- every `/foxglove/...` channel has its well-known protobuf schema and decodes, with the
  field names Foxglove's panels read; each channel's messages are in non-decreasing log
  time in file order (every channel is fed by one input topic);
- one pose on /foxglove/vN/pose and one world -> vN/body transform on /foxglove/vN/tf
  per State, with the State's position and (w, x, y, z) attitude, and one world ->
  vN/camera transform on /foxglove/vN/camera_tf and one cloud on /foxglove/vN/cloud
  (same point count, frame vN/camera, x/y/z float32, stride 12) per cloud;
- the world scene (/foxglove/scene) has every obstacle of metadata `aviary.run` ->
  `scenario_toml` at its true size and orientation, and each vehicle's goal; it is
  republished over the run;
- /foxglove/vN/path exists exactly for vehicles with a reference topic: its points are
  reference positions, in order, and it is republished on reference stamps at most every
  250 ms and at least once per 1 s of references;
- /foxglove/vN/avoidance exists exactly for vehicles with an avoidance topic: each plane
  is a published avoidance state's normal through the vehicle;
- one Log per event, its text the event's text, name its source, level from its kind:
  /foxglove/log carries the run's events (`/events`), /foxglove/vN/log vehicle N's
  (`/vN/events`);
- swarm runs (a `[consensus]` section) have no per-vehicle channels but /foxglove/swarm:
  one SceneUpdate per /swarm/state frame, logged and stamped at its stamp, with one
  entity `swarm/agents` whose spheres are the agents at their recorded positions,
  coloured by their state's status and the flags of the latest /swarm/beacon frame at or
  before theirs, and whose line list holds q -> q + v * 1 s per agent; the world scene
  has one goal region `goal/swarm` (radius `[swarm] goal_radius`) instead of per-vehicle
  goals.

Exits non-zero with a message on the first mismatch.

usage: check_foxglove.py FILE.mcap
"""
import bisect
import math
import re
import sys
import tomllib
from collections import defaultdict

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

SCHEMAS = [
    (r"/foxglove/scene", "foxglove.SceneUpdate"),
    (r"/foxglove/log", "foxglove.Log"),
    (r"/foxglove/v\d+/tf", "foxglove.FrameTransforms"),
    (r"/foxglove/v\d+/camera_tf", "foxglove.FrameTransforms"),
    (r"/foxglove/v\d+/pose", "foxglove.PoseInFrame"),
    (r"/foxglove/v\d+/cloud", "foxglove.PointCloud"),
    (r"/foxglove/v\d+/log", "foxglove.Log"),
    (r"/foxglove/v\d+/path", "foxglove.SceneUpdate"),
    (r"/foxglove/v\d+/avoidance", "foxglove.SceneUpdate"),
    (r"/foxglove/swarm", "foxglove.SceneUpdate"),
]
# Sim-time periods of the reference path (aviary_foxglove::PATH_MIN_INTERVAL_NS and
# SCENE_PERIOD_NS).
PATH_MIN_INTERVAL_NS = 250_000_000
PATH_MAX_INTERVAL_NS = 1_000_000_000
# event_kind: FAULT = 4, COLLISION = 3; foxglove.Log levels: INFO 2, WARNING 3, ERROR 4.
LEVELS = {4: 4, 3: 3}
MODE_OBSTACLE_AVOIDANCE = 2
EPS = 1e-9
# aviary_foxglove: AGENT_MARKER_DIAMETER_M, VELOCITY_LINE_S and the agent colours
# (RGBA) of agent_color(); msgs: STATUS_COLLIDING, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE.
AGENT_MARKER_DIAMETER_M = 1.0
VELOCITY_LINE_S = 1.0
AGENT_COLOR = (0.2, 0.5, 1.0, 1.0)
AGENT_AT_GOAL_COLOR = (0.1, 0.8, 0.25, 1.0)
AGENT_NEAR_OBSTACLE_COLOR = (1.0, 0.55, 0.0, 1.0)
AGENT_COLLIDING_COLOR = (0.95, 0.1, 0.1, 1.0)
STATUS_COLLIDING = 1
BEACON_AT_GOAL = 1
BEACON_NEAR_OBSTACLE = 2
LINE_LIST = 2  # foxglove.LinePrimitive.Type


def fail(msg):
    print(f"check_foxglove: FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def ns(ts):
    """A `google.protobuf.Timestamp` (what `foxglove.*.timestamp` is) in nanoseconds."""
    return ts.seconds * 1_000_000_000 + ts.nanos


def same(a, b, tol=0.0):
    """Equal floats, NaN equal to NaN (the converter passes NaN through)."""
    a, b = list(a), list(b)
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if math.isnan(x) and math.isnan(y):
            continue
        if not abs(x - y) <= tol:
            return False
    return True


def text(field):
    raw = bytes(field)
    return raw.split(b"\0", 1)[0].decode("utf-8", "replace")


def quat_matrix(q):
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rpy_matrix(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (scenario `rotation_deg`), in radians."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = [[1, 0, 0], [0, cr, -sr], [0, sr, cr]]
    ry = [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]
    rz = [[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]
    return matmul(rz, matmul(ry, rx))


def fox_quat(q):
    return (q.w, q.x, q.y, q.z)


def vec(v):
    return (v.x, v.y, v.z)


def check_primitive_pose(where, pose, center, rot):
    if not same(vec(pose.position), center, 1e-9):
        fail(f"{where}: position {vec(pose.position)} != {center}")
    got = quat_matrix(fox_quat(pose.orientation))
    for i in range(3):
        if not same(got[i], rot[i], 1e-9):
            fail(f"{where}: orientation {got} != {rot}")


def check_obstacle(i, o, entity):
    kind = o.get("type")
    where = f"/foxglove/scene obstacle/{i} ({kind})"
    ident = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    if kind == "sphere":
        p = entity.spheres[0]
        if not same(vec(p.size), [2 * o["radius"]] * 3, 1e-12):
            fail(f"{where}: size {vec(p.size)}, radius {o['radius']}")
        check_primitive_pose(where, p.pose, o["center"], ident)
    elif kind == "box":
        p = entity.cubes[0]
        if not same(vec(p.size), [2 * h for h in o["half_extents"]], 1e-12):
            fail(f"{where}: size {vec(p.size)}, half extents {o['half_extents']}")
        rot = rpy_matrix(0.0, 0.0, math.radians(o.get("yaw_deg", 0.0)))
        check_primitive_pose(where, p.pose, o["center"], rot)
    elif kind == "cylinder":
        p = entity.cylinders[0]
        want = [2 * o["radius"], 2 * o["radius"], 2 * o["half_height"]]
        if not same(vec(p.size), want, 1e-12):
            fail(f"{where}: size {vec(p.size)} != {want}")
        check_primitive_pose(where, p.pose, o["center"], ident)
    elif kind == "ellipsoid":
        p = entity.spheres[0]
        if not same(vec(p.size), [2 * a for a in o["semi_axes"]], 1e-12):
            fail(f"{where}: size {vec(p.size)}, semi-axes {o['semi_axes']}")
        r, pi, y = (math.radians(d) for d in o.get("rotation_deg", [0.0, 0.0, 0.0]))
        check_primitive_pose(where, p.pose, o["center"], rpy_matrix(r, pi, y))
    elif kind == "mesh":
        p = entity.triangles[0]
        pts = [vec(q) for q in p.points]
        if len(pts) != len(o["vertices"]) or any(
            not same(a, b) for a, b in zip(pts, o["vertices"])
        ):
            fail(f"{where}: vertices differ")
        if list(p.indices) != [k for t in o["triangles"] for k in t]:
            fail(f"{where}: triangles differ")
    else:
        fail(f"{where}: unknown obstacle type in the recorded scenario")


def agent_color(status, flags):
    if status & STATUS_COLLIDING:
        return AGENT_COLLIDING_COLOR
    if flags & BEACON_NEAR_OBSTACLE:
        return AGENT_NEAR_OBSTACLE_COLOR
    if flags & BEACON_AT_GOAL:
        return AGENT_AT_GOAL_COLOR
    return AGENT_COLOR


def check_swarm(raw_swarm, raw_beacons, swarm_msgs):
    """/foxglove/swarm against /swarm/state and /swarm/beacon."""
    where = "/foxglove/swarm"
    if not raw_swarm:
        fail("a swarm run with no /swarm/state")
    if len(swarm_msgs) != len(raw_swarm):
        fail(f"{where}: {len(swarm_msgs)} messages for {len(raw_swarm)} /swarm/state frames")
    beacon_frames = sorted(raw_beacons)
    coloured = 0
    for (stamp, frame, agents), (t, msg) in zip(raw_swarm, swarm_msgs):
        at = f"{where} at {t} ns"
        if t != stamp:
            fail(f"{at}: logged at {t}, the state frame is stamped {stamp}")
        if list(msg.deletions) or [e.id for e in msg.entities] != ["swarm/agents"]:
            fail(f"{at}: entities {[e.id for e in msg.entities]}, {len(msg.deletions)} deletions")
        e = msg.entities[0]
        if e.frame_id != "world" or ns(e.timestamp) != stamp:
            fail(f"{at}: frame {e.frame_id!r}, timestamp {ns(e.timestamp)}")
        if len(e.spheres) != len(agents):
            fail(f"{at}: {len(e.spheres)} spheres for {len(agents)} agents")
        i = bisect.bisect_right(beacon_frames, frame) - 1
        flags = raw_beacons[beacon_frames[i]] if i >= 0 else []
        for k, (sphere, (pos, vel, status)) in enumerate(zip(e.spheres, agents)):
            if not same(vec(sphere.pose.position), pos):
                fail(f"{at}: agent {k} at {vec(sphere.pose.position)}, recorded at {pos}")
            if not same(vec(sphere.size), [AGENT_MARKER_DIAMETER_M] * 3):
                fail(f"{at}: agent {k} of size {vec(sphere.size)}")
            want = agent_color(status, flags[k] if k < len(flags) else 0)
            got = (sphere.color.r, sphere.color.g, sphere.color.b, sphere.color.a)
            if not same(got, want, 1e-12):
                fail(f"{at}: agent {k} coloured {got}, want {want} (status {status}, "
                     f"beacon frame {beacon_frames[i] if i >= 0 else None})")
            coloured += want != AGENT_COLOR
        if len(e.lines) != 1 or e.lines[0].type != LINE_LIST:
            fail(f"{at}: {len(e.lines)} lines, want one line list")
        pts = [vec(p) for p in e.lines[0].points]
        if len(pts) != 2 * len(agents):
            fail(f"{at}: {len(pts)} line points for {len(agents)} agents")
        for k, (pos, vel, _) in enumerate(agents):
            tip = [pos[j] + vel[j] * VELOCITY_LINE_S for j in range(3)]
            if not same(pts[2 * k], pos) or not same(pts[2 * k + 1], tip, 1e-9):
                fail(f"{at}: velocity line {k} {pts[2 * k]} -> {pts[2 * k + 1]}, want {pos} -> {tip}")
    return coloured


def main(path):
    raw_states = defaultdict(list)  # v -> [(stamp, position, attitude)]
    raw_clouds = defaultdict(list)  # v -> [(stamp, sensor_position, attitude, n)]
    raw_refs = defaultdict(list)  # v -> [position]
    raw_ref_stamps = defaultdict(list)  # v -> [stamp]
    raw_avoid = defaultdict(dict)  # v -> stamp -> (mode, normal)
    raw_events = defaultdict(list)  # v (None: the run's) -> [(stamp, level, text, source)]
    body_tf = defaultdict(list)
    camera_tf = defaultdict(list)
    poses = defaultdict(list)
    clouds = defaultdict(list)
    logs = defaultdict(list)  # v (None: /foxglove/log) -> [(stamp, level, text, name)]
    world_scenes = []
    path_msgs = defaultdict(list)  # v -> [(log time, stamp, points)]
    plane_at = []  # (v, stamp, position, normal) of each avoidance plane drawn
    planes = 0
    raw_swarm = []  # [(stamp, frame, [(position, velocity, status)])]
    raw_beacons = {}  # frame -> [flags]
    swarm_msgs = []  # [(log time, SceneUpdate)]
    with open(path, "rb") as f:
        reader = make_reader(
            f, decoder_factories=[Ros2DecoderFactory(), ProtobufDecoderFactory()]
        )
        summary = reader.get_summary()
        if summary is None:
            fail("no summary section (file not finished)")
        meta = None
        for m in reader.iter_metadata():
            if m.name == "aviary.run":
                meta = m.metadata
        if meta is None:
            fail("no aviary.run metadata")
        scenario = tomllib.loads(meta["scenario_toml"])
        fox_topics = set()
        raw_topics = set()
        for ch in summary.channels.values():
            if not ch.topic.startswith("/foxglove/"):
                raw_topics.add(ch.topic)
                continue
            fox_topics.add(ch.topic)
            schema = summary.schemas.get(ch.schema_id)
            want = next((s for pat, s in SCHEMAS if re.fullmatch(pat, ch.topic)), None)
            if want is None:
                fail(f"{ch.topic}: not a Foxglove channel this check knows")
            if schema is None or (schema.name, schema.encoding, ch.message_encoding) != (
                want,
                "protobuf",
                "protobuf",
            ):
                got = schema and (schema.name, schema.encoding)
                fail(f"{ch.topic}: schema {got}/{ch.message_encoding}, want {want} protobuf")
        is_swarm = "consensus" in scenario
        # A swarm run's agents have no per-vehicle topics (one /swarm/state slice).
        nveh = 0 if is_swarm else len(scenario["vehicles"])
        needed = {"/foxglove/scene", "/foxglove/log"}
        if is_swarm:
            needed.add("/foxglove/swarm")
        for v in range(nveh):
            needed |= {f"/foxglove/v{v}/{c}" for c in ("tf", "camera_tf", "pose", "cloud", "log")}
            # The path and the plane exist exactly for the vehicles with that raw topic.
            for raw, fox in (("reference", "path"), ("avoidance", "avoidance")):
                if f"/v{v}/{raw}" in raw_topics:
                    needed.add(f"/foxglove/v{v}/{fox}")
        for n in sorted(needed - fox_topics):
            fail(f"no channel {n} (channels: {sorted(fox_topics)})")
        for n in sorted(fox_topics - needed):
            fail(f"unexpected channel {n} for this scenario (needed: {sorted(needed)})")

        try:
            # File order: what a channel's writer wrote, in the order it wrote it.
            decoded = list(reader.iter_decoded_messages(log_time_order=False))
        except Exception as e:  # noqa: BLE001 - any decode failure is the finding
            fail(f"a message does not decode: {e!r}")
        # Every Foxglove channel is fed by one input topic: non-decreasing log time.
        last_log_time = {}
        for _, channel, message, _ in decoded:
            topic = channel.topic
            if not topic.startswith("/foxglove/"):
                continue
            prev = last_log_time.get(topic)
            if prev is not None and message.log_time < prev:
                fail(f"{topic}: log time {message.log_time} after {prev} (out of order)")
            last_log_time[topic] = message.log_time
        for schema, channel, message, msg in decoded:
            topic = channel.topic
            t = message.log_time
            m = re.fullmatch(r"/(?:foxglove/)?v(\d+)/(\w+)", topic)
            v = int(m.group(1)) if m else None
            kind = m.group(2) if m else None
            try:
                if not topic.startswith("/foxglove/"):
                    if topic == "/swarm/state":
                        raw_swarm.append((
                            msg.header.stamp_ns,
                            msg.header.frame,
                            [(tuple(a.position), tuple(a.velocity), a.status)
                             for a in msg.agents],
                        ))
                    elif topic == "/swarm/beacon":
                        raw_beacons[msg.header.frame] = [b.flags for b in msg.beacons]
                    elif kind == "state":
                        raw_states[v].append((msg.header.stamp_ns, msg.position, msg.attitude))
                    elif kind == "cloud":
                        raw_clouds[v].append(
                            (msg.header.stamp_ns, msg.sensor_position, msg.sensor_attitude,
                             len(msg.points))
                        )
                    elif kind == "reference":
                        raw_refs[v].append(tuple(msg.position))
                        raw_ref_stamps[v].append(msg.header.stamp_ns)
                    elif kind == "avoidance":
                        raw_avoid[v][msg.header.stamp_ns] = (msg.mode, tuple(msg.plane_normal))
                    elif kind == "events" or topic == "/events":
                        raw_events[v].append(
                            (msg.header.stamp_ns, LEVELS.get(msg.kind, 2), text(msg.text),
                             text(msg.source))
                        )
                    continue
                if schema.name != msg.DESCRIPTOR.full_name:
                    fail(f"{topic}: decoded as {msg.DESCRIPTOR.full_name}, schema {schema.name}")
                if kind in ("tf", "camera_tf"):
                    # /foxglove/vN/tf: world -> vN/body per State; /foxglove/vN/camera_tf:
                    # world -> vN/camera per cloud; one transform a message.
                    frame = f"v{v}/body" if kind == "tf" else f"v{v}/camera"
                    if len(msg.transforms) != 1:
                        fail(f"{topic}: {len(msg.transforms)} transforms in one message")
                    tr = msg.transforms[0]
                    if tr.parent_frame_id != "world":
                        fail(f"{topic}: parent frame {tr.parent_frame_id!r}")
                    if tr.child_frame_id != frame:
                        fail(f"{topic}: child frame {tr.child_frame_id!r}, want {frame!r}")
                    if ns(tr.timestamp) != t:
                        fail(f"{topic}: timestamp {ns(tr.timestamp)} != log time {t}")
                    dest = body_tf if kind == "tf" else camera_tf
                    dest[v].append((t, vec(tr.translation), fox_quat(tr.rotation)))
                elif kind == "pose":
                    if msg.frame_id != "world":
                        fail(f"{topic}: frame {msg.frame_id!r}")
                    poses[v].append(
                        (ns(msg.timestamp), vec(msg.pose.position), fox_quat(msg.pose.orientation))
                    )
                elif kind == "cloud":
                    names = [(fl.name, fl.offset, fl.type) for fl in msg.fields]
                    # PackedElementField.NumericType FLOAT32 = 7
                    if names != [("x", 0, 7), ("y", 4, 7), ("z", 8, 7)] or msg.point_stride != 12:
                        fail(f"{topic}: fields {names}, stride {msg.point_stride}")
                    if msg.frame_id != f"v{v}/camera":
                        fail(f"{topic}: frame {msg.frame_id!r}")
                    if len(msg.data) % 12:
                        fail(f"{topic}: {len(msg.data)} data bytes, not whole points")
                    clouds[v].append((ns(msg.timestamp), len(msg.data) // 12))
                elif topic == "/foxglove/log" or kind == "log":
                    logs[v].append((ns(msg.timestamp), msg.level, msg.message, msg.name))
                elif topic == "/foxglove/scene":
                    world_scenes.append((t, msg))
                elif topic == "/foxglove/swarm":
                    swarm_msgs.append((t, msg))
                elif kind == "path":
                    ids = [e.id for e in msg.entities]
                    if ids != [f"v{v}/reference_path"] or list(msg.deletions):
                        fail(f"{topic}: entities {ids}, {len(msg.deletions)} deletions")
                    e = msg.entities[0]
                    path_msgs[v].append(
                        (t, ns(e.timestamp), [vec(p) for p in e.lines[0].points])
                    )
                elif kind == "avoidance":
                    plane = f"v{v}/avoidance_plane"
                    for d in msg.deletions:
                        if d.id != plane:
                            fail(f"{topic}: deletion of {d.id!r}")
                    for e in msg.entities:
                        if e.id != plane:
                            fail(f"{topic}: entity {e.id!r}")
                        planes += 1
                        cube = e.cubes[0]
                        rot = quat_matrix(fox_quat(cube.pose.orientation))
                        n = [rot[i][2] for i in range(3)]
                        plane_at.append((v, ns(e.timestamp), vec(cube.pose.position), n))
            except AttributeError as e:
                fail(f"{topic}: field missing: {e}")

    # Poses and body transforms: one per State, same values.
    for v in range(nveh):
        states = raw_states[v]
        if not states:
            fail(f"no states of v{v}")
        for name, got in [(f"/foxglove/v{v}/pose", poses[v]), (f"v{v}/body transforms", body_tf[v])]:
            if len(got) != len(states):
                fail(f"{name}: {len(got)} messages for {len(states)} states")
            for (st, sp, sq), (ft, fp, fq) in zip(states, got):
                if st != ft or not same(sp, fp) or not same(sq, fq):
                    fail(f"{name}: at {st} ns state {sp} {sq} vs {ft} ns {fp} {fq}")
        rc = raw_clouds[v]
        if len(clouds[v]) != len(rc) or len(camera_tf[v]) != len(rc):
            fail(f"v{v}: {len(clouds[v])} Foxglove clouds, {len(camera_tf[v])} camera "
                 f"transforms for {len(rc)} clouds")
        for (st, spos, satt, n), (ft, fn), (tt, tp, tq) in zip(rc, clouds[v], camera_tf[v]):
            if (st, n) != (ft, fn):
                fail(f"/foxglove/v{v}/cloud at {ft} ns: {fn} points, the cloud at {st} ns has {n}")
            if st != tt or not same(spos, tp) or not same(satt, tq):
                fail(f"v{v}/camera transform at {tt} ns != sensor pose at {st} ns")

    # Each plane is an avoiding state's normal through the vehicle: the latest State at
    # or before its stamp.
    for v, t, pos, n in plane_at:
        where = f"/foxglove/v{v}/avoidance"
        mode, normal = raw_avoid[v].get(t, (None, None))
        if mode != MODE_OBSTACLE_AVOIDANCE:
            fail(f"{where}: plane at {t} ns without an avoiding state")
        if not same(n, normal, 1e-9):
            fail(f"{where}: plane normal {n} != {normal}")
        stamps = [s[0] for s in raw_states[v]]
        i = bisect.bisect_right(stamps, t) - 1
        if i < 0 or not same(pos, raw_states[v][i][1]):
            fail(f"{where}: plane at {t} ns at {pos}, not through the vehicle")

    # The world scene: obstacles at their true size, goals; republished through the run.
    if not world_scenes:
        fail("no /foxglove/scene message")
    last_stamps = [s[-1][0] for s in raw_states.values() if s] + [s[0] for s in raw_swarm[-1:]]
    if not last_stamps:
        fail("no states at all")
    duration_s = max(last_stamps) * 1e-9
    if len(world_scenes) < max(1, int(duration_s) - 1):
        fail(f"/foxglove/scene published {len(world_scenes)} times in {duration_s:.1f} s")
    for t, scene in world_scenes:
        ent = {e.id: e for e in scene.entities}
        for i, o in enumerate(scenario.get("world", {}).get("obstacles", [])):
            if f"obstacle/{i}" not in ent:
                fail(f"/foxglove/scene at {t}: no obstacle/{i}")
            check_obstacle(i, o, ent[f"obstacle/{i}"])
        if is_swarm:
            sw = scenario["swarm"]
            g = ent.get("goal/swarm")
            if g is None or any(i.startswith("goal/v") for i in ent):
                fail(f"/foxglove/scene at {t}: goals {[i for i in ent if i.startswith('goal')]}")
            s = g.spheres[0]
            d = 2 * sw["goal_radius"]
            if not same(vec(s.pose.position), sw["goal"]) or not same(vec(s.size), [d] * 3):
                fail(f"goal/swarm: {vec(s.pose.position)} size {vec(s.size)}")
            continue
        tol = scenario["success"]["goal_tolerance"]
        for v, veh in enumerate(scenario["vehicles"]):
            g = ent.get(f"goal/v{v}")
            if g is None:
                fail(f"/foxglove/scene at {t}: no goal/v{v}")
            s = g.spheres[0]
            if not same(vec(s.pose.position), veh["goal"]) or not same(vec(s.size), [2 * tol] * 3):
                fail(f"goal/v{v}: {vec(s.pose.position)} size {vec(s.size)}")

    # The reference path: reference positions, in order; published on reference stamps,
    # at most every PATH_MIN_INTERVAL_NS, and again by PATH_MAX_INTERVAL_NS in any case.
    for v in range(nveh):
        where = f"/foxglove/v{v}/path"
        paths = path_msgs[v]
        refs = raw_refs[v]
        stamps = raw_ref_stamps[v]
        if refs and not paths:
            fail(f"v{v}: references but nothing on {where}")
        if paths and not refs:
            fail(f"{where}: a path with no references")
        if paths:
            pub = [s for _, s, _ in paths]
            if any(lt != s for lt, s, _ in paths):
                fail(f"{where}: a path whose timestamp is not its log time")
            known = set(stamps)
            if any(s not in known for s in pub):
                fail(f"{where}: a path at a stamp that is not a reference's")
            if pub[0] != stamps[0]:
                fail(f"{where}: first path at {pub[0]} ns, the first reference at {stamps[0]} ns")
            for a, b in zip(pub, pub[1:]):
                if b - a < PATH_MIN_INTERVAL_NS:
                    fail(f"{where}: paths at {a} and {b} ns, less than 250 ms apart")
            for k, a in enumerate(pub):
                # The first reference at or after a + 1 s republishes the path.
                j = bisect.bisect_left(stamps, a + PATH_MAX_INTERVAL_NS)
                nxt = pub[k + 1] if k + 1 < len(pub) else None
                if j < len(stamps) and (nxt is None or nxt > stamps[j]):
                    fail(f"{where}: no path between {a} ns and the reference at {stamps[j]} ns")
            pts = paths[-1][2]
            k = 0
            for p in pts:
                while k < len(refs) and not same(refs[k], p):
                    k += 1
                if k == len(refs):
                    fail(f"v{v}/reference_path: point {p} is not a later reference position")
            if not same(pts[0], refs[0]):
                fail(f"v{v}/reference_path starts at {pts[0]}, the first reference is {refs[0]}")

    # Logs: one per event, same text, source and level; the run's events on
    # /foxglove/log, each vehicle's on its /foxglove/vN/log.
    all_logs = sorted(x for msgs in logs.values() for x in msgs)
    all_events = sorted(x for evs in raw_events.values() for x in evs)
    if all_logs != all_events:
        fail(f"all logs {all_logs[:5]}… != all events {all_events[:5]}…")
    for v in [None] + list(range(nveh)):
        where = "/foxglove/log" if v is None else f"/foxglove/v{v}/log"
        events = "/events" if v is None else f"/v{v}/events"
        if sorted(logs[v]) != sorted(raw_events[v]):
            fail(f"{where} {sorted(logs[v])[:5]}… != {events} {sorted(raw_events[v])[:5]}…")
    unknown = set(logs) - {None, *range(nveh)}
    if unknown:
        fail(f"logs of unknown vehicles {sorted(unknown)}")

    swarm_note = ""
    if is_swarm:
        coloured = check_swarm(raw_swarm, raw_beacons, swarm_msgs)
        agents = sum(len(a) for _, _, a in raw_swarm)
        swarm_note = (f"{len(swarm_msgs)} swarm frames ({agents} agent markers, {coloured} "
                      f"flagged), ")
    elif swarm_msgs:
        fail("/foxglove/swarm in a run that is not a swarm run")

    n_fox = sum(len(x) for x in poses.values()) + sum(len(x) for x in clouds.values())
    n_paths = sum(len(x) for x in path_msgs.values())
    print(
        f"check_foxglove: {path}: {len(fox_topics)} Foxglove channels in log-time order; "
        f"{n_fox} poses+clouds, {swarm_note}{len(all_logs)} logs, {len(world_scenes)} world "
        f"scenes, {n_paths} paths, {planes} avoidance planes match the raw channels and the "
        f"scenario: ok"
    )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
