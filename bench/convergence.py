#!/usr/bin/env python3
"""Cluster convergence (issue 15): how long after an upload through nginx every replica serves it.

  bench/convergence.py [--uploads 20] [--build build] [--poll SECONDS] [--out FILE]

Starts docker/local-cluster.sh (3 motexd over one library, nginx in front) in a temp state
dir, then PUTs --uploads textures through nginx, alternating two versions of one id (each
upload replaces the other version), and after each PUT has been answered polls every replica
directly (keep-alive connections, round robin, ~2 ms apart) until GET /v1/textures/ID reports
the uploaded version. One sample = from the PUT's answer to the last replica serving it.
Prints the median and max per replica and over the slowest replica of each upload, as a
Markdown table. --poll S runs the replicas with --library-watch off --library-poll S
(the network-filesystem path). Needs nginx, curl (local-cluster.sh) and a Release build.
"""
import argparse
import http.client
import json
import os
import random
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_block():
    for _ in range(200):
        p = random.randint(20000, 50000)
        ok = True
        for q in range(p, p + 4):
            s = socket.socket()
            try:
                s.bind(("127.0.0.1", q))
            except OSError:
                ok = False
            finally:
                s.close()
        if ok:
            return p
    sys.exit("convergence: no four free ports")


def run(cmd, env=None, **kw):
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"convergence: {' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
    return r.stdout


def build_version(motex, tmp, frames):
    objs = os.path.join(tmp, f"flag{frames}")
    out = os.path.join(tmp, f"flag{frames}.mtex")
    run([motex, "demo", "flag", "--frames", str(frames), "-o", objs])
    run([motex, "build", objs, "-o", out])
    with open(out, "rb") as f:
        return f.read()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--uploads", type=int, default=20)
    ap.add_argument("--build", default="build")
    ap.add_argument("--poll", type=float, default=0)
    ap.add_argument("--out", default="")
    a = ap.parse_args()
    motexd = os.path.join(ROOT, a.build, "server", "motexd")
    motex = os.path.join(ROOT, a.build, "cli", "motex")
    for b in (motexd, motex):
        if not os.access(b, os.X_OK):
            sys.exit(f"convergence: build {b} first")

    tmp = tempfile.mkdtemp(prefix="motex-convergence.")
    state, lib = os.path.join(tmp, "state"), os.path.join(tmp, "library")
    os.makedirs(lib)
    versions = [build_version(motex, tmp, 40), build_version(motex, tmp, 44)]
    for name in ("flag", "tree"):   # the ids --demo would build
        with open(os.path.join(lib, name + ".mtex"), "wb") as f:
            f.write(versions[0])
    env = dict(os.environ, MOTEX_CLUSTER_DIR=state)
    if a.poll > 0:
        env.update(MOTEXD_LIBRARY_WATCH="off", MOTEXD_LIBRARY_POLL=str(a.poll))
    script = os.path.join(ROOT, "docker", "local-cluster.sh")
    port = free_block()
    run(["bash", script, "start", "--port", str(port), "--library", lib, "--motexd", motexd], env=env)
    try:
        token = open(os.path.join(state, "token")).read().strip()
        replicas = [http.client.HTTPConnection("127.0.0.1", port + i, timeout=10) for i in (1, 2, 3)]
        per_replica = [[], [], []]
        slowest = []
        for n in range(a.uploads):
            lb = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            lb.request("PUT", "/v1/textures/conv", body=versions[n % 2],
                       headers={"Authorization": "Bearer " + token, "Content-Type": "application/octet-stream"})
            r = lb.getresponse()
            body = r.read()
            t0 = time.monotonic()
            if r.status not in (200, 201):
                sys.exit(f"convergence: PUT answered {r.status}: {body!r}")
            version = json.loads(body)["version"]
            lb.close()
            done = [None, None, None]
            while None in done:
                if time.monotonic() - t0 > 30:
                    sys.exit(f"convergence: upload {n} not served by every replica after 30 s: {done}")
                for i, c in enumerate(replicas):
                    if done[i] is not None:
                        continue
                    c.request("GET", "/v1/textures/conv")
                    rr = c.getresponse()
                    b = rr.read()
                    if rr.status == 200 and json.loads(b)["version"] == version:
                        done[i] = time.monotonic() - t0
                time.sleep(0.002)
            for i in range(3):
                per_replica[i].append(done[i])
            slowest.append(max(done))
            time.sleep(0.2)   # uploads apart: each one measured on its own
        ms = lambda v: f"{v * 1000:.0f}"
        mode = f"polling every {a.poll:g} s (--library-watch off)" if a.poll > 0 else "inotify"
        lines = [f"Convergence over {a.uploads} uploads through nginx, {mode}: ms from the PUT's answer "
                 "until the replica serves the uploaded version", "",
                 "| replica | median ms | max ms |", "|---|---|---|"]
        for i in range(3):
            lines.append(f"| motexd{i + 1} | {ms(statistics.median(per_replica[i]))} | {ms(max(per_replica[i]))} |")
        lines.append(f"| **every replica** (slowest per upload) | **{ms(statistics.median(slowest))}** | "
                     f"**{ms(max(slowest))}** |")
        text = "\n".join(lines) + "\n"
        print(text)
        if a.out:
            with open(a.out, "w") as f:
                f.write(text)
    finally:
        subprocess.run(["bash", script, "stop"], env=env, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
