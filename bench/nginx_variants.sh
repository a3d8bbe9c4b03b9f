#!/usr/bin/env bash
# nginx_variants.sh FILE: nginx's CPU per request serving FILE to one wrk connection for 4 s, in
# eight configurations: sendfile on/off x tcp_nopush on/off x the file on the root filesystem or
# on tmpfs (/dev/shm). One worker process, measured with `perf stat -e task-clock`. A yardstick
# for motexd's own CPU per request (BENCHMARKS.md "Keep-alive wait"). Needs nginx, wrk, perf.
set -euo pipefail
src=$1
for where in ext4 tmpfs; do
 for sf in on off; do
  for np in on off; do
   t=$(mktemp -d /tmp/ngv.XXXX); mkdir -p $t/logs
   if [[ $where == tmpfs ]]; then www=$(mktemp -d /dev/shm/ngv.XXXX); else www=$t/www; mkdir -p $www; fi
   cp $src $www/f.bin
   port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
   cat > $t/nginx.conf <<C
user root; worker_processes 1; pid $t/nginx.pid; error_log $t/logs/error.log warn;
events { worker_connections 8192; }
http { access_log off; sendfile $sf; tcp_nopush $np; tcp_nodelay on; keepalive_requests 1000000;
  client_body_temp_path $t/cb; proxy_temp_path $t/p; fastcgi_temp_path $t/f; uwsgi_temp_path $t/u; scgi_temp_path $t/s;
  server { listen 127.0.0.1:$port; location = /f.bin { root $www; } } }
C
   /usr/sbin/nginx -p $t -c $t/nginx.conf -g 'daemon off;' & np_pid=$!
   sleep 0.5
   wpid=$(pgrep -P $np_pid | head -1)
   curl -s http://127.0.0.1:$port/f.bin -o /dev/null
   perf stat -e task-clock -p $wpid -o $t/perf -- sleep 4 & sp=$!
   out=$(wrk -t1 -c1 -d4s http://127.0.0.1:$port/f.bin 2>&1)
   wait $sp || true
   req=$(echo "$out" | awk '/requests in/ {print $1}')
   ms=$(awk '/task-clock/ {gsub(",","",$1); print $1}' $t/perf)
   python3 -c "print(f'$where sendfile=$sf nopush=$np req=$req cpu_us/req={$ms/$req*1e3:.0f}')"
   kill $np_pid; wait $np_pid 2>/dev/null || true; rm -rf $t; [[ $where == tmpfs ]] && rm -rf $www
  done
 done
done
