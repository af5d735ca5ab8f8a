#!/usr/bin/env python3
"""deploy/ agrees with the binaries it runs, and the image's runtime packages install on Debian 12.

Usage: check_deploy.py REPO BIN_DIR

Checked, each from the files themselves (nothing here is run in a container):
- every deploy/compose*.yaml and deploy/k8s/*.yaml parses as YAML.
- Services and containers of other images (Redis) are checked no further: only this project's image is.
- Every --flag in the Dockerfile's ENTRYPOINT, compose's command/entrypoint lists and the Kubernetes
  containers' args is one that the program's --help names. The program is the first word of an entrypoint;
  a bare command or args list goes to the image's ENTRYPOINT, which is pace-server.
- Every environment variable the Dockerfile sets (ENV) is read by the sources (getenv("NAME")).
- Ports: the Dockerfile EXPOSEs exactly the ports of the ENTRYPOINT's --listen and --metrics-listen.
  Compose publishes container ports that are exposed. Every Kubernetes containerPort is exposed, its port
  named grpc is --listen's, and gRPC probes use that port. The Service's targetPorts name container ports.
- gRPC health probes name services that pace-server registers (server/src/server.cpp SetServingStatus,
  names from server.h).
- `apt-get install --simulate` of the runtime stage's exact package list succeeds (the last FROM's
  apt-get install line).
Prints every problem and exits 1 if there is one.
"""
import glob
import os
import re
import shlex
import subprocess
import sys

import yaml

repo, bin_dir = sys.argv[1], sys.argv[2]
deploy = os.path.join(repo, "deploy")
problems = []
help_cache = {}


def help_of(program):
    if program not in help_cache:
        path = os.path.join(bin_dir, program)
        if not os.path.exists(path):
            problems.append(f"{program}: no such binary in {bin_dir}")
            help_cache[program] = None
        else:
            help_cache[program] = subprocess.run([path, "--help"], capture_output=True, text=True,
                                                 timeout=60).stdout
    return help_cache[program]


def check_flags(where, program, args):
    text = help_of(program)
    if text is None:
        return
    for a in args:
        if not isinstance(a, str) or not a.startswith("--"):
            continue
        flag = a.split("=", 1)[0]
        if not re.search(r"(^|[\s,])" + re.escape(flag) + r"([\s,=]|$)", text, re.M):
            problems.append(f"{where}: {program} has no flag {flag} (not in its --help)")


def host_port(value):
    return int(value.rsplit(":", 1)[1])


# --- Dockerfile: the runtime stage (after the last FROM).
docker = open(os.path.join(deploy, "Dockerfile")).read().replace("\\\n", " ")
runtime = docker[docker.rfind("\nFROM "):]
m = re.search(r"^ENTRYPOINT\s+(\[.*\])\s*$", runtime, re.M)
entrypoint = yaml.safe_load(m.group(1)) if m else []
if not entrypoint:
    problems.append("Dockerfile: no ENTRYPOINT in the runtime stage")
image_program = os.path.basename(entrypoint[0]) if entrypoint else "pace-server"
check_flags("Dockerfile ENTRYPOINT", image_program, entrypoint[1:])
exposed = {int(p) for line in re.findall(r"^EXPOSE\s+(.*)$", runtime, re.M) for p in line.split()}


def flag_value(args, flag):
    for i, a in enumerate(args):
        if a == flag and i + 1 < len(args):
            return args[i + 1]
        if a.startswith(flag + "="):
            return a.split("=", 1)[1]
    return None


grpc_port = host_port(flag_value(entrypoint, "--listen") or "x:50051")
metrics_port = host_port(flag_value(entrypoint, "--metrics-listen") or "x:9464")
if exposed != {grpc_port, metrics_port}:
    problems.append(f"Dockerfile: EXPOSE {sorted(exposed)} but ENTRYPOINT listens on {grpc_port} and {metrics_port}")

sources = ""
for pattern in ("server/**/*.cpp", "client/**/*.cpp", "core/**/*.cpp"):
    for path in glob.glob(os.path.join(repo, pattern), recursive=True):
        sources += open(path, errors="replace").read()
for name in re.findall(r"^ENV\s+([A-Za-z_][A-Za-z0-9_]*)=", runtime, re.M):
    if f'getenv("{name}")' not in sources:
        problems.append(f"Dockerfile: ENV {name} is read by no source (getenv)")

server_cpp = open(os.path.join(repo, "server/src/server.cpp")).read()
server_h = open(os.path.join(repo, "server/include/pace/server/server.h")).read()
constants = dict(re.findall(r'constexpr (?:const )?char\s*\*?\s*(k\w+)(?:\[\])?\s*=\s*"([^"]*)"',
                            server_h + server_cpp))
