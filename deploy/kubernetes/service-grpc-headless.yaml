# gRPC: a headless Service (no cluster IP): its DNS name resolves to the IP of every
# ready pod, so a client with round-robin load balancing opens a connection to each
# and spreads calls over them:
#   grpcio:  grpc.insecure_channel("dns:///kinserve-grpc.<ns>.svc.cluster.local:50051",
#                options=[("grpc.lb_policy_name", "round_robin")])
#   grpc-go: grpc.NewClient("dns:///kinserve-grpc.<ns>.svc.cluster.local:50051",
#                grpc.WithDefaultServiceConfig(`{"loadBalancingConfig":[{"round_robin":{}}]}`))
# The server's max connection age (KINSERVE_GRPC_MAX_CONNECTION_AGE_MS) makes clients
# reconnect and re-resolve periodically, so they pick up pods added by a scale-up.
# A ClusterIP Service would balance per TCP connection only: one long-lived HTTP/2
# connection, and so one client, would stay pinned to one pod.
apiVersion: v1
kind: Service
metadata:
  name: kinserve-grpc
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
