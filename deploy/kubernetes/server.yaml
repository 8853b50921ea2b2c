# ero-server on Kubernetes: one pod of a StatefulSet, its --data-dir on a persistent volume (the
# pod comes back to the same data and goes on from the last checkpoint), TLS on the gRPC port,
# the health service alone in plaintext for the kubelet's grpc probes, Prometheus metrics.
# docs/deploy.md; DeployTest parses this file (no cluster ran it here).
apiVersion: v1
kind: Service
metadata:
  name: ero-server
  labels: {app.kubernetes.io/name: ero-server}
spec:
  # Headless: the name resolves to the pod while it is ready, so workers stop being sent to a
  # server that is stopping (readiness: NOT_SERVING).
  clusterIP: None
  selector: {app.kubernetes.io/name: ero-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: health, port: 50052, targetPort: health}
    - {name: metrics, port: 9090, targetPort: metrics}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: ero-server
  labels: {app.kubernetes.io/name: ero-server}
spec:
  serviceName: ero-server
  replicas: 1                      # one server owns the projects; scale the workers instead
  selector:
    matchLabels: {app.kubernetes.io/name: ero-server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: ero-server}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
    spec:
      # SIGTERM: NOT_SERVING for --drain-seconds, then the generation in progress is saved.
      terminationGracePeriodSeconds: 60
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001             # the volume writable by the image's user
      containers:
        - name: ero-server
          image: ero-server:latest
          args:
            - --listen=0.0.0.0:50051
            - --tls-cert=/etc/ero/tls/tls.crt
            - --tls-key=/etc/ero/tls/tls.key
            - --data-dir=/var/lib/ero/data
            - --client-token-file=/etc/ero/tokens/client.token
            - --worker-token-file=/etc/ero/tokens/worker.token
            - --health-listen=0.0.0.0:50052
            - --metrics=0.0.0.0:9090
            - --drain-seconds=5
            - --log-format=json
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: health, containerPort: 50052}
            - {name: metrics, containerPort: 9090}
          # The gRPC health service (grpc.health.v1) on its plaintext port: the kubelet's grpc
          # probes speak no TLS. Startup covers taking back a large data dir.
          startupProbe:
            grpc: {port: 50052}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 50052}
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc: {port: 50052}
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/ero/data}
            - {name: tokens, mountPath: /etc/ero/tokens, readOnly: true}
            - {name: tls, mountPath: /etc/ero/tls, readOnly: true}
      volumes:
        - name: tokens
          secret: {secretName: ero-tokens}
        - name: tls
          secret:
            secretName: ero-tls
            items:
              - {key: tls.crt, path: tls.crt}
              - {key: tls.key, path: tls.key}
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 20Gi}
