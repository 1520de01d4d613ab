"""MAVProxy as a stock ground station against `sepiida fly`, driven through its console:
each command is typed once the previous one's answer has been printed. Run by
tests/sepiida/stock_clients.rs; exits non-zero when an answer does not come in time.

usage: mavproxy_session.py HOST:PORT PARAM_COUNT OUT_DIR
"""
import os
import queue
import shutil
import subprocess
import sys
import threading
import time

ADDR, COUNT, OUT = sys.argv[1], sys.argv[2], sys.argv[3]
exe = shutil.which("mavproxy.py")
if exe is None:
    print("mavproxy.py is not on PATH: pip install MAVProxy", file=sys.stderr)
    sys.exit(3)
proc = subprocess.Popen(
    [sys.executable, "-u", exe, f"--master=udpout:{ADDR}", "--source-system=255",
     "--nowait", "--default-modules=param,wp,log,ftp"],
    cwd=OUT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
    text=True, bufsize=1, env=dict(os.environ, PYTHONUNBUFFERED="1"))
lines = queue.Queue()
threading.Thread(target=lambda: [lines.put(l) for l in proc.stdout], daemon=True).start()
transcript = []


def expect(pattern, timeout):
    end = time.time() + timeout
    while time.time() < end:
        try:
            line = lines.get(timeout=0.1)
        except queue.Empty:
            continue
        transcript.append(line.rstrip())
        if pattern in line:
            return line.strip()
    proc.kill()
    print("\n".join(transcript), file=sys.stderr)
    print(f"FAIL: no `{pattern}` within {timeout} s", file=sys.stderr)
    sys.exit(1)


def send(cmd):
    proc.stdin.write(cmd + "\n")
    proc.stdin.flush()


expect("online system 1", 15)
send("param fetch")
print("OK", expect(f"Received {COUNT} parameters", 15))
send("param set PIT_KD 0.65")
time.sleep(1.0)
send("param fetch PIT_KD")
time.sleep(0.5)
send("param show PIT_KD")
print("OK", expect("0.649999", 10))
send("wp list")
print("OK", expect("Requesting 0 waypoints", 10))
send("log list")
print("OK", expect("Log 1 ", 10))
send("log download 1 log-1.bin")
print("OK", expect("Finished downloading", 60))
send("ftp list /logs")
print("OK", expect("flight-1.mcap", 10))
send("ftp get /logs/flight-1.mcap ftp-1.mcap")
wrote = expect("Wrote ", 60)
print("OK", wrote)
# MAVProxy prints "Wrote N bytes" before it closes the file: wait for the N bytes on disk.
n = int(wrote.split("Wrote ", 1)[1].split()[0])
end = time.time() + 10
path = os.path.join(OUT, "ftp-1.mcap")
while time.time() < end and os.path.getsize(path) != n:
    time.sleep(0.05)
proc.kill()
if os.path.getsize(path) != n:
    print(f"FAIL: {path} has {os.path.getsize(path)} bytes, MAVProxy wrote {n}", file=sys.stderr)
    sys.exit(1)
print("all checks passed")
