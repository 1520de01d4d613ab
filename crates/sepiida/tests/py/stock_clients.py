"""pymavlink as a stock ground station against `sepiida fly`: parameter list and set, the
mission list, the flight logs over the LOG_* protocol and over MAVLink FTP (pymavlink's own
mavftp). Run by tests/sepiida/stock_clients.rs; exits non-zero on the first wrong answer.

usage: stock_clients.py HOST:PORT PARAM_COUNT OUT_DIR
"""
import logging
import os
import sys
import time

os.environ["MAVLINK20"] = "1"
try:
    from pymavlink import mavftp, mavutil
except ImportError as e:
    print(f"pymavlink is not installed ({e}): pip install pymavlink", file=sys.stderr)
    sys.exit(3)

ADDR, COUNT, OUT = sys.argv[1], int(sys.argv[2]), sys.argv[3]
m = mavutil.mavlink_connection(f"udpout:{ADDR}", source_system=255, source_component=190)
mav = mavutil.mavlink
texts = []
last_hb = 0.0


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def heartbeat():
    global last_hb
    if time.time() - last_hb >= 1.0:
        m.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        last_hb = time.time()


def wait(kinds, cond=lambda msg: True, timeout=5.0):
    end = time.time() + timeout
    kinds = [kinds] if isinstance(kinds, str) else kinds
    while time.time() < end:
        heartbeat()
        msg = m.recv_match(type=kinds + ["STATUSTEXT"], blocking=True, timeout=0.1)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
            if "STATUSTEXT" not in kinds:
                continue
        if cond(msg):
            return msg
    return None


hb = wait("HEARTBEAT", lambda h: h.get_srcSystem() == 1)
if hb is None:
    fail("no HEARTBEAT from the vehicle")
ts, tc = 1, 1

# Parameters: the whole list, then a set.
m.mav.param_request_list_send(ts, tc)
seen = {}
end = time.time() + 10
while time.time() < end and len(seen) < COUNT:
    p = wait("PARAM_VALUE", timeout=1.0)
    if p is None:
        for i in range(COUNT):
            if i not in seen:
                m.mav.param_request_read_send(ts, tc, b"", i)
        continue
    seen[p.param_index] = p.param_id
if len(seen) != COUNT:
    fail(f"listed {len(seen)} of {COUNT} parameters")
print(f"OK param list: {COUNT} parameters")
m.mav.param_set_send(ts, tc, b"PIT_KD", 0.7, mav.MAV_PARAM_TYPE_REAL32)
p = wait("PARAM_VALUE", lambda p: p.param_id == "PIT_KD")
if p is None or abs(p.param_value - 0.7) > 1e-6:
    fail(f"PIT_KD set: {p}")
print("OK param set: PIT_KD = 0.7")

# The mission list: an answer, and where the mission is.
m.mav.mission_request_list_send(ts, tc, mav.MAV_MISSION_TYPE_MISSION)
c = wait("MISSION_COUNT")
if c is None:
    fail("no MISSION_COUNT")
wait("STATUSTEXT", lambda t: "mission.toml" in t.text, timeout=1.0)
if not any("mission.toml" in t for t in texts):
    fail(f"no STATUSTEXT about /mission.toml: {texts}")
print(f"OK wp list: count {c.count}, {[t for t in texts if 'mission.toml' in t][0]}")

# Logs over LOG_*: list, then download the first.
m.mav.log_request_list_send(ts, tc, 0, 0xFFFF)
entries = {}
while True:
    e = wait("LOG_ENTRY", timeout=1.0)
    if e is None:
        break
    entries[e.id] = e
    if len(entries) == e.num_logs:
        break
if 1 not in entries:
    fail(f"no log 1 listed: {entries}")
size = entries[1].size
print(f"OK log list: {len(entries)} logs, log 1 has {size} bytes")
m.mav.log_request_data_send(ts, tc, 1, 0, 0xFFFFFFFF)
data = bytearray()
end = time.time() + 30
while time.time() < end:
    d = wait("LOG_DATA", lambda d: d.id == 1, timeout=1.0)
    if d is None:
        fail(f"LOG_DATA stopped at {len(data)} of {size} bytes")
    if d.ofs != len(data):
        fail(f"LOG_DATA at {d.ofs}, expected {len(data)}")
    data += bytes(d.data[: d.count])
    if d.count < 90:
        break
m.mav.log_request_end_send(ts, tc)
if len(data) != size:
    fail(f"log download: {len(data)} bytes, LOG_ENTRY said {size}")
with open(os.path.join(OUT, "log-1.bin"), "wb") as f:
    f.write(data)
print(f"OK log download: {len(data)} bytes")

# MAVLink FTP with pymavlink's mavftp: list and get (BurstReadFile).
logging.basicConfig(level=logging.WARNING)
ftp = mavftp.MAVFTP(m, ts, tc)
r = ftp.cmd_list(["/logs"])
if r.error_code != 0:
    fail(f"ftp list: {r.operation_name} error {r.error_code}")
names = [e.name for e in ftp.list_result if not e.is_dir]
if "flight-1.mcap" not in names:
    fail(f"ftp list /logs: {names}")
print(f"OK ftp list: {names}")
local = os.path.join(OUT, "ftp-1.mcap")
ftp.cmd_get(["/logs/flight-1.mcap", local])
r = ftp.process_ftp_reply("OpenFileRO", timeout=30)
if r.error_code != 0:
    fail(f"ftp get: {r.operation_name} error {r.error_code}")
got = os.path.getsize(local)
print(f"OK ftp get: {got} bytes")
print("all checks passed")
