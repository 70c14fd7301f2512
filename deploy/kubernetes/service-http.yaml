# HTTP/JSON: an ordinary ClusterIP Service (kube-proxy spreads TCP connections over the
# ready pods; HTTP/1.1 clients open several connections, so this balances well enough).
apiVersion: v1
kind: Service
metadata:
  name: kinserve-http
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
