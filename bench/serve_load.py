#!/usr/bin/env python3
"""A bounded load test of `sandslider serve` on loopback (docs/viewer.md, "Load").

Starts `sandslider serve RECORDING --port 0` (loopback only), then CLIENTS threads each make
REQUESTS frame requests (/api/frame/N.png, frames in turn, two layer sets and two sizes) over one
keep-alive connection; reports the p50 / p95 / max latency of a frame and the server's resident
memory (VmRSS, VmHWM) after start-up, after a warm-up, after the load and after a second round of
the same load: a leak shows as RSS that keeps growing from round to round. Everything goes to
127.0.0.1, the count of requests is fixed and the whole test stops after --timeout seconds.

  python3 bench/serve_load.py --binary build/sandslider [--recording R] [--clients 4] [--requests 200]
"""
import argparse, http.client, json, os, re, signal, statistics, subprocess, sys, threading, time

HERE = os.path.dirname(os.path.abspath(__file__))


def rss_kb(pid):
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            k, _, v = line.partition(":")
            if k in ("VmRSS", "VmHWM"):
                out[k] = int(v.split()[0])
    return out


def load(port, clients, requests, frames, deadline):
    lat, errors = [], []
    lock = threading.Lock()
    variants = ["layers=grains,slider,forces,overlay&size=640x360",
                "layers=grains,slider,speed,forces&size=960x540"]

    def client(c):
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        mine = []
        for i in range(requests):
            if time.monotonic() > deadline:
                errors.append("deadline")
                break
            k = (c * 7 + i) % frames
            url = f"/api/frame/{k}.png?{variants[(c + i) % 2]}"
            t0 = time.perf_counter()
            try:
                conn.request("GET", url)
                r = conn.getresponse()
                body = r.read()
                if r.status != 200 or body[1:4] != b"PNG":
                    errors.append(f"{url}: HTTP {r.status}")
            except Exception as e:  # a dropped connection: count it, reconnect
                errors.append(f"{url}: {e}")
                conn.close()
                conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            mine.append(time.perf_counter() - t0)
        conn.close()
        with lock:
            lat.extend(mine)

    th = [threading.Thread(target=client, args=(c,)) for c in range(clients)]
    t0 = time.perf_counter()
    for t in th:
        t.start()
    for t in th:
        t.join()
    return lat, errors, time.perf_counter() - t0


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(round(p / 100.0 * (len(v) - 1))))] if v else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(HERE, "..", "build", "sandslider"))
    ap.add_argument("--recording", default=os.path.join(HERE, "..", "tests", "golden", "small", "recording.ssrec"))
    ap.add_argument("--clients", type=int, default=4)
    ap.add_argument("--requests", type=int, default=200)
    ap.add_argument("--timeout", type=float, default=600)
    a = ap.parse_args()
    if not (1 <= a.clients <= 16 and 1 <= a.requests <= 2000):
        sys.exit("serve_load: --clients 1..16 and --requests 1..2000 (the test stays bounded)")
    deadline = time.monotonic() + a.timeout
    srv = subprocess.Popen([a.binary, "serve", a.recording, "--port", "0", "--host", "127.0.0.1", "-q"],
                           stdout=subprocess.PIPE, text=True)
    try:
        m = re.search(r"127\.0\.0\.1:(\d+)/", srv.stdout.readline())
        if not m:
            sys.exit("serve_load: the server did not start")
        port = int(m.group(1))
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        conn.request("GET", "/api/info")
        info = json.loads(conn.getresponse().read())
        frames = info["frames"]
        mem = {"start": rss_kb(srv.pid)}
        conn.request("GET", "/api/frame/0.png?size=960x540")
        conn.getresponse().read()
        conn.close()
        mem["warm"] = rss_kb(srv.pid)
        rounds = []
        for r in (1, 2):
            lat, errors, wall = load(port, a.clients, a.requests, frames, deadline)
            mem[f"after round {r}"] = rss_kb(srv.pid)
            rounds.append((lat, errors, wall))
        srv.send_signal(signal.SIGINT)
        code = srv.wait(timeout=30)
    finally:
        if srv.poll() is None:
            srv.kill()
            srv.wait()
    print(f"serve load: {a.clients} clients x {a.requests} frame requests, {frames}-frame recording "
          f"{os.path.relpath(a.recording)}, sizes 640x360 and 960x540, on 127.0.0.1")
    for r, (lat, errors, wall) in enumerate(rounds, 1):
        ms = [x * 1e3 for x in lat]
        print(f"  round {r}: {len(ms)} requests in {wall:.1f} s ({len(ms) / wall:.1f}/s), "
              f"latency p50 {pct(ms, 50):.1f} ms, p95 {pct(ms, 95):.1f} ms, max {max(ms):.1f} ms; "
              f"{len(errors)} errors" + (f" (first: {errors[0]})" if errors else ""))
    for k, v in mem.items():
        print(f"  memory {k:>14}: RSS {v['VmRSS'] / 1024:.1f} MiB (peak {v['VmHWM'] / 1024:.1f} MiB)")
    print(f"  server exit code after Ctrl-C: {code}")
    ok = code == 0 and not any(e for _, e, _ in rounds)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
