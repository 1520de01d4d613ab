#!/usr/bin/env python3
"""Open Sepiida flight logs with the pip `mcap` package's default reader.

usage: mcap_reader_check.py FINISHED RECOVERED KILLED

FINISHED and RECOVERED (the output of `sepiida log recover KILLED`) must open with
`mcap.reader.make_reader` (a seeking reader that starts from the summary), give every
message, and carry a JSON Schema on every channel that is a valid schema and that the
channel's messages (the first 300 of each, and every event) conform to. KILLED, a log left by
a killed writer, is read with the streaming reader; the recovered file must hold exactly its
messages. Exits non-zero, saying why, on the first failure.
"""
import json
import sys

import jsonschema
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Message

CHECKED_PER_CHANNEL = 300


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


def read_with_default_reader(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            fail(f"{path}: no summary")
        messages = [(c.topic, m.sequence, m.log_time, m.data) for _, c, m in reader.iter_messages()]
        if summary.statistics.message_count != len(messages):
            fail(f"{path}: statistics say {summary.statistics.message_count}, read {len(messages)}")
        channels = {c.id: c for c in summary.channels.values()}
        schemas = summary.schemas
        validators = {}
        for cid, c in channels.items():
            if c.schema_id not in schemas:
                fail(f"{path}: channel {c.topic} has no schema")
            s = schemas[c.schema_id]
            if s.encoding != "jsonschema":
                fail(f"{path}: schema {s.name} is {s.encoding!r}, not jsonschema")
            schema = json.loads(s.data)
            if schema.get("type") != "object" or not schema.get("properties"):
                fail(f"{path}: schema {s.name} of {c.topic} is not an object with properties")
            cls = jsonschema.validators.validator_for(schema)
            cls.check_schema(schema)
            validators[c.topic] = (s.name, cls(schema), schema)
        checked = {}
        for topic, seq, _, data in messages:
            n = checked.get(topic, 0)
            if n >= CHECKED_PER_CHANNEL and topic != "event":
                continue
            checked[topic] = n + 1
            name, v, _ = validators[topic]
            errors = sorted(v.iter_errors(json.loads(data)), key=str)
            if errors:
                fail(f"{path}: {topic} message {seq} does not follow {name}: {errors[0].message}")
        print(
            f"{path}: {type(reader).__name__} read {len(messages)} messages, "
            f"{len(schemas)} schemas ({', '.join(sorted(s.name for s in schemas.values()))}), "
            f"checked {sum(checked.values())} messages against them"
        )
        return messages


def read_stream(path):
    """Messages of every whole record, up to where the killed writer's file ends."""
    out = []
    with open(path, "rb") as f:
        records = iter(StreamReader(f, skip_magic=False).records)
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as e:  # noqa: BLE001 - the torn last chunk ends the stream
                print(f"{path}: the streaming reader stops at the torn end ({type(e).__name__})")
                break
            if isinstance(record, Message):
                out.append((record.channel_id, record.sequence, record.log_time, record.data))
    return out


def main():
    if len(sys.argv) != 4:
        fail(__doc__)
    finished, recovered, killed = sys.argv[1:]
    read_with_default_reader(finished)
    rec = read_with_default_reader(recovered)
    # The killed original is what the default reader cannot open.
    try:
        with open(killed, "rb") as f:
            r = make_reader(f)
            list(r.iter_messages())
        print(f"{killed}: note: the default reader opened the killed log too")
    except Exception as e:  # noqa: BLE001 - any failure is the point being shown
        print(f"{killed}: default reader fails as expected ({type(e).__name__})")
    streamed = read_stream(killed)
    if not streamed:
        fail(f"{killed}: the streaming reader found no messages")
    if [(s, t, d) for _, s, t, d in streamed] != [(s, t, d) for _, s, t, d in rec]:
        fail(f"{recovered}: {len(rec)} messages, the killed log streams {len(streamed)}")
    print(f"{recovered}: the same {len(rec)} messages as the killed log streams")
    print("ok")


if __name__ == "__main__":
    main()
