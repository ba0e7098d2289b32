#!/usr/bin/env python3
"""Decodes an Aviary recording with the official `mcap` + `mcap-ros2-support` readers
(what Foxglove's ROS 2 decoding is built on) and checks what a foreign reader sees:
every channel's ros2msg schema parses, every message decodes, headers are sane, states
and clouds have plausible contents. Exits non-zero with a message on any problem. The
`/foxglove/...` channels (protobuf, well-known schemas) are check_foxglove.py's.

usage: check_mcap.py FILE.mcap
"""
import math
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def fail(msg):
    print(f"check_mcap: FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def main(path):
    counts = Counter()
    last_frame = {}
    states = 0
    cloud_points = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            fail("no summary section (file not finished)")
        raw = [c.topic for c in summary.channels.values() if not c.topic.startswith("/foxglove/")]
        for ch in summary.channels.values():
            if ch.topic.startswith("/foxglove/"):
                continue
            schema = summary.schemas[ch.schema_id]
            if schema.encoding != "ros2msg" or ch.message_encoding != "cdr":
                fail(f"{ch.topic}: schema {schema.encoding}/{ch.message_encoding}")
            if "aviary.layout_hash" not in ch.metadata:
                fail(f"{ch.topic}: no layout hash in channel metadata")
            # The ros2 profile's required channel metadata.
            if "history:" not in ch.metadata.get("offered_qos_profiles", ""):
                fail(f"{ch.topic}: no offered_qos_profiles in channel metadata")
        for schema, channel, message, msg in reader.iter_decoded_messages(topics=raw):
            topic = channel.topic
            counts[topic] += 1
            h = msg.header
            if h.stamp_ns != message.log_time:
                fail(f"{topic}: header.stamp_ns {h.stamp_ns} != log_time {message.log_time}")
            if topic != "/v0/events" and not topic.endswith("/events"):
                prev = last_frame.get(topic)
                if prev is not None and h.frame < prev:
                    fail(f"{topic}: frame went backwards ({prev} -> {h.frame})")
                last_frame[topic] = h.frame
            if topic.endswith("/state"):
                states += 1
                q = msg.attitude
                n = math.sqrt(sum(x * x for x in q))
                if abs(n - 1.0) > 1e-6:
                    fail(f"{topic}: attitude quaternion norm {n}")
                if not all(math.isfinite(x) for x in msg.position):
                    fail(f"{topic}: non-finite position {msg.position}")
            if topic.endswith("/cloud"):
                if msg.width * msg.height < len(msg.points):
                    fail(f"{topic}: {len(msg.points)} points > {msg.width}x{msg.height}")
                for p in msg.points[:50]:
                    r = math.sqrt(p.x * p.x + p.y * p.y + p.z * p.z)
                    if r > msg.range_max + 1e-3:
                        fail(f"{topic}: point at range {r} > range_max {msg.range_max}")
                cloud_points += len(msg.points)
    for needed in ["/clock", "/stats", "/v0/state", "/v0/cloud", "/v0/perception",
                   "/v0/reference", "/v0/command", "/v0/events"]:
        if counts[needed] == 0:
            fail(f"no messages on {needed}")
    if cloud_points == 0:
        fail("the camera saw nothing in the whole run")
    total = sum(counts.values())
    print(f"check_mcap: {path}: {total} messages on {len(counts)} channels decoded with "
          f"mcap_ros2 ({states} states, {cloud_points} cloud points): ok")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
