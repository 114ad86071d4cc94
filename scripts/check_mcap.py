#!/usr/bin/env python3
"""Read `hybrid run` MCAP logs back with the official Python `mcap` reader (PyPI `mcap`,
CRCs validated) and check them against what the log says about itself.

    python scripts/check_mcap.py [--hybrid path/to/hybrid] LOG.mcap...

For each log: every chunk and attachment CRC validates; the `metrics.json` and
`scenario.toml` attachments and the `run` metadata are present and agree; every controller
has its topics with the expected schema names (`foxglove.FrameTransform`,
`foxglove.PoseInFrame`, `hybrid_attitude.*`) and message counts, each at its own rate (the
control topic at every rate-loop tick, the attitude sample at every attitude tick, the truth
and the scene at the log's rates, as the `run` metadata gives them and the scenario's rates
agree; one jump message per jump); every message decodes (protobuf channels with
`mcap-protobuf-support` from the descriptor set in their schema record, JSON channels with
`json`) with exactly its schema's fields (the quadrotor's only on quadrotor runs), finite
numbers and log time equal to its simulated time; jump messages carry the hybrid time (t, j)
of the metrics' jump times with h flipping, and the logic topic is the hybrid arc of h: from
(0, 0), flowing with h and j held, jumping at the same t with h flipped and j + 1 at exactly
the metrics' jump times, to the end of a completed run.
With `--layout`, every message path of a Foxglove layout's Plot and RawMessages panels must
name a topic present in at least one of the logs and resolve in its first message in at
least one of them (the quadrotor's fields are in the quadrotor runs' logs only).
With `--hybrid`, the stored scenario is run again (`hybrid run stored.toml --json`) and must
give the stored metrics exactly: the log alone reproduces its run.

Exit status 0 when every log passes, 1 otherwise (each problem printed).
"""

import argparse
import json
import math
import subprocess
import sys
import tempfile
import tomllib
from collections import defaultdict
from pathlib import Path

from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

# topic leaf -> (schema, the `run` metadata key of its period in plant steps)
TIMED_TOPICS = {
    "control": ("hybrid_attitude.Control", "rate_every_steps"),
    "attitude_sample": ("hybrid_attitude.AttitudeSample", "attitude_every_steps"),
    "truth": ("hybrid_attitude.Truth", "truth_every_steps"),
    "tf": ("foxglove.FrameTransform", "scene_every_steps"),
    "setpoint": ("foxglove.PoseInFrame", "scene_every_steps"),
}
# The timed topics also written at a run's last row (its last step, or where it diverged).
END_TOPICS = ("truth", "tf", "setpoint")
# fields a schema has only on quadrotor runs
QUAD_FIELDS = {
    "hybrid_attitude.Control": {"thrust_sp", "motor_thrust_n"},
    "hybrid_attitude.Truth": {"position", "velocity", "position_sp", "pos_err_m"},
}
U_KINDS = {"moments", "torque", "rate"}


