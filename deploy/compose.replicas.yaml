# Two pace-server replicas sharing one fleet through Redis, and two simulated robots that each know both
# replicas (server/README.md, "Several replicas"). From the repository root:
#   docker compose -f deploy/compose.replicas.yaml up --build
# Kill one replica (docker compose kill server-a): its robots reconnect to the other, which gives them
# their unacknowledged notes and latched stops. Worlds: put pace.world files in deploy/worlds/. NOT run here.
services:
  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec", "--dir", "/data"]
    volumes: ["redis-data:/data"]
  server-a:
    build: {context: .., dockerfile: deploy/Dockerfile}
    image: pace-server
    command: ["--auth-file", "/etc/pace/auth.json", "--fleet-redis", "redis:6379", "--replica-id", "a"]
    volumes: ["./auth.example.json:/etc/pace/auth.json:ro"]
    ports: ["50051:50051", "9464:9464"]
    depends_on: [redis]
  server-b:
    image: pace-server
    command: ["--auth-file", "/etc/pace/auth.json", "--fleet-redis", "redis:6379", "--replica-id", "b"]
    volumes: ["./auth.example.json:/etc/pace/auth.json:ro"]
    ports: ["50052:50051", "9465:9464"]
    depends_on: [redis, server-a]
  robot-1:
    image: pace-server
    entrypoint: ["pace-robot", "--server", "server-a:50051,server-b:50051", "--robot-id", "robot-1",
                 "--token", "robot-1-token", "--world", "/worlds/world-1.json", "--out", "/tmp"]
    volumes: ["./worlds:/worlds:ro"]
    depends_on: [server-a, server-b]
  robot-2:
    image: pace-server
    entrypoint: ["pace-robot", "--server", "server-b:50051,server-a:50051", "--robot-id", "robot-2",
                 "--token", "robot-2-token", "--world", "/worlds/world-2.json", "--out", "/tmp"]
    volumes: ["./worlds:/worlds:ro"]
    depends_on: [server-a, server-b]
volumes:
  redis-data: {}
