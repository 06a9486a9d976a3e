"""``sitl run``: the simulated autopilot on real sockets and a pseudo-terminal.

The physics advances in fixed steps of sim time (dt 0.01 s); wall time per step is
dt / speedup.  If the machine falls behind, the schedule slips instead of bursting.
"""
from __future__ import annotations

import argparse
import logging
import math
import selectors
import signal
import sys
import time

from companion.config import ConfigError
from companion.config.vehicle import load_vehicle
from sitl.autopilot.core import Autopilot
from sitl.autopilot.sensors import Home
from sitl.endpoints import Link, TcpServer, open_endpoint
from sitl.environment import EnvironmentConfig

log = logging.getLogger("sitl")
MAX_LAG_S = 0.25


def _floats(text: str, n_min: int, n_max: int, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what}: expected comma-separated numbers, got {text!r}")
    if not (n_min <= len(vals) <= n_max) or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"{what}: expected {n_min}-{n_max} numbers, got {text!r}")
    return vals


def environment_from_args(args) -> EnvironmentConfig:
    kw = {}
    if args.wind:
        kw["wind_speed_m_s"], kw["wind_from_deg"] = _floats(args.wind, 2, 2, "--wind SPEED_M_S,FROM_DEG")
    if args.gust:
        g = _floats(args.gust, 1, 2, "--gust STD_M_S[,TIME_CONSTANT_S]")
        kw["gust_std_m_s"] = g[0]
        if len(g) > 1:
            kw["gust_time_constant_s"] = g[1]
    if args.waves:
        w = _floats(args.waves, 1, 3, "--waves HS_M[,PEAK_PERIOD_S[,FROM_DEG]]")
        kw["wave_hs_m"] = w[0]
        if len(w) > 1 and w[1] > 0:
            kw["wave_peak_period_s"] = w[1]
        if len(w) > 2:
            kw["wave_from_deg"] = w[2]
    if args.current:
        kw["current_speed_m_s"], kw["current_to_deg"] = _floats(args.current, 2, 2, "--current SPEED_M_S,TO_DEG")
    from companion.config.schema import parse_section
    return parse_section(EnvironmentConfig, kw, "<command line>")


class Runtime:
    def __init__(self, autopilot: Autopilot, endpoints: list, speedup: float):
        self.ap, self.speedup = autopilot, speedup
        self.sel = selectors.DefaultSelector()
        self.endpoints = endpoints
        self.running = True
        for ep in endpoints:
            self.sel.register(ep, selectors.EVENT_READ, ep)
            if isinstance(ep, Link):
                autopilot.add_link(ep)

    def _readable(self, obj) -> None:
        if isinstance(obj, TcpServer):
            link = obj.accept()
            if link is not None:
                log.info("client %s", link.name)
                self.ap.add_link(link)
                self.sel.register(link, selectors.EVENT_READ, link)
            return
        data = obj.read()
        if data is None:  # a TCP client went away
            log.info("client %s closed", obj.name)
            self.sel.unregister(obj)
            self.ap.remove_link(obj)
            obj.close()
            return
        for msg in obj.decode(data):
            self.ap.handle(obj, msg)
            self._route(obj, msg)

    def _route(self, source, msg) -> None:
        """MAVLink routing as ArduPilot does it: what other systems send that is not for us alone
        (broadcasts such as a companion's HEARTBEAT and STATUSTEXT, or messages for another
        system) is passed on to every other link, so ground stations see the companion."""
        if msg.get_srcSystem() == self.ap.sysid and msg.get_srcComponent() == 1:
            return
        target = getattr(msg, "target_system", 0)
        if target == self.ap.sysid:
            return
        frame = bytes(msg.get_msgbuf())
        for link in self.ap.links:
            if link is not source:
                link.write(frame)

    def run(self, exit_after_wall_s: float | None = None) -> None:
        dt_wall = self.ap.vessel.dt_s / self.speedup
        start = time.monotonic()
        t0, k = start, 0
        while self.running:
            deadline = t0 + (k + 1) * dt_wall
            while True:
                timeout = deadline - time.monotonic()
                for key, _ in self.sel.select(max(0.0, timeout)):
                    self._readable(key.data)
                if time.monotonic() >= deadline or not self.running:
                    break
            self.ap.step()
            k += 1
            now = time.monotonic()
            if now - deadline > MAX_LAG_S:
                t0, k = now, 0
            if exit_after_wall_s is not None and now - start > exit_after_wall_s:
                log.info("exit after %.1f s wall", exit_after_wall_s)
                break
        self.close()

    def close(self) -> None:
        for ep in list(self.endpoints) + list(self.ap.links):
            try:
                ep.close()
            except OSError:
                pass