def numbers(value, path=""):
    """Yield (path, number) for every number in a decoded JSON value."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield path, value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from numbers(v, f"{path}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from numbers(v, f"{path}[{i}]")


def as_dict(msg):
    """A decoded protobuf message as the JSON channels spell it: every field that is set or
    has no presence, timestamps as {sec, nsec}, empty repeated fields left out."""
    if msg.DESCRIPTOR.full_name == "google.protobuf.Timestamp":
        return {"sec": msg.seconds, "nsec": msg.nanos}
    out = {}
    for field in msg.DESCRIPTOR.fields:
        value = getattr(msg, field.name)
        if field.is_repeated:
            if len(value):
                out[field.name] = [as_dict(v) if hasattr(v, "DESCRIPTOR") else v for v in value]
            continue
        if field.has_presence and not msg.HasField(field.name):
            continue
        out[field.name] = as_dict(value) if field.message_type is not None else value
    return out


def decode(schema, channel, message, decoders):
    """The message as a dict of its fields (protobuf or JSON)."""
    if channel.message_encoding == "json":
        return json.loads(message.data)
    decoder = decoders.decoder_for(channel.message_encoding, schema)
    if decoder is None:
        raise ValueError(f"{channel.topic}: no decoder for {channel.message_encoding}")
    return as_dict(decoder(message.data))


def schema_fields(schema):
    """The top-level field names of a schema record (JSON Schema or protobuf)."""
    if schema.encoding == "jsonschema":
        return set(json.loads(schema.data)["properties"])
    for file in FileDescriptorSet.FromString(schema.data).file:
        for message in file.message_type:
            if f"{file.package}.{message.name}" == schema.name:
                return {f.name for f in message.field}
    raise ValueError(f"schema {schema.name}: not in its own descriptor set")


def check_log(path, hybrid=None):
    problems = []

    def fail(msg):
        problems.append(f"{path}: {msg}")

    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            return [f"{path}: no summary section"]
        attachments = {a.name: a for a in reader.iter_attachments()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        messages = defaultdict(list)
        decoders = DecoderFactory()
        encodings = set()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            encodings.add((channel.message_encoding, schema.encoding))
            messages[channel.topic].append((message, decode(schema, channel, message, decoders)))
    if len(encodings) != 1 or not encodings <= {("protobuf", "protobuf"), ("json", "jsonschema")}:
        fail(f"channel and schema encodings {sorted(encodings)}: expected protobuf or json throughout")

    for name in ("scenario.toml", "metrics.json"):
        if name not in attachments:
            fail(f"missing attachment {name}")
    if problems:
        return problems
    report = json.loads(attachments["metrics.json"].data)
    scenario = tomllib.loads(attachments["scenario.toml"].data.decode())
    run = metadata.get("run", {})
    if report["format"] != "hybrid-attitude.report/1":
        fail(f"report format {report['format']}")
    if scenario["name"] != report["scenario"] or run.get("scenario") != report["scenario"]:
        fail("scenario names disagree between scenario.toml, metrics.json and run metadata")
    if scenario.get("seed", 0) != report["seed"] or int(run.get("seed", -1)) != report["seed"]:
        fail("seeds disagree")
    labels = [r["label"] for r in report["runs"]]
    if run.get("controllers", "").split(",") != labels:
        fail(f"run metadata controllers {run.get('controllers')} != {labels}")
    plant_hz = report["plant_hz"]
    if "state_every_steps" in run:
        fail("a log of the layout before issue 27 (every topic at every plant step): "
             "rerun it with `hybrid run LOG.mcap` to get the current layout")
        return problems
    every = {key: int(run.get(key, 0)) for _, key in TIMED_TOPICS.values()}
    rates = scenario.get("rates", {})
    for key, loop, default in (("rate_every_steps", "rate_loop_hz", 1000),
                               ("attitude_every_steps", "attitude_loop_hz", 250)):
        if every[key] * rates.get(loop, default) != plant_hz:
            fail(f"run metadata {key} = {every[key]} is not the scenario's {loop}")
    if min(every.values()) < 1:
        fail(f"run metadata periods {every}: each must be >= 1 plant step")
        return problems
    quad = "trajectory" in scenario
    channel_of = {c.topic: c for c in summary.channels.values()}

    expected_topics = {"/world"}
    for r in report["runs"]:
        label, m = r["label"], r["metrics"]
        if metadata.get(f"metrics/{label}", {}).get("jumps") != str(m["jumps"]):
            fail(f"metrics/{label} metadata disagrees with metrics.json")
        rows = round(r["end_s"] * plant_hz) + 1
        topics = {leaf: schema for leaf, (schema, _) in TIMED_TOPICS.items()}
        want = {leaf: math.ceil(rows / every[key]) for leaf, (_, key) in TIMED_TOPICS.items()}
        for leaf in END_TOPICS:  # also at the run's last row
            want[leaf] += int((rows - 1) % every[TIMED_TOPICS[leaf][1]] != 0)
        want["jump"] = m["jumps"]
        topics["jump"] = "hybrid_attitude.Jump"
        topics["logic"] = "hybrid_attitude.Logic"
        for leaf, schema_name in topics.items():
            topic = f"/{label}/{leaf}"
            expected_topics.add(topic)
            got = messages.get(topic, [])
            if leaf in want and len(got) != want[leaf]:
                fail(f"{topic}: {len(got)} messages, expected {want[leaf]}")
            channel = channel_of.get(topic)
            channel_schema = summary.schemas[channel.schema_id].name if channel else None
            if channel_schema != schema_name:
                fail(f"{topic}: schema {channel_schema}, expected {schema_name}")
            check_messages(topic, schema_name, got, summary, plant_hz, quad, fail)
        control = channel_of.get(f"/{label}/control")
        if control is not None and control.metadata.get("u_kind") not in U_KINDS:
            fail(f"/{label}/control: channel metadata u_kind = {control.metadata.get('u_kind')}")
        jumps = [data for _, data in messages.get(f"/{label}/jump", [])]
        if [j["t"] for j in jumps] != m["jump_times_s"]:
            fail(f"/{label}/jump: times differ from the metrics' jump_times_s")
        for n, j in enumerate(jumps, start=1):
            if (j["j"], j["before"]["j"], j["after"]["j"]) != (n, n - 1, n):
                fail(f"/{label}/jump #{n}: hybrid time j = {j['j']}")
            if j["before"]["h"] != -j["after"]["h"] or abs(j["after"]["h"]) != 1:
                fail(f"/{label}/jump #{n}: h does not flip: {j['before']} -> {j['after']}")
        arc = [data for _, data in messages.get(f"/{label}/logic", [])]
        check_arc(f"/{label}/logic", arc, m["jump_times_s"], r["end_s"], fail)
    if set(messages) - expected_topics:
        fail(f"unexpected topics {sorted(set(messages) - expected_topics)}")
    channels = {c.topic for c in summary.channels.values()}
    if channels != expected_topics:
        fail(f"channels {sorted(channels ^ expected_topics)} differ from the expected set")

    if hybrid is not None and not problems:
        with tempfile.TemporaryDirectory() as tmp:
            stored = Path(tmp) / "stored.toml"
            stored.write_bytes(attachments["scenario.toml"].data)
            cmd = [hybrid, "run", str(stored), "--json", "--no-log", "--quiet"]
            for label in labels:
                cmd += ["--controller", label]
            out = subprocess.run(cmd, capture_output=True, text=True)
            if out.returncode not in (0, 1):
                fail(f"rerun failed: {out.stderr.strip()}")
            else:
                again = json.loads(out.stdout)
                if [r["metrics"] for r in again["runs"]] != [r["metrics"] for r in report["runs"]]:
                    fail("rerunning the stored scenario gives different metrics")
    return problems


def check_arc(topic, arc, jump_times, end_s, fail):
    """The points of /L/logic are the hybrid arc of h: from (t, j) = (0, 0), flows (h and j
    held, t rising) and jumps (the same t, h flipped, j + 1) at the metrics' jump times, to
    the run's last row."""
    if not arc:
        fail(f"{topic}: no messages")
        return
    first = arc[0]
    if (first["t"], first["j"]) != (0.0, 0) or abs(first["h"]) != 1:
        fail(f"{topic}: starts at (t, h, j) = ({first['t']}, {first['h']}, {first['j']}), not at t = 0, j = 0")
    jumps = []
    for n, (a, b) in enumerate(zip(arc, arc[1:]), start=1):
        if b["t"] == a["t"] and b["h"] == -a["h"] and b["j"] == a["j"] + 1:
            jumps.append(b["t"])
        elif not (b["t"] > a["t"] and b["h"] == a["h"] and b["j"] == a["j"]):
            fail(f"{topic} point {n}: ({a['t']}, {a['h']}, {a['j']}) -> ({b['t']}, {b['h']}, {b['j']}) is neither a flow nor a jump")
            return
    if jumps != jump_times:
        fail(f"{topic}: jumps at {jumps[:5]}..., the metrics' at {jump_times[:5]}...")
    if end_s is not None and arc[-1]["t"] != end_s:
        fail(f"{topic}: ends at t = {arc[-1]['t']}, the run at {end_s}")


