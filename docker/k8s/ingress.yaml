# ingress-nginx (https://kubernetes.github.io/ingress-nginx) in front of the replicas, with the
# settings docker/nginx.conf explains: no buffering either way (live streams are paced, uploads
# stream through), hour-long timeouts (a live stream is one response that never ends), uploads
# up to motexd's --max-upload-bytes. Two objects because annotations apply per Ingress:
#   motexd           everything, balanced per connection (the library and job state are shared:
#                    any replica serves any texture and answers any /v1/jobs/ID);
#   motexd-sessions  /v1/sessions, hashed on the client address: a session lives in one
#                    replica's memory. (Service sessionAffinity does nothing here: the ingress
#                    controller talks to the pods directly.) Behind a cloud load balancer, enable
#                    the controller's use-forwarded-headers / PROXY protocol so $remote_addr is the
#                    client's, or every client hashes to one replica.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: motexd
  labels: { app.kubernetes.io/name: motexd }
  annotations:
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    nginx.ingress.kubernetes.io/proxy-request-buffering: "off"
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-connect-timeout: "2"
    nginx.ingress.kubernetes.io/proxy-body-size: "512m"
    nginx.ingress.kubernetes.io/proxy-http-version: "1.1"
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout http_502 http_503 http_504"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
spec:
  ingressClassName: nginx
  rules:
    - host: motex.example.com           # your host; add a tls: block with its certificate
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service: { name: motexd, port: { name: http } }
---
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: motexd-sessions
  labels: { app.kubernetes.io/name: motexd }
  annotations:
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    nginx.ingress.kubernetes.io/proxy-request-buffering: "off"
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-connect-timeout: "2"
    nginx.ingress.kubernetes.io/proxy-body-size: "512m"
    nginx.ingress.kubernetes.io/proxy-http-version: "1.1"
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout http_502 http_503 http_504"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
    nginx.ingress.kubernetes.io/upstream-hash-by: "$remote_addr"
spec:
  ingressClassName: nginx
  rules:
    - host: motex.example.com
      http:
        paths:
          - path: /v1/sessions
            pathType: Prefix
            backend:
              service: { name: motexd, port: { name: http } }
