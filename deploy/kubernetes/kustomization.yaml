# kubectl apply -k deploy/kubernetes   (optionally: kubectl -n <ns> apply -k …)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap-extra-robots.yaml
  - deployment.yaml
  - service-http.yaml
  - service-grpc-headless.yaml
  - hpa.yaml
  - pdb.yaml
  - redis.yaml
images:
  # Point this at the image built from the repository's Dockerfile.
  - name: kinserve
    newName: kinserve
    newTag: 0.1.0
