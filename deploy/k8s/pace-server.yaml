# pace-server on Kubernetes: Deployment (gRPC health probes), Service, auth Secret. NOT applied here.
#   kubectl create secret generic pace-auth --from-file=auth.json=deploy/auth.example.json
#   kubectl apply -f deploy/k8s/pace-server.yaml
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pace-server
  labels: {app: pace-server}
spec:
  replicas: 1   # the fleet registry and its SQLite file belong to one process
  strategy: {type: Recreate}
  selector:
    matchLabels: {app: pace-server}
  template:
    metadata:
      labels: {app: pace-server}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      containers:
        - name: pace-server
          image: pace-server:latest
          args: ["--auth-file", "/etc/pace/auth.json"]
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
            - {name: data, mountPath: /var/lib/pace}
      volumes:
        - name: auth
          secret: {secretName: pace-auth}
        - name: data
          emptyDir: {}   # replace with a PersistentVolumeClaim to keep instructions across pod restarts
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
