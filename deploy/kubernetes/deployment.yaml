# kinserve: stateless apart from its model cache, so it scales horizontally. Every pod
# loads the same robots at start-up (the image's bundled ones + the ConfigMap
# kinserve-extra-robots), so any pod answers any request. Robots uploaded at run time
# (POST /v1/robots, Robots.Upload) are written to the shared store (redis.yaml,
# KINSERVE_SHARED_STORE) before they are answered and reach every pod from there
# (docs/model-store.md); set KINSERVE_ADMIN_TOKEN (from a Secret) to keep uploads to
# the operators.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: kinserve
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
spec:
  # The HorizontalPodAutoscaler (hpa.yaml) owns the replica count from then on;
  # this is the count before it acts (and never below its minReplicas: 2).
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: kinserve
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: kinserve
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # Graceful termination, in order (the countdown includes the preStop hook):
      #  1. the pod is marked Terminating: the endpoints controller removes it from
      #     both Services, but kube-proxy, DNS caches and gRPC clients learn that over
      #     a few seconds, so requests keep arriving;
      #  2. preStop sleeps 5 s, serving them normally;
      #  3. SIGTERM (the image's STOPSIGNAL): kinserve turns readiness false (HTTP
      #     /readyz 503, gRPC health NOT_SERVING), refuses new work (503 /
      #     UNAVAILABLE), sends GOAWAY on every gRPC connection so clients move to
      #     the other pods, and lets work in flight finish for up to
      #     KINSERVE_SHUTDOWN_GRACE_MS = 15 s (longer than a request may compute:
      #     KINSERVE_REQUEST_TIMEOUT_MS = 10 s), then exits 0;
      #  4. SIGKILL only at terminationGracePeriodSeconds = 30 s >= 5 + 15 + margin.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      # Spread the replicas over nodes and zones, so that one node's loss (or a
      # drain, bounded by the PodDisruptionBudget) leaves capacity.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: kinserve
              app.kubernetes.io/component: server
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: kinserve
              app.kubernetes.io/component: server
      containers:
        - name: kinserve
          # Built from the repository's Dockerfile (`docker build -t kinserve:0.1.0 .`);
          # kustomization.yaml's `images:` points it at your registry.
          image: kinserve:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            # Bind every interface of the pod (the default 127.0.0.1 would be
            # unreachable from the Services and the kubelet's probes).
            - name: KINSERVE_HTTP_ADDR
              value: "0.0.0.0:8080"
            - name: KINSERVE_GRPC_ADDR
              value: "0.0.0.0:50051"
            - name: KINSERVE_ROBOTS_DIR
              value: /opt/kinserve/robots
            # The ConfigMap volume below: its robots are loaded after the bundled
            # ones, count as bundled (no client can delete or replace them) and must
            # not reuse a bundled name with different content (the pod then fails to
            # start, naming the file).
            - name: KINSERVE_EXTRA_ROBOTS_DIRS
              value: /etc/kinserve/robots
            # Uploaded robots: shared by every pod through the Redis of redis.yaml
            # (a pod starting while it is down serves the bundled robots, answers
            # uploads with 503 and catches up when it answers).
            - name: KINSERVE_SHARED_STORE
              value: redis://kinserve-redis:6379/0
            # One CPU worker per CPU of the limit: the batch pool then matches what
            # the pod may use (no oversubscription, no CFS throttling surprises).
            - name: KINSERVE_THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: kinserve
                  resource: limits.cpu
                  divisor: "1"
            # As many async I/O threads: sized from the limit, not from the node's
            # cores (a large node would otherwise get a thread per node core).
            - name: KINSERVE_IO_THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: kinserve
                  resource: limits.cpu
                  divisor: "1"
            # Two CPU workers are saturated by a handful of batches: shed the rest
            # early (503 / RESOURCE_EXHAUSTED, retried on another pod) instead of
            # queueing them here.
            - name: KINSERVE_MAX_IN_FLIGHT
              value: "16"
            # Memory follows the batches in flight, above all over HTTP/JSON: 16
            # concurrent HTTP `compute` requests of 10000 panda configurations peak
            # at 692 MB RSS (mimalloc, which gives it back once idle: 63 MB 11 s
            # later), 942 MB with batches of 20000. At most 10000 configurations per
            # request (split larger batches: per-request overhead is negligible from
            # ~1000 up) and 16 MiB bodies keep the worst case inside the 1 GiB limit.
            - name: KINSERVE_MAX_BATCH
              value: "10000"
            - name: KINSERVE_MAX_BODY_BYTES
              value: "16777216"
            - name: KINSERVE_MAX_GRPC_MESSAGE_BYTES
              value: "16777216"
            - name: KINSERVE_REQUEST_TIMEOUT_MS
              value: "10000"
            - name: KINSERVE_SHUTDOWN_GRACE_MS
              value: "15000"
            # HTTP/2 pins a gRPC client to the pods it connected to. Closing each
            # connection gracefully (GOAWAY) after 2 min makes clients reconnect and
            # re-resolve the headless Service, so pods added by a scale-up get their
            # share within ~2 min; the cost is one reconnection per client and pod
            # every 2 min. Calls and streams in flight finish on the old connection.
            - name: KINSERVE_GRPC_MAX_CONNECTION_AGE_MS
              value: "120000"
            - name: KINSERVE_LOG
              value: info
          resources:
            # requests = limits: Guaranteed QoS, so the CPU workers are not throttled
            # below what the HPA measures against (and can get exclusive cores with the
            # static CPU manager policy).
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 1Gi
          # Native gRPC probe (grpc.health.v1, Kubernetes >= 1.27): NOT_SERVING while
          # starting and from SIGTERM on.
          readinessProbe:
            grpc:
              port: 50051
              service: kinserve.v1.Kinematics
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          # Liveness over HTTP: /healthz answers 200 as long as the process serves,
          # also while draining (a draining pod must not be restarted).
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 1
            failureThreshold: 30
          lifecycle:
            preStop:
              # The kubelet's own sleep (Kubernetes >= 1.30): the image needs no shell.
              sleep:
                seconds: 5
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: extra-robots
              mountPath: /etc/kinserve/robots
              readOnly: true
      volumes:
        - name: extra-robots
          configMap:
            name: kinserve-extra-robots
