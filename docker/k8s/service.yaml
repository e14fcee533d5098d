# Headless Service: DNS answers with every ready pod's address (no virtual IP), so that a gRPC
# client with round_robin opens one HTTP/2 connection per pod and spreads calls over all of them:
#   densik::Client client("dns:///densik-headless.<namespace>.svc.cluster.local:50051");
#   densik-loadtest --server dns:///densik-headless.default.svc.cluster.local:50051 ...
# A plain ClusterIP Service balances connections, not calls: one long-lived HTTP/2 connection
# carries every call of a client to one pod (docker/README.md, "Scaling").
apiVersion: v1
kind: Service
metadata:
  name: densik-headless
  labels:
    app.kubernetes.io/name: densik
spec:
  clusterIP: None
  # Only ready pods (health SERVING) are published; a draining pod leaves DNS at once.
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: densik
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    - name: metrics
      port: 9464
      targetPort: metrics