def check_messages(topic, schema_name, got, summary, plant_hz, quad, fail):
    schema = next(s for s in summary.schemas.values() if s.name == schema_name)
    fields = schema_fields(schema)
    quad_only = QUAD_FIELDS.get(schema_name, set())
    want = fields if quad else fields - quad_only
    last = -1
    for n, (msg, data) in enumerate(got):
        keys = set(data)
        if keys != want:
            fail(f"{topic} message {n}: fields {sorted(keys)} != {sorted(want)}")
            return
        for p, x in numbers(data):
            if not math.isfinite(x):
                fail(f"{topic} message {n}: {p} = {x}")
                return
        ts = data["timestamp"]
        if ts["sec"] * 1_000_000_000 + ts["nsec"] != msg.log_time or msg.publish_time != msg.log_time:
            fail(f"{topic} message {n}: timestamp differs from log time")
            return
        if "t" in data and round(data["t"] * plant_hz) * 1_000_000_000 // plant_hz != msg.log_time:
            fail(f"{topic} message {n}: log time {msg.log_time} ns is not t = {data['t']} s")
            return
        if msg.log_time < last:
            fail(f"{topic}: log time goes back at message {n}")
            return
        last = msg.log_time


def layout_paths(layout):
    """(panel, topic, [fields]) of every message path in a Foxglove layout."""
    for panel, cfg in layout["configById"].items():
        values = [p["value"] for p in cfg.get("paths", [])]
        if "topicPath" in cfg:
            values.append(cfg["topicPath"])
        for value in values:
            topic, _, rest = value.partition(".")
            yield panel, topic, [f for f in rest.split(".") if f]


