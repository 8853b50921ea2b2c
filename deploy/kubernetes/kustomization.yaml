# kubectl apply -k deploy/kubernetes, once the secrets' files exist (docs/deploy.md):
#   deploy/kubernetes/secrets/client.token, worker.token  (openssl rand -hex 24)
#   deploy/kubernetes/secrets/tls.crt, tls.key, ca.crt      (a certificate for the name ero-server)
# Images: set `images:` below to where the docker/Dockerfile images were pushed.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - server.yaml
  - workers.yaml
secretGenerator:
  - name: ero-tokens
    files:
      - secrets/client.token
      - secrets/worker.token
  - name: ero-tls
    files:
      - secrets/tls.crt
      - secrets/tls.key
      - secrets/ca.crt
generatorOptions:
  disableNameSuffixHash: true
images:
  - {name: ero-server, newName: ero-server, newTag: latest}
  - {name: ero-worker, newName: ero-worker, newTag: latest}
