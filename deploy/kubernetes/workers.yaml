# ero-worker pods on Kubernetes: a Deployment, each pod as many simulation threads as its CPU
# limit, so the pool grows and shrinks with `kubectl scale deployment/ero-worker --replicas=N`.
# Workers keep no state: a pod deleted, evicted or rescheduled loses nothing (it finishes its
# tasks within --stop-grace after SIGTERM, and leases of a pod killed outright run out), and a
# new pod joins the generation in progress. docs/deploy.md; DeployTest parses this file.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: ero-worker
  labels: {app.kubernetes.io/name: ero-worker}
spec:
  replicas: 4
  selector:
    matchLabels: {app.kubernetes.io/name: ero-worker}
  template:
    metadata:
      labels: {app.kubernetes.io/name: ero-worker}
    spec:
      terminationGracePeriodSeconds: 30   # above --stop-grace: SIGKILL comes after it
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: ero-worker
          image: ero-worker:latest
          env:
            - {name: ERO_SERVER, value: "ero-server:50051"}
            # The CPU limit in whole cores: the number of simulation threads.
            - name: ERO_THREADS
              valueFrom:
                resourceFieldRef: {containerName: ero-worker, resource: limits.cpu, divisor: "1"}
          args:
            - --threads=$(ERO_THREADS)
            - --token-file=/etc/ero/tokens/worker.token
            - --tls-ca=/etc/ero/tls/ca.crt
            - --stop-grace=20
            - --log-format=json
          resources:
            requests: {cpu: "4", memory: 512Mi}
            limits: {cpu: "4", memory: 2Gi}
          volumeMounts:
            - {name: tokens, mountPath: /etc/ero/tokens, readOnly: true}
            - {name: tls, mountPath: /etc/ero/tls, readOnly: true}
      volumes:
        - name: tokens
          secret:
            secretName: ero-tokens
            items:
              - {key: worker.token, path: worker.token}   # never the client token
        - name: tls
          secret:
            secretName: ero-tls
            items:
              - {key: ca.crt, path: ca.crt}