def check_layout(layout_path, logs):
    layout = json.loads(Path(layout_path).read_text())
    first = defaultdict(list)  # topic -> its first decoded message in each log that has it
    decoders = DecoderFactory()
    for log in logs:
        seen = set()
        with open(log, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
                if channel.topic not in seen:
                    seen.add(channel.topic)
                    first[channel.topic].append(decode(schema, channel, message, decoders))
    problems = []

    def resolves(value, fields):
        for f in fields:
            if not isinstance(value, dict) or f not in value:
                return False
            value = value[f]
        return True

    for panel, topic, fields in layout_paths(layout):
        if topic not in first:
            problems.append(f"{layout_path}: {panel}: topic {topic} is in none of the logs")
        elif not any(resolves(m, fields) for m in first[topic]):
            problems.append(f"{layout_path}: {panel}: {topic}.{'.'.join(fields)} does not resolve")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("logs", nargs="+", type=Path)
    parser.add_argument("--hybrid", help="the hybrid binary, to rerun each stored scenario")
    parser.add_argument("--layout", action="append", default=[],
                        help="a Foxglove layout whose paths must resolve in the logs (repeatable)")
    args = parser.parse_args()
    problems = []
    for layout in args.layout:
        p = check_layout(layout, args.logs)
        problems += p
        print(f"{layout}: {'ok' if not p else f'{len(p)} problem(s)'}")
    for log in args.logs:
        p = check_log(log, args.hybrid)
        problems += p
        print(f"{log}: {'ok' if not p else f'{len(p)} problem(s)'}")
    for p in problems:
        print(p, file=sys.stderr)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
