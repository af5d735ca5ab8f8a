# Several pace-server replicas sharing one fleet through Redis (server/README.md, "Several replicas"). NOT
# applied here (no Kubernetes on the development machines; tests/layout/check_deploy.py checks the files).
#   kubectl create secret generic pace-auth --from-file=auth.json=deploy/auth.example.json
#   kubectl apply -f deploy/k8s/pace-replicas.yaml
# Robots and supervisors connect to the Service pace-server:50051. A robot stream lives on one pod; when
# that pod goes away the robot client reconnects (with backoff) through the Service to another pod, which
# gives it its unacknowledged notes and latched stop from Redis. Each pod's --replica-id defaults to its
# hostname (the pod name) plus its PID.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: pace-redis
  labels: {app: pace-redis}
spec:
  serviceName: pace-redis
  replicas: 1
  selector:
    matchLabels: {app: pace-redis}
  template:
    metadata:
      labels: {app: pace-redis}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 999, fsGroup: 999}
      containers:
        - name: redis
          image: redis:7
          # The append-only file with fsync every second: the durability promise of server/README.md.
          command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec", "--dir", "/data"]
          ports:
            - {name: redis, containerPort: 6379}
          readinessProbe:
            exec: {command: ["redis-cli", "ping"]}
            periodSeconds: 5
          resources:
            requests: {cpu: 250m, memory: 256Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 1Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: pace-redis
spec:
  selector: {app: pace-redis}
  ports:
    - {name: redis, port: 6379, targetPort: redis}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pace-server
  labels: {app: pace-server}
spec:
  replicas: 3
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 1, maxSurge: 1}
  selector:
    matchLabels: {app: pace-server}
  template:
    metadata:
      labels: {app: pace-server}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      terminationGracePeriodSeconds: 15   # pace-server drains in-flight work for --shutdown-grace-s (5 s)
      containers:
        - name: pace-server
          image: pace-server:latest
          args: ["--auth-file", "/etc/pace/auth.json", "--fleet-redis", "pace-redis:6379"]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 4Gi}
          readinessProbe:   # "" and pace.v1.Forecaster turn SERVING once the model is loaded
            grpc: {port: 50051, service: "pace.v1.Forecaster"}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051, service: "liveness"}
            initialDelaySeconds: 10
            periodSeconds: 10
          volumeMounts:
            - {name: auth, mountPath: /etc/pace, readOnly: true}
      volumes:
        - name: auth
          secret: {secretName: pace-auth}
---
apiVersion: v1
kind: Service
metadata:
  name: pace-server
spec:
  selector: {app: pace-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
---
# Headless: one DNS record per ready pod, for clients that balance on their own (a gRPC channel to
# dns:///pace-server-pods:50051 with the round_robin policy, or the robot client's list of servers).
apiVersion: v1
kind: Service
metadata:
  name: pace-server-pods
spec:
  clusterIP: None
  selector: {app: pace-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
---
# At most one replica down at a time for voluntary disruptions (node drains): its robots move to the others.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: pace-server
spec:
  maxUnavailable: 1
  selector:
    matchLabels: {app: pace-server}
---
# One replica serves about 80 forecasts/s on 2 cores (bench/README.md); scale on CPU between 2 and 8.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: pace-server
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: pace-server}
  minReplicas: 2
  maxReplicas: 8
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