health_names = set()
for arg in re.findall(r"SetServingStatus\(([^,]+),", server_cpp):
    arg = arg.strip()
    if arg.startswith('"'):
        health_names.add(arg.strip('"'))
    elif arg in constants:
        health_names.add(constants[arg])
if not health_names:
    problems.append("server/src/server.cpp: found no SetServingStatus names")

# --- apt-get install --simulate of the runtime packages.
apt = re.search(r"apt-get install ([^&]*)", runtime)
if not apt:
    problems.append("Dockerfile: no apt-get install in the runtime stage")
else:
    packages = [w for w in shlex.split(apt.group(1)) if not w.startswith("-")]
    r = subprocess.run(["apt-get", "install", "--simulate", "--no-install-recommends", *packages],
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        problems.append("Dockerfile: apt-get install --simulate of the runtime packages failed:\n" +
                        (r.stderr or r.stdout).strip())

def ours(image):
    """Whether a compose service or container runs this project's image (built by deploy/Dockerfile)."""
    return image is None or image.split(":", 1)[0] == "pace-server"


# --- compose.
for compose_path in sorted(glob.glob(os.path.join(deploy, "compose*.yaml"))):
    compose_name = os.path.basename(compose_path)
    try:
        compose = yaml.safe_load(open(compose_path))
    except yaml.YAMLError as e:
        problems.append(f"{compose_name}: not YAML: {e}")
        continue
    for name, svc in (compose.get("services") or {}).items():
        where = f"{compose_name} services.{name}"
        if not ours(svc.get("image")):
            continue
        if "entrypoint" in svc:
            ep = svc["entrypoint"]
            check_flags(where + ".entrypoint", os.path.basename(ep[0]), ep[1:])
        if "command" in svc:
            check_flags(where + ".command", image_program, svc["command"])
        for p in svc.get("ports", []):
            container = int(str(p).rsplit(":", 1)[-1].split("/")[0])
            if container not in exposed:
                problems.append(f"{where}: publishes container port {container}, which the image does not expose")

# --- Kubernetes.
for path in sorted(glob.glob(os.path.join(deploy, "k8s", "*.yaml"))):
    rel = os.path.relpath(path, repo)
    try:
        docs = [d for d in yaml.safe_load_all(open(path)) if d]
    except yaml.YAMLError as e:
        problems.append(f"{rel}: not YAML: {e}")
        continue
    container_ports = {}
    for d in docs:
        spec = (d.get("spec") or {}).get("template", {}).get("spec", {})
        for c in spec.get("containers", []):
            where = f"{rel} {d['kind']}/{d['metadata']['name']} container {c['name']}"
            if not ours(c.get("image")):  # its port names still count for the Services below
                for p in c.get("ports", []):
                    container_ports[p.get("name")] = p["containerPort"]
                continue
            if "command" in c:
                check_flags(where + ".command", os.path.basename(c["command"][0]), c["command"][1:] + c.get("args", []))
            else:
                check_flags(where + ".args", image_program, c.get("args", []))
            for p in c.get("ports", []):
                container_ports[p.get("name")] = p["containerPort"]
                if p["containerPort"] not in exposed:
                    problems.append(f"{where}: containerPort {p['containerPort']} is not exposed by the image")
            if container_ports.get("grpc", grpc_port) != grpc_port:
                problems.append(f"{where}: port grpc is {container_ports['grpc']}, pace-server listens on {grpc_port}")
            for probe in ("readinessProbe", "livenessProbe", "startupProbe"):
                g = (c.get(probe) or {}).get("grpc")
                if not g:
                    continue
                port = container_ports.get(g["port"], g["port"]) if isinstance(g["port"], str) else g["port"]
                if port != grpc_port:
                    problems.append(f"{where}.{probe}: port {g['port']}, pace-server serves gRPC on {grpc_port}")
                if g.get("service", "") not in health_names:
                    problems.append(f"{where}.{probe}: health service {g.get('service', '')!r} is not one of "
                                    f"{sorted(health_names)}")
    for d in docs:
        if d.get("kind") == "Service":
            for p in d["spec"].get("ports", []):
                t = p.get("targetPort", p.get("port"))
                if isinstance(t, str) and t not in container_ports:
                    problems.append(f"{rel} Service/{d['metadata']['name']}: targetPort {t} names no container port")

for p in problems:
    print(p)
if problems:
    sys.exit(1)
print(f"deploy/ agrees with {', '.join(sorted(help_cache))}; runtime packages install (simulated); "
      f"health names {sorted(health_names)}")
