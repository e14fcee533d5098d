# densik-server replicas. Apply with `kubectl apply -f docker/k8s/` after pushing the image built
# from docker/Dockerfile (set `image:` below to where it lives).
#
# Sizing (measured on the paper-17 image, docker/README.md "Memory"): 39-41 MiB resident once
# SERVING and after a Solve load, 72-75 MiB at the peak (densities being built or read from the
# cache). The obstacle-map cache is bounded here to 64 MiB (--map-cache-bytes), and the largest
# message to 16 MiB, so that the limit below covers densities + maps + a message being parsed.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: densik
  labels:
    app.kubernetes.io/name: densik
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: densik
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: densik
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # More than preStop (3 s) + the server's drain deadline (--drain-seconds 10): SIGTERM drains
      # in-flight calls before the kubelet's SIGKILL.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: densik
          image: densik:0.1.0
          imagePullPolicy: IfNotPresent
          # The image's ENTRYPOINT listens on 0.0.0.0:50051 (gRPC) and 0.0.0.0:9464 (metrics)
          # with the density cache baked in; these flags add to it.
          args:
            - --threads=2
            - --drain-seconds=10
            - --map-cache-bytes=67108864
            - --max-message-bytes=16777216
            - --log-level=info
            # Mutual TLS (docs/SECURITY.md): the Secret densik-tls mounted below.
            # - --tls-cert=/etc/densik/tls/server.pem
            # - --tls-key=/etc/densik/tls/server.key
            # - --tls-client-ca=/etc/densik/tls/ca.pem
            # An arm of your own (docs/MANIPULATORS.md): a ConfigMap mounted as a volume.
            # - --manipulator-file=/etc/densik/arms/arm.yaml
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9464
          resources:
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 256Mi
          # Native gRPC probes (Kubernetes >= 1.24) on grpc.health.v1: SERVING only once the
          # densities are resident, NOT_SERVING as soon as a drain starts. They speak plaintext:
          # with TLS, replace each with an exec probe, e.g.
          #   exec:
          #     command: ["densik-cli", "--server", "127.0.0.1:50051", "--timeout", "2",
          #               "--tls-ca", "/etc/densik/tls/ca.pem",
          #               "--tls-cert", "/etc/densik/tls/probe.pem",
          #               "--tls-key", "/etc/densik/tls/probe.key", "health"]
          startupProbe:
            grpc:
              port: 50051
              service: densik.v1.InverseKinematics
            periodSeconds: 1
            # Loading the baked cache takes well under a second; rebuilding an invalid one a few
            # seconds on one core.
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
              service: densik.v1.InverseKinematics
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          lifecycle:
            # Endpoint removal reaches clients' DNS and kube-proxy a moment after SIGTERM would;
            # wait so that no new connection arrives at a draining server.
            preStop:
              exec:
                command: ["sleep", "3"]
          # Registered obstacle maps (PutObstacleMap) are written to <cache-dir>/maps, so that a
          # restarted server answers by map_id without a re-upload (docs/API.md, Obstacle maps).
          # The root filesystem is read-only: without a volume here maps stay in memory only.
          volumeMounts:
            - name: maps
              mountPath: /var/cache/densik/maps
            # - name: tls
            #   mountPath: /etc/densik/tls
            #   readOnly: true
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        # An emptyDir keeps the maps across restarts of the container (kill -9, OOM, liveness),
        # not across a replacement of the pod (a rolling update): for that, a volume that
        # outlives the pod, either one per replica (a StatefulSet's volumeClaimTemplates) or one
        # shared by all (a ReadWriteMany claim; files are content-addressed and written
        # atomically, so replicas may share them), writable by uid 10001 (`fsGroup: 10001`):
        #   persistentVolumeClaim:
        #     claimName: densik-maps
        # Bounded by --map-disk-bytes (default 1 GiB).
        - name: maps
          emptyDir:
            sizeLimit: 1Gi
        # The Secret with the certificates (kubectl create secret generic densik-tls ...),
        # readable by the container's user through the pod's fsGroup (add `fsGroup: 10001`
        # above):
        # - name: tls
        #   secret:
        #     secretName: densik-tls
        #     defaultMode: 0440
