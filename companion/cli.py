"""The ``companion`` command."""
from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from companion.config import ConfigError


def load_vehicle_any(path: str):
    """A physical vehicle file, or an identified first-order one (``model: first_order``)."""
    from companion.config.identified import parse_identified
    from companion.config.schema import load_yaml_file
    from companion.config.vehicle import parse_vehicle, vehicle_path
    p = vehicle_path(path)
    data = load_yaml_file(p)
    if data.get("model") == "first_order":
        return parse_identified(data, p)
    return parse_vehicle(data, p)


def _overrun_periods(text: str) -> float:
    """``--overrun-periods``: argparse checks the range, so a bad value stops before anything opens."""
    value = float(text)
    if not 1.0 <= value <= 100.0:
        raise argparse.ArgumentTypeError(f"{text}: allowed 1 .. 100")
    return value


def _cmd_run(args) -> int:
    from companion.config.controller import load_controller
    from companion.config.mission import load_mission
    from companion.runtime.app import Companion, StartupError, install_signal_handlers
    from companion.runtime.clock import VehicleClock, WallClock
    from companion.runtime.link import AutopilotLink
    from companion.safety import SafetyParams
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s")
    try:
        vehicle = load_vehicle_any(args.vehicle)
        controller = load_controller(args.controller)
        mission = load_mission(args.mission) if args.mission else load_mission(f"default_{controller.profile}")
        from companion.pipeline import check_pairing
        check_pairing(vehicle, controller)
    except ConfigError as exc:
        print(f"companion: {exc}", file=sys.stderr)
        return 2
    clock = VehicleClock(args.speedup) if args.clock == "vehicle" else WallClock()
    log_dir = Path(args.log) if args.log else None
    if log_dir:
        log_dir.mkdir(parents=True, exist_ok=True)
    from companion.config.signing import signing_key_from_file
    key = signing_key_from_file(args.signing_key) if args.signing_key else None
    link = AutopilotLink(args.connect, clock, sysid=args.sysid, compid=args.compid,
                         tlog=log_dir / "companion.tlog" if log_dir else None, signing_key=key)
    sp = SafetyParams.from_limits(controller.safety, resume=args.resume)
    joystick = gcs = None
    try:
        if args.joystick:
            from companion.config.joystick import load_joystick
            joystick = load_joystick(args.joystick)
    except ConfigError as exc:
        print(f"companion: {exc}", file=sys.stderr)
        return 2
    if args.gcs:
        from companion.runtime.link import GcsLink
        gcs = GcsLink(args.gcs)
    try:
        app = Companion(link, clock, vehicle, controller, mission, output=args.output, rate_hz=args.rate,
                        log_dir=log_dir, arm=args.arm, safety_params=sp, status_line=sys.stderr.isatty(),
                        joystick=joystick, gcs=gcs, pilot_channel=args.pilot_channel,
                        overrun_periods=args.overrun_periods)
        install_signal_handlers(app)
        app.connect()
    except StartupError as exc:
        print(f"companion: refusing to start: {exc}", file=sys.stderr)
        link.close()
        return 3
    stats = app.run(args.duration)
    if args.disarm_at_end:
        app.disarm()
    link.close()
    print(json.dumps({"stop": app.stop_reason, **stats}))
    return 0


