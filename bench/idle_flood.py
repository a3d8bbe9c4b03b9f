#!/usr/bin/env python3
"""Idle connections against motexd (issue 14): for each K, opens K TCP connections that send
nothing, waits 3 s (under the 5 s idle timeout), times GET /healthz on a fresh connection and
counts how many of the K motexd has closed. One motexd over the demo library for the whole run.
Usage: bench/idle_flood.py [--motexd build/server/motexd] [--counts 500,1000,2000,5000,10000]
       [-- extra motexd flags]"""
import argparse, os, select, shutil, socket, subprocess, sys, tempfile, time

ap = argparse.ArgumentParser()
ap.add_argument("--motexd", default="build/server/motexd")
ap.add_argument("--counts", default="500,1000,2000,5000,10000")
ap.add_argument("extra", nargs="*")
a = ap.parse_args()
tmp = tempfile.mkdtemp(prefix="motex-idle.")
os.makedirs(f"{tmp}/lib")
d = subprocess.Popen([a.motexd, "--library", f"{tmp}/lib", "--demo", "--host", "127.0.0.1", "--port", "0",
                      "--port-file", f"{tmp}/port", *a.extra], stderr=subprocess.DEVNULL)
try:
    while not (os.path.exists(f"{tmp}/port") and open(f"{tmp}/port").read().strip()):
        if d.poll() is not None:
            sys.exit("idle_flood: motexd exited at start")
        time.sleep(0.05)
    port = int(open(f"{tmp}/port").read())
    time.sleep(1)
    print("| idle connections | /healthz | ms | closed by motexd |\n|---:|---:|---:|---:|")
    for k in map(int, a.counts.split(",")):
        conns = [socket.create_connection(("127.0.0.1", port)) for _ in range(k)]
        time.sleep(3)
        t = time.time()
        h = socket.create_connection(("127.0.0.1", port))
        h.settimeout(30)
        h.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        try:
            status = h.recv(4096).split(b" ")[1].decode()
        except Exception:
            status = "none"
        ms = (time.time() - t) * 1000
        closed = 0
        for s in conns:
            p = select.poll()
            p.register(s, select.POLLIN)
            if p.poll(0):
                try:
                    closed += s.recv(1, socket.MSG_PEEK) == b""
                except OSError:
                    closed += 1
        print(f"| {k} | {status} | {ms:.1f} | {closed} |", flush=True)
        for s in conns + [h]:
            s.close()
        time.sleep(2)
finally:
    d.terminate()
    d.wait()
    shutil.rmtree(tmp, ignore_errors=True)
