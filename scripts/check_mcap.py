#!/usr/bin/env python3
"""Read `hybrid run` MCAP logs back with the official Python `mcap` reader (PyPI `mcap`,
CRCs validated) and check them against what the log says about itself.

    python scripts/check_mcap.py [--hybrid path/to/hybrid] LOG.mcap...

For each log: every chunk and attachment CRC validates; the `metrics.json` and
`scenario.toml` attachments and the `run` metadata are present and agree; every controller
has its topics with the expected schema names (`foxglove.FrameTransform`,
`foxglove.PoseInFrame`, `hybrid_attitude.*`) and message counts (rows at the logged rate,
scene topics at the scene rate, one jump message per jump); every message decodes as JSON
with exactly its schema's fields, finite numbers and log time equal to its simulated time;
jump messages carry the hybrid time (t, j) of the metrics' jump times with h flipping.
With `--layout`, every message path of a Foxglove layout's Plot and RawMessages panels must
name a topic present in at least one of the logs and resolve in its messages there.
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

from mcap.reader import make_reader

SIGNAL_TOPICS = {
    "attitude": "hybrid_attitude.Attitude",
    "rates": "hybrid_attitude.Rates",
    "command": "hybrid_attitude.Command",
    "logic": "hybrid_attitude.Logic",
}
SCENE_TOPICS = {
    "tf": "foxglove.FrameTransform",
    "pose": "foxglove.PoseInFrame",
    "setpoint": "foxglove.PoseInFrame",
}
OPTIONAL_FIELDS = {"hybrid_attitude.Command": {"thrust_sp", "motor_thrust_n"}}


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
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            messages[channel.topic].append((schema.name, message))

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
    state_every = int(run["state_every_steps"])
    scene_every = int(run["scene_every_steps"])
    quad = "trajectory" in scenario

    expected_topics = {"/world"}
    for r in report["runs"]:
        label, m = r["label"], r["metrics"]
        if metadata.get(f"metrics/{label}", {}).get("jumps") != str(m["jumps"]):
            fail(f"metrics/{label} metadata disagrees with metrics.json")
        rows = round(r["end_s"] * plant_hz) + 1
        topics = dict(SIGNAL_TOPICS)
        if quad:
            topics["vehicle"] = "hybrid_attitude.Vehicle"
        want = {leaf: math.ceil(rows / state_every) for leaf in topics}
        want.update({leaf: math.ceil(rows / scene_every) for leaf in SCENE_TOPICS})
        topics.update(SCENE_TOPICS)
        want["jump"] = m["jumps"]
        topics["jump"] = "hybrid_attitude.Jump"
        for leaf, schema_name in topics.items():
            topic = f"/{label}/{leaf}"
            expected_topics.add(topic)
            got = messages.get(topic, [])
            if len(got) != want[leaf]:
                fail(f"{topic}: {len(got)} messages, expected {want[leaf]}")
            channel_schema = {c.topic: summary.schemas[c.schema_id].name
                              for c in summary.channels.values()}.get(topic)
            if channel_schema != schema_name:
                fail(f"{topic}: schema {channel_schema}, expected {schema_name}")
            check_messages(topic, schema_name, got, summary, plant_hz, fail)
        jumps = [json.loads(msg.data) for _, msg in messages.get(f"/{label}/jump", [])]
        if [j["t"] for j in jumps] != m["jump_times_s"]:
            fail(f"/{label}/jump: times differ from the metrics' jump_times_s")
        for n, j in enumerate(jumps, start=1):
            if (j["j"], j["before"]["j"], j["after"]["j"]) != (n, n - 1, n):
                fail(f"/{label}/jump #{n}: hybrid time j = {j['j']}")
            if j["before"]["h"] != -j["after"]["h"] or abs(j["after"]["h"]) != 1:
                fail(f"/{label}/jump #{n}: h does not flip: {j['before']} -> {j['after']}")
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


def check_messages(topic, schema_name, got, summary, plant_hz, fail):
    schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
    fields = set(schemas[schema_name]["properties"])
    optional = OPTIONAL_FIELDS.get(schema_name, set())
    last = -1
    for n, (name, msg) in enumerate(got):
        data = json.loads(msg.data)
        keys = set(data)
        if not (fields - optional <= keys <= fields):
            fail(f"{topic} message {n}: fields {sorted(keys)} != schema {sorted(fields)}")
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
    first = {}  # topic -> first decoded message, across the logs
    for log in logs:
        with open(log, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
                first.setdefault(channel.topic, json.loads(message.data))
    problems = []
    for panel, topic, fields in layout_paths(layout):
        if topic not in first:
            problems.append(f"{layout_path}: {panel}: topic {topic} is in none of the logs")
            continue
        value = first[topic]
        for f in fields:
            if not isinstance(value, dict) or f not in value:
                problems.append(f"{layout_path}: {panel}: {topic}.{'.'.join(fields)} does not resolve")
                break
            value = value[f]
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("logs", nargs="+", type=Path)
    parser.add_argument("--hybrid", help="the hybrid binary, to rerun each stored scenario")
    parser.add_argument("--layout", help="a Foxglove layout whose paths must resolve in the logs")
    args = parser.parse_args()
    problems = []
    if args.layout:
        p = check_layout(args.layout, args.logs)
        problems += p
        print(f"{args.layout}: {'ok' if not p else f'{len(p)} problem(s)'}")
    for log in args.logs:
        p = check_log(log, args.hybrid)
        problems += p
        print(f"{log}: {'ok' if not p else f'{len(p)} problem(s)'}")
    for p in problems:
        print(p, file=sys.stderr)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