def _cmd_steptest(args) -> int:
    from companion.config.controller import Controller
    from companion.config.mission import parse_mission
    from companion.config.schema import parse_section
    from companion.config.vehicle import load_vehicle
    from companion.runtime.app import Companion, StartupError, install_signal_handlers
    from companion.runtime.clock import VehicleClock, WallClock
    from companion.runtime.link import AutopilotLink
    from companion.safety import SafetyParams
    from companion.steptest import StepTestPipeline, schedule, total_duration_s
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s")
    try:
        vehicle = load_vehicle(args.vehicle)
        gains = tuple(float(g) for g in args.gains.split(","))
        if not all(0.0 < g <= 1.0 for g in gains):
            raise ValueError
    except ConfigError as exc:
        print(f"companion: {exc}", file=sys.stderr)
        return 2
    except ValueError:
        print(f"companion: --gains {args.gains!r}: comma-separated input gains in 0 .. 1", file=sys.stderr)
        return 2
    steps = schedule(vehicle, gains, surge_s=args.surge_s, yaw_s=args.yaw_s)
    # station-keeping: the tests need fresh position as well as attitude; any fault aborts (no resume)
    controller = parse_section(Controller, {"name": "steptest", "profile": "station-keeping"}, "<steptest>")
    mission = parse_mission({"name": "steptest", "steps": [{"duration_s": total_duration_s(steps) + 1, "neutral": "yes"}]},
                            "<steptest>")
    clock = VehicleClock(args.speedup) if args.clock == "vehicle" else WallClock()
    log_dir = Path(args.log)
    log_dir.mkdir(parents=True, exist_ok=True)
    link = AutopilotLink(args.connect, clock, sysid=args.sysid, tlog=log_dir / "companion.tlog")
    pipe = StepTestPipeline(steps, tuple([1500.0] * len(vehicle.actuators)))
    app = Companion(link, clock, vehicle, controller, mission, rate_hz=args.rate, log_dir=log_dir, arm=args.arm,
                    safety_params=SafetyParams.from_limits(controller.safety, resume="hold"), pipeline=pipe,
                    overrun_periods=args.overrun_periods,
                    abort_on_fault=True)
    install_signal_handlers(app)
    try:
        app.connect()
    except StartupError as exc:
        print(f"companion: refusing to start: {exc}", file=sys.stderr)
        link.close()
        return 3
    print(f"companion steptest: {len(steps)} steps, {total_duration_s(steps):.0f} s", file=sys.stderr)
    app.run()
    link.close()
    if not pipe.progress.done:
        print(f"companion steptest: aborted ({app.stop_reason}; {'; '.join(app.safety_state.reasons)})",
              file=sys.stderr)
        return 4
    print(json.dumps({"stop": "step tests complete", "log": str(log_dir / "companion.csv")}))
    return 0


def _cmd_identify(args) -> int:
    from companion.config.vehicle import load_vehicle
    from companion.identify import identified_vehicle, identify_log, table, write_identified
    from companion.steptest import main_and_bow_thrusters
    try:
        vehicle = load_vehicle(args.vehicle)
    except ConfigError as exc:
        print(f"companion: {exc}", file=sys.stderr)
        return 2
    results = identify_log(Path(args.log))
    if not results:
        print(f"companion identify: no step tests found in {args.log}", file=sys.stderr)
        return 2
    print(table(results))
    acts = [{"name": a.name, "servo_function": a.servo_function} for a in vehicle.actuators]
    mains, bows = main_and_bow_thrusters(vehicle)
    names = [a.name for a in vehicle.actuators]
    doc = identified_vehicle(f"{vehicle.name}_identified", vehicle.frame, acts, [names[i] for i in mains],
                             names[bows[0]] if bows else None, results)
    if args.out:
        write_identified(Path(args.out), doc)
        print(f"wrote {args.out}")
    return 0


def _cmd_demo(args) -> int:
    from companion.demo import run_demo
    return run_demo(args)


def _cmd_plot(args) -> int:
    from companion.plot import plot_log
    for p in plot_log(Path(args.log), Path(args.out) if args.out else None):
        print(p)
    return 0


def _cmd_bench(args) -> int:
    from companion.bench import bench
    records = bench(seconds=args.seconds)
    print(json.dumps(records, indent=1) if args.json else "\n".join(str(r) for r in records))
    return 0


