#!/usr/bin/env bash
# Makes the two secrets kustomization.yaml's secretGenerator turns into Kubernetes Secrets:
#   secrets/token       the bearer token of motexd's write endpoints (uploads, deletes, reload)
#   secrets/cursor_key  the key that MACs cursors, the same on every replica (resume anywhere)
# Random 32 bytes each (hex); existing files are kept (rotating the cursor key invalidates every
# cursor in circulation). Then: kubectl apply -k docker/k8s
set -euo pipefail
cd "$(dirname "$0")/secrets"
umask 077
for f in token cursor_key; do
    if [[ -s $f ]]; then echo "kept secrets/$f"; else openssl rand -hex 32 >"$f"; echo "made secrets/$f"; fi
done