def cmd_run(args) -> int:
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s",
                        stream=sys.stderr)
    try:
        vehicle = load_vehicle(args.vehicle)
        env = environment_from_args(args)
        home = Home(*_floats(args.home, 4, 4, "--home LAT,LON,ALT,HEADING"))
    except (ConfigError, argparse.ArgumentTypeError) as exc:
        print(f"sitl: {exc}", file=sys.stderr)
        return 2
    if not args.speedup > 0:
        print("sitl: --speedup must be > 0", file=sys.stderr)
        return 2
    ap = Autopilot(vehicle, env, seed=args.seed, home=home, firmware=args.firmware_version)
    for item in args.param:
        name, _, value = item.partition("=")
        try:
            ok = ap.params.set(name, float(value))
        except ValueError:
            ok = False
        if not ok:
            print(f"sitl: --param {item!r}: unknown parameter or value out of range", file=sys.stderr)
            return 2
    key = None
    if args.signing_key:
        from companion.config.signing import signing_key_from_file
        from companion.usage import signing_key_file
        try:
            signing_key_file(args.signing_key)
        except argparse.ArgumentTypeError as exc:
            print(f"sitl: --signing-key {exc}", file=sys.stderr)
            return 2
        key = signing_key_from_file(args.signing_key)
    try:
        endpoints = [open_endpoint(url, key) for url in (args.mavlink or ["tcpin:127.0.0.1:5760"])]
    except (ValueError, OSError, OverflowError) as exc:
        print(f"sitl: {exc}", file=sys.stderr)
        return 2
    runtime = Runtime(ap, endpoints, args.speedup)

    def stop(signum, frame):
        runtime.running = False
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    print(f"sitl: vehicle {vehicle.name} as {ap.profile.name} (MAV_TYPE {ap.profile.mav_type}), "
          f"sysid {ap.sysid}, speedup {args.speedup:g}", flush=True)
    for ep in endpoints:
        print(f"sitl: {ep.describe}", flush=True)
    print("sitl: ready", flush=True)
    runtime.run(args.exit_after)
    print("sitl: stopped", flush=True)
    return 0


def add_environment_arguments(p) -> None:
    """The sea and the seed, as ``sitl run`` and ``sitl bridge`` take them (``environment_from_args``)."""
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--wind", metavar="SPEED_M_S,FROM_DEG")
    p.add_argument("--gust", metavar="STD_M_S[,TIME_CONSTANT_S]")
    p.add_argument("--waves", metavar="HS_M[,PEAK_PERIOD_S[,FROM_DEG]]")
    p.add_argument("--current", metavar="SPEED_M_S,TO_DEG")


def add_run_parser(sub) -> None:
    p = sub.add_parser("run", help="run the simulated autopilot on MAVLink endpoints")
    p.add_argument("--vehicle", default="mu_asv", help="vehicle name (params/vehicles) or YAML path")
    p.add_argument("--mavlink", action="append", metavar="URL",
                   help="tcpin:HOST:PORT, udpout:HOST:PORT, udpin:HOST:PORT or pty; repeatable "
                        "(default tcpin:127.0.0.1:5760)")
    p.add_argument("--speedup", type=float, default=1.0)
    add_environment_arguments(p)
    p.add_argument("--home", default="35.0,139.8,0,0", metavar="LAT,LON,ALT,HEADING")
    p.add_argument("--firmware-version", choices=("bundled", "4.6", "4.7"), default="bundled",
                   help="ArduPilot behaviour: 4.6 has SYSID_MYGCS, 4.7 (master) MAV_GCS_SYSID; both a 50 Hz "
                        "SCHED_LOOP_RATE (SET_MESSAGE_INTERVAL above 40 Hz DENIED) and the EKF using GPS "
                        "35 s after the first fix; bundled: SYSID_MYGCS, 400 Hz loop, GPS used at once")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="set a parameter at boot")
    p.add_argument("--signing-key", help="MAVLink 2 signing: a file with the passphrase (key = its SHA-256); "
                                         "unsigned or wrongly signed commands and overrides are then refused")
    p.add_argument("--exit-after", type=float, metavar="WALL_S", help="stop by itself after this many wall seconds")
    p.add_argument("--log-level", default="warning")
    p.set_defaults(func=cmd_run)
