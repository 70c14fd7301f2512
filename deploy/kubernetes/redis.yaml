# The shared store of uploaded robots (kinserve --shared-store, docs/model-store.md):
# one Redis with its data on a PersistentVolumeClaim, append-only file fsynced on every
# write (appendfsync always: a change a kinserve pod acknowledged survives a crash of
# Redis or of its node). Every kinserve pod writes an upload here before answering it
# and learns the other pods' changes from it (pub/sub, plus a poll each second).
# While it is down the kinserve pods stay Ready and compute on the robots they hold;
# uploads and deletions answer 503 store_unavailable until it is back.
# One replica: kinserve needs one primary; for a managed or replicated Redis, delete
# this file from kustomization.yaml and point KINSERVE_SHARED_STORE (deployment.yaml)
# at it, from a Secret when it has a password.
apiVersion: v1
kind: Service
metadata:
  name: kinserve-redis
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: store
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: store
  ports:
    - name: redis
      port: 6379
      targetPort: redis
      protocol: TCP
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: kinserve-redis
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: store
spec:
  serviceName: kinserve-redis
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: kinserve
      app.kubernetes.io/component: store
  template:
    metadata:
      labels:
        app.kubernetes.io/name: kinserve
        app.kubernetes.io/component: store
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        fsGroup: 999
      containers:
        - name: redis
          image: redis:7.2
          args:
            - --appendonly
            - "yes"
            - --appendfsync
            - always
            - --save
            - ""
            - --dir
            - /data
          ports:
            - name: redis
              containerPort: 6379
              protocol: TCP
          readinessProbe:
            exec:
              command: [redis-cli, ping]
            periodSeconds: 5
          livenessProbe:
            tcpSocket:
              port: redis
            periodSeconds: 10
          resources:
            requests:
              cpu: 100m
              memory: 256Mi
            limits:
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests:
            # The models are bounded by kinserve's --max-models × --max-model-bytes
            # (256 × 8 MiB by default); typical URDFs are 10-100 KiB.
            storage: 4Gi