def add_run_arguments(p) -> None:
    p.add_argument("--connect", required=True, help="/dev/ttyACM0,115200 | serial:/dev/ttyAMA0:921600 | "
                                                   "udpin:0.0.0.0:14550 | udpout:HOST:PORT | tcp:HOST:PORT")
    p.add_argument("--vehicle", required=True, help="vehicle file (physical, or identified first-order)")
    p.add_argument("--controller", required=True, help="controller file or name in params/controllers")
    p.add_argument("--mission", help="mission file or name in params/missions")
    p.add_argument("--rate", type=float, help="control rate, 10-200 Hz (default: the controller file's)")
    p.add_argument("--output", default="rc-override", choices=("rc-override", "rc-passthrough", "servo", "manual-control"))
    p.add_argument("--log", help="directory for companion.csv and companion.tlog")
    p.add_argument("--sysid", type=int, default=255, help="source system id (ArduPilot accepts overrides from MAV_GCS_SYSID / SYSID_MYGCS)")
    p.add_argument("--compid", type=int, default=191)
    p.add_argument("--clock", choices=("wall", "vehicle"), default="wall",
                   help="vehicle: run on the autopilot's time (a SITL at --speedup N)")
    p.add_argument("--speedup", type=float, default=1.0, help="with --clock vehicle: how much faster the SITL runs")
    p.add_argument("--arm", action="store_true", help="set MANUAL and arm before starting")
    p.add_argument("--disarm-at-end", action="store_true")
    p.add_argument("--duration", type=float, help="stop after this many (clock) seconds")
    p.add_argument("--resume", choices=("auto", "hold"), default="auto", help="after a fault clears")
    p.add_argument("--signing-key", help="file holding the MAVLink 2 signing passphrase (key = its SHA-256)")
    p.add_argument("--joystick", help="manual-override file or name in params/joystick")
    p.add_argument("--gcs", help="ground-station endpoint the companion serves and routes, e.g. udpin:0.0.0.0:14550")
    p.add_argument("--overrun-periods", type=_overrun_periods,
                   help="a tick later than this many periods releases and resumes (default: the controller file's)")
    p.add_argument("--pilot-channel", type=int, help="RC channel whose switch (> 1700 us) means the pilot took over")
    p.add_argument("--log-level", default="warning")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="companion", description="Sliding-mode companion autopilot for small boats")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="drive the vehicle")
    add_run_arguments(p)
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("steptest", help="bounded step tests for identification (seed 002)")
    p.add_argument("--connect", required=True)
    p.add_argument("--vehicle", required=True, help="the boat's vehicle file (actuator layout)")
    p.add_argument("--gains", default="0.1641,0.3320,0.5", help="input gains (seed 002: 42, 85, 128 / 256)")
    p.add_argument("--surge-s", type=float, default=60.0)
    p.add_argument("--yaw-s", type=float, default=15.0)
    p.add_argument("--log", required=True)
    p.add_argument("--rate", type=float, default=None,
                   help="Hz (default 50, slower if the autopilot serves attitude slower)")
    p.add_argument("--sysid", type=int, default=255)
    p.add_argument("--clock", choices=("wall", "vehicle"), default="wall")
    p.add_argument("--speedup", type=float, default=1.0)
    p.add_argument("--arm", action="store_true")
    p.add_argument("--overrun-periods", type=_overrun_periods, default=None)
    p.add_argument("--log-level", default="warning")
    p.set_defaults(func=_cmd_steptest)
    p = sub.add_parser("identify", help="fit seed 002 eqs. (7)-(8) to a step-test log, write a vehicle file")
    p.add_argument("log", help="the step test's companion.csv (or its directory)")
    p.add_argument("--vehicle", required=True, help="the boat's vehicle file (actuator names)")
    p.add_argument("--out", help="where to write the identified first-order vehicle file")
    p.set_defaults(func=_cmd_identify)
    p = sub.add_parser("demo", help="the main job: bundled SITL + companion + mission + report")
    p.add_argument("--vehicle", default="mu_asv")
    p.add_argument("--out", default="out/demo", help="where the log, report and PNG go")
    p.add_argument("--speedup", type=float, default=10.0)
    p.set_defaults(func=_cmd_demo)
    p = sub.add_parser("plot", help="response and track PNGs from a companion.csv")
    p.add_argument("log")
    p.add_argument("--out")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("bench", help="tick cost and period jitter over the real MAVLink path")
    p.add_argument("--json", action="store_true")
    p.add_argument("--seconds", type=float, default=10.0)
    p.set_defaults(func=_cmd_bench)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
