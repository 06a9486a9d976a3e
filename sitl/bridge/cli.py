"""``sitl bridge --vehicle NAME|FILE [--instance N | --port P] [--wind ...] [--waves ...]
[--current ...] [--seed S] [--truth CSV]``: the physics for one firmware instance started with
``run-sitl rover --model JSON:127.0.0.1 -I N --defaults-extra params/firmware/<vehicle>.parm``."""
from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
from pathlib import Path

from companion.config import ConfigError
from companion.config.vehicle import load_vehicle


def cmd_bridge(args) -> int:
    from sitl.bridge.plant import BridgePlant
    from sitl.bridge.server import BridgeServer, TruthLog, json_port
    from sitl.run import environment_from_args
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s",
                        stream=sys.stderr)
    try:
        vehicle = load_vehicle(args.vehicle)
        env = environment_from_args(args)
    except (ConfigError, argparse.ArgumentTypeError) as exc:
        print(f"sitl bridge: {exc}", file=sys.stderr)
        return 2
    if vehicle.frame != "boat":
        print(f"sitl bridge: {args.vehicle}: frame {vehicle.frame!r}: the bridge flies boats (ArduPilot Rover, "
              "FRAME_CLASS 2); use a boat vehicle file", file=sys.stderr)
        return 2
    if args.instance is not None and not 0 <= args.instance <= 99:
        print(f"sitl bridge: --instance {args.instance}: allowed 0..99 (the firmware's -I)", file=sys.stderr)
        return 2
    port = args.port if args.port is not None else json_port(args.instance or 0)
    if not 0 <= port <= 65535:
        print(f"sitl bridge: --port {port}: allowed 0..65535", file=sys.stderr)
        return 2
    plant = BridgePlant(vehicle, env, seed=args.seed)
    truth = None
    if args.truth:
        try:
            truth = TruthLog(Path(args.truth), [a.name for a in vehicle.actuators])
        except OSError as exc:
            print(f"sitl bridge: --truth {args.truth}: {exc.strerror}", file=sys.stderr)
            return 2
    try:
        server = BridgeServer(plant, "127.0.0.1", port, truth)
    except OSError as exc:
        print(f"sitl bridge: cannot listen on UDP 127.0.0.1:{port}: {exc.strerror} (another bridge on this "
              "instance? pick another --instance/--port)", file=sys.stderr)
        return 2

    def stop(signum, frame):
        server.running = False
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    print(f"sitl bridge: vehicle {vehicle.name}, JSON physics on udp 127.0.0.1:{server.address[1]}, seed {args.seed}",
          flush=True)
    for link in plant.links:
        print(f"sitl bridge: {link.describe()}", flush=True)
    print("sitl bridge: ready", flush=True)
    try:
        server.serve(args.exit_after)
    finally:
        stats = server.stats()
        server.close()
    print(json.dumps({"stop": "signal" if not server.running else "exit-after", **stats}), flush=True)
    return 0


def add_bridge_parser(sub) -> None:
    from sitl.run import add_environment_arguments
    p = sub.add_parser("bridge", help="our plant as the physics of the real ArduPilot firmware (JSON backend)")
    p.add_argument("--vehicle", default="mu_asv", help="vehicle name (params/vehicles) or YAML path")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--instance", "-I", type=int, help="the firmware's -I N: listen on UDP 9002 + 10 N (default 0)")
    where.add_argument("--port", type=int, help="listen on this UDP port instead")
    add_environment_arguments(p)
    p.add_argument("--truth", metavar="CSV", help="write the plant's truth (50 Hz of physics time) to this CSV")
    p.add_argument("--exit-after", type=float, metavar="WALL_S", help="stop by itself after this many wall seconds")
    p.add_argument("--log-level", default="info")
    p.set_defaults(func=cmd_bridge)
