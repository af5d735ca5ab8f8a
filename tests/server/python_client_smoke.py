"""A Python client written from the .proto files alone talks to a pace-server process.

protoc generates the message classes (--python_out); the calls go through a plain grpcio channel by
method path, so nothing but the .proto and python3-grpcio is needed. Starts pace-server on an OS-chosen
port (read from its log), waits for health SERVING, then checks Forecast and ParseInstruction.
"""
import argparse
import os
import re
import subprocess
import sys
import time

import grpc


def check(condition, what=""):
    """A check that runs under python -O too (a bare assert would be stripped)."""
    if not condition:
        raise SystemExit(f"FAILED: {what}" if what != "" else "FAILED")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--model", required=True)
    ap.add_argument("--proto-dir", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    protos = ["pace/v1/common.proto", "pace/v1/forecaster.proto", "pace/v1/language.proto"]
    subprocess.run(["protoc", "-I", a.proto_dir, "--python_out", a.work, *protos], check=True)
    # health.proto compiled from its own folder, so its module is top-level health_pb2 and does not
    # shadow the grpcio package named grpc (the wire names stay grpc.health.v1).
    subprocess.run(["protoc", "-I", os.path.join(a.proto_dir, "grpc/health/v1"), "--python_out", a.work,
                    "health.proto"], check=True)
    sys.path.insert(0, a.work)
    from pace.v1 import common_pb2, forecaster_pb2, language_pb2  # noqa: E402
    import health_pb2  # noqa: E402

    proc = subprocess.Popen([a.server, "--listen", "127.0.0.1:0", "--metrics-listen", "", "--model", a.model,
                             "--threads", "1"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        port = None
        deadline = time.time() + 60
        while port is None and time.time() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            m = re.search(r"listening on port (\d+)", line)
            if m:
                port = int(m.group(1))
        check(port, "pace-server did not report its port")
        channel = grpc.insecure_channel(f"127.0.0.1:{port}")

        def unary(path, req, resp_cls, timeout=30):
            call = channel.unary_unary(path, request_serializer=lambda m: m.SerializeToString(),
                                       response_deserializer=resp_cls.FromString)
            return call(req, timeout=timeout)

        # Readiness: wait on the health service rather than sleeping a fixed time.
        status = None
        while time.time() < deadline:
            status = unary("/grpc.health.v1.Health/Check", health_pb2.HealthCheckRequest(service=""),
                           health_pb2.HealthCheckResponse).status
            if status == health_pb2.HealthCheckResponse.SERVING:
                break
            time.sleep(0.2)
        check(status == health_pb2.HealthCheckResponse.SERVING, f"health {status}")

        cells = bytearray([0xFF]) * (240 * 240)  # -1 = unknown, as int8
        for r in range(110, 130):
            for c in range(100, 170):
                cells[r * 240 + c] = 0
        req = forecaster_pb2.ForecastRequest(
            level1=common_pb2.OccupancyGrid(width=240, height=240, resolution_m=0.1, cells=bytes(cells)),
            instructions=[common_pb2.Instruction(direction=common_pb2.DIRECTION_LEFT, severity=2,
                                                 distance=common_pb2.DISTANCE_BIN_SHORT)],
            request_id="py-1")
        resp = unary("/pace.v1.Forecaster/Forecast", req, forecaster_pb2.ForecastResponse)
        check(resp.request_id == "py-1", resp.request_id)
        check(resp.level2.width == 240 and len(resp.level2.cells) == 240 * 240, "level2 is 240 x 240")
        check(set(resp.level2.cells) <= {0x00, 0x01, 0xFF}, 'set(resp.level2.cells) <= {0x00, 0x01, 0xFF}')
        check(resp.model_version == "compact/test", resp.model_version)

        parsed = unary("/pace.v1.Language/ParseInstruction", language_pb2.ParseInstructionRequest(text="hairpin left 30"),
                       language_pb2.ParseInstructionResponse)
        check(parsed.instructions[0].direction == common_pb2.DIRECTION_LEFT, "parsed direction")
        check(parsed.instructions[0].severity == 1, 'parsed.instructions[0].severity == 1')

        try:
            unary("/pace.v1.Language/ParseInstruction", language_pb2.ParseInstructionRequest(text="qwzx"),
                  language_pb2.ParseInstructionResponse)
            raise SystemExit("FAILED: unparseable text was accepted")
        except grpc.RpcError as e:
            check(e.code() == grpc.StatusCode.INVALID_ARGUMENT, e.code())
        print("python client smoke: 3 checks passed")
    finally:
        proc.terminate()
        rc = proc.wait(timeout=30)
    check(rc == 0, f"pace-server exited {rc} on SIGTERM")


if __name__ == "__main__":
    main()
