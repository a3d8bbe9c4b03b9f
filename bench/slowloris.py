#!/usr/bin/env python3
"""Slowloris against motexd: opens --conns connections that drip a request head one byte every
200 ms (exactly --threads of them fills the pool), then times GET /healthz on a fresh connection,
several times. Usage: bench/slowloris.py --motexd build/server/motexd --library DIR [--threads 64]"""
import argparse, os, socket, subprocess, sys, tempfile, threading, time

ap = argparse.ArgumentParser()
ap.add_argument("--motexd", default="build/server/motexd")
ap.add_argument("--library", required=True)
ap.add_argument("--threads", type=int, default=64)
ap.add_argument("--conns", type=int, default=0, help="slow connections (default: --threads)")
ap.add_argument("--probes", type=int, default=5)
a = ap.parse_args()
conns = a.conns or a.threads
port_file = tempfile.mktemp()
d = subprocess.Popen([a.motexd, "--library", a.library, "--port", "0", "--port-file", port_file,
                      "--threads", str(a.threads)], stderr=subprocess.DEVNULL)
try:
    while not (os.path.exists(port_file) and open(port_file).read().strip()):
        time.sleep(0.05)
    port = int(open(port_file).read())
    time.sleep(0.3)
    slow, stop = [], False
    for _ in range(conns):
        s = socket.create_connection(("127.0.0.1", port))
        s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ")
        slow.append(s)

    def drip():
        while not stop:
            for s in list(slow):
                try:
                    s.sendall(b"a")
                except OSError:   # closed by motexd: reconnect, as an attacker would
                    slow.remove(s)
                    try:
                        n = socket.create_connection(("127.0.0.1", port))
                        n.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ")
                        slow.append(n)
                    except OSError:
                        pass
            time.sleep(0.2)

    t = threading.Thread(target=drip, daemon=True)
    t.start()
    time.sleep(1.0)
    print("| probe | /healthz status | seconds |")
    print("|---|---|---|")
    for i in range(a.probes):
        t0 = time.time()
        try:
            c = socket.create_connection(("127.0.0.1", port), timeout=30)
            c.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            data = c.recv(4096)
            status = data.split(b" ")[1].decode() if data else "closed"
        except OSError as e:
            status = "error: " + str(e)
        print(f"| {i} | {status} | {time.time() - t0:.2f} |")
        time.sleep(0.5)
    stop = True
finally:
    d.terminate()
    d.wait()
    os.unlink(port_file)
