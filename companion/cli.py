"""The ``companion`` command."""
from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from companion import usage
from companion.config import ConfigError
from companion.config.loading import load_vehicle_any  # noqa: F401 (the commands and tests use it from here)
from companion.runlog import RunDirError
from companion.usage import EXIT_ABORTED, EXIT_REFUSED, EXIT_USAGE, UsageError


_overrun_periods = usage.overrun_periods


def _tools(name: str):
    """``companion demo`` and ``companion bench`` start the simulator: they live in ``smc_tools``,
    which imports both sides; the companion itself never imports the simulator."""
    import importlib
    try:
        return importlib.import_module(f"smc_tools.{name}")
    except ModuleNotFoundError as exc:
        if exc.name not in ("smc_tools", f"smc_tools.{name}", "sitl"):
            raise
        raise UsageError(f"companion {name} needs the simulator (the smc_tools and sitl packages), which this "
                         f"install does not have: install the repository (pip install -e .) on a development "
                         f"computer") from None


def scaled_overrun_periods(given: float | None, base: float, clock: str, speedup: float) -> float:
    """The overrun watchdog guards a stalled loop.  Against a SITL at N x (``--clock vehicle``)
    a period is 1/N of the wall time, so unless given, keep the boat's wall-clock budget, as the
    demo does (3 periods = 60 ms at 50 Hz)."""
    if given is not None:
        return given
    return min(100.0, base * max(1.0, speedup)) if clock == "vehicle" else base


def _check_clock(args) -> None:
    if args.clock != "vehicle" and args.speedup != 1.0:
        raise UsageError(f"--speedup {args.speedup:g} needs --clock vehicle (the wall clock runs at 1x)")


def _discard(run) -> None:
    if run is not None:
        from companion.runlog import discard_run_dir
        discard_run_dir(run)


def _run_info(run, args, **what) -> None:
    from companion.runlog import write_run_info
    write_run_info(run, {**what, "sea": getattr(args, "sea", None), "connect": args.connect, "clock": args.clock,
                         "speedup": args.speedup, "started_utc": run.name, "argv": sys.argv[1:]})


def _new_run_dir(base: str):
    from companion.runlog import new_run_dir
    return new_run_dir(base)


def _cmd_run(args) -> int:
    from companion.config.controller import load_controller
    from companion.config.mission import MISSION_DIR, load_mission
    from companion.runtime.app import Companion, StartupError, install_signal_handlers
    from companion.safety import SafetyParams
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s")
    _check_clock(args)
    # every file and every pair of files first: nothing is opened or created before they fit
    vehicle = load_vehicle_any(args.vehicle)
    controller = load_controller(args.controller)
    from companion.pipeline import check_files
    check_files(vehicle, controller, None)
    if not args.mission and not (MISSION_DIR / f"default_{controller.profile}.yaml").exists():
        raise UsageError(f"controller {controller.name} ({controller.profile}) has no default mission: "
                         f"give --mission FILE")
    from companion import mission_plan
    mission_source = "autopilot" if args.mission == mission_plan.AUTOPILOT else "yaml"
    if mission_source == "autopilot":
        if controller.profile not in mission_plan.AUTOPILOT_PROFILES:
            raise UsageError(f"--mission autopilot: controller {controller.name} is {controller.profile}; the "
                             f"autopilot's missions hold station at loiter points and at the end, so they need a "
                             f"station-keeping controller (e.g. mu_asv_station)")
        mission = mission_plan.waiting_mission()
    else:
        mission = load_mission(args.mission) if args.mission else load_mission(f"default_{controller.profile}")
    check_files(vehicle, controller, mission)
    joystick = None
    if args.joystick:
        from companion.config.joystick import load_joystick
        joystick = load_joystick(args.joystick)
        if joystick.source == "pygame":
            import importlib.util
            if importlib.util.find_spec("pygame") is None:
                raise UsageError(f"--joystick {args.joystick}: its source is pygame, which is not installed: "
                                 f".venv/bin/pip install pygame, or use a joystick file with source: linux")
        if joystick.source == "mavlink" and not args.gcs:
            raise UsageError(f"--joystick {args.joystick}: its sticks come as MAVLink MANUAL_CONTROL from the ground "
                             f"station: add --gcs URL (e.g. --gcs udpin:0.0.0.0:14550)")
    from companion.config.signing import signing_key_from_file
    key = signing_key_from_file(args.signing_key) if args.signing_key else None
    clock = args.opener.clock(args.clock, args.speedup)
    gcs = None
    if args.gcs:
        from companion.runtime.link import GcsLink
        try:
            gcs = GcsLink(args.gcs)
        except OSError as exc:
            raise UsageError(f"--gcs {args.gcs}: cannot open ({exc.strerror or exc}); choose a free port") from None
    log_dir = _new_run_dir(args.log) if args.log else None
    if log_dir:
        _run_info(log_dir, args, vehicle=vehicle.name, controller=controller.name, mission=mission.name)
    link = args.opener.link(args.connect, clock, sysid=args.sysid, compid=args.compid,
                            tlog=log_dir / "companion.tlog" if log_dir else None, signing_key=key)
    sp = SafetyParams.from_limits(controller.safety, resume=args.resume)
    try:
        app = Companion(link, clock, vehicle, controller, mission, output=args.output, rate_hz=args.rate,
                        log_dir=log_dir, arm=args.arm, safety_params=sp, status_line=sys.stderr.isatty(),
                        joystick=joystick, gcs=gcs, pilot_channel=args.pilot_channel,
                        overrun_periods=scaled_overrun_periods(args.overrun_periods, controller.safety.overrun_periods,
                                                               args.clock, args.speedup),
                        set_override_timeout=args.set_override_timeout, mission_source=mission_source)
        install_signal_handlers(app)
        if log_dir:   # the live parameters, when the ground station asks to store them
            app.operator.params_out = log_dir / "controller_live.yaml"
        app.connect()
    except StartupError as exc:
        print(f"companion: refusing to start: {exc}", file=sys.stderr)
        link.close()
        _discard(log_dir)
        return EXIT_REFUSED
    if log_dir:
        print(f"companion: logging to {log_dir}", file=sys.stderr)
    stats = app.run(args.duration)
    if args.disarm_at_end:
        app.disarm()
    link.close()
    print(json.dumps({"stop": app.stop_reason, **stats}))
    if app.runaway:
        print(f"companion: aborted: {app.runaway}", file=sys.stderr)
        return EXIT_ABORTED
    return 0


def _physical_vehicle(name: str, who: str):
    """steptest and identify need the boat's physical vehicle file (its actuator layout)."""
    from companion.config.vehicle import load_vehicle
    vehicle = load_vehicle_any(name)
    if getattr(vehicle, "model", None) == "first_order":
        raise UsageError(f"--vehicle {name} is an identified first-order file; {who} needs the boat's physical "
                         f"vehicle file (its actuator layout), e.g. --vehicle mu_asv")
    return load_vehicle(name)


def _layout_file(name: str):
    """An init skeleton or an identified file (its layout), or None for a physical file."""
    from companion.config.identified import parse_layout
    from companion.config.schema import load_yaml_file
    from companion.config.vehicle import vehicle_path
    p = vehicle_path(name)
    data = load_yaml_file(p)
    return parse_layout(data, p) if data.get("model") == "first_order" else None


def _cmd_steptest(args) -> int:
    from companion.config.controller import Controller
    from companion.config.mission import parse_mission
    from companion.config.schema import parse_section
    from companion.runtime.app import Companion, StartupError, install_signal_handlers
    from companion.safety import SafetyParams
    from companion.steptest import StepTestPipeline, schedule, total_duration_s
    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(message)s")
    _check_clock(args)
    from companion.steptest import (BOAT_CRUISE_M_S, BOAT_SPEEDS_M_S, SUB_CRUISE_M_S, SUB_SPEEDS_M_S, LayoutPlan,
                                    LayoutStepTest)
    layout = _layout_file(args.vehicle)
    if layout is not None:   # from the init file alone: sweep first, then the gains it chose
        vehicle = layout
        sub = layout.frame == "sub"
        speeds = args.speeds or (SUB_SPEEDS_M_S if sub else BOAT_SPEEDS_M_S)
        cruise = args.cruise_m_s or (SUB_CRUISE_M_S if sub else BOAT_CRUISE_M_S)
        plan = LayoutPlan(speeds_m_s=speeds, cruise_m_s=cruise, max_gain=args.max_gain,
                          surge_s=args.surge_s or LayoutPlan.surge_s, yaw_s=args.yaw_s or LayoutPlan.yaw_s,
                          roll_gains=args.roll_gains or LayoutPlan.roll_gains, roll_s=args.roll_s or LayoutPlan.roll_s)
        pipe = LayoutStepTest(layout, plan)
        yaw_tests = {"lateral": 1, "rudder": 1, "differential": 2}.get(layout.yaw.by if layout.yaw else "", 0)
        longest_s = plan.longest_s(len(pipe.sweep), yaw_tests, 2 if layout.roll is not None else 0)
        steps = None
    else:
        vehicle = _physical_vehicle(args.vehicle, "steptest")
        steps = schedule(vehicle, args.gains, surge_s=args.surge_s or 60.0, yaw_s=args.yaw_s or 15.0)
        longest_s = total_duration_s(steps)
    # station-keeping: the tests need fresh position as well as attitude; any fault aborts (no resume)
    controller = parse_section(Controller, {"name": "steptest", "profile": "station-keeping"}, "<steptest>")
    mission = parse_mission({"name": "steptest", "steps": [{"duration_s": longest_s + 1, "neutral": "yes"}]},
                            "<steptest>")
    clock = args.opener.clock(args.clock, args.speedup)
    log_dir = _new_run_dir(args.log)
    _run_info(log_dir, args, vehicle=vehicle.name, controller="steptest", mission=f"step tests {args.gains}")
    link = args.opener.link(args.connect, clock, sysid=args.sysid, tlog=log_dir / "companion.tlog")
    from companion.thruster_data import PWM_NEUTRAL_US
    if steps is not None:
        pipe = StepTestPipeline(steps, tuple([PWM_NEUTRAL_US] * len(vehicle.actuators)))
    app = Companion(link, clock, vehicle, controller, mission, rate_hz=args.rate, log_dir=log_dir, arm=args.arm,
                    safety_params=SafetyParams.from_limits(controller.safety, resume="hold"), pipeline=pipe,
                    overrun_periods=scaled_overrun_periods(args.overrun_periods, controller.safety.overrun_periods,
                                                           args.clock, args.speedup),
                    abort_on_fault=True, set_override_timeout=args.set_override_timeout)
    install_signal_handlers(app)
    try:
        app.connect()
    except StartupError as exc:
        print(f"companion: refusing to start: {exc}", file=sys.stderr)
        link.close()
        _discard(log_dir)
        return EXIT_REFUSED
    print(f"companion steptest: logging to {log_dir}", file=sys.stderr)
    print(f"companion steptest: {len(steps) if steps else 'sweep, then chosen'} steps, at most {longest_s:.0f} s",
          file=sys.stderr)
    app.run()
    link.close()
    if not pipe.progress.done:
        print(f"companion steptest: aborted ({app.stop_reason}; {'; '.join(app.safety_state.reasons)})",
              file=sys.stderr)
        return EXIT_ABORTED
    done = {"stop": "step tests complete", "log": str(log_dir / "companion.csv")}
    if steps is None:
        done.update(sweep=[[g, round(v, 3)] for g, v in pipe.sweep_points], surge_gains=list(pipe.surge_gains),
                    cruise_gain=pipe.cruise_gain)
    print(json.dumps(done))
    return 0


def _cmd_identify(args) -> int:
    from companion.identify import identified_vehicle, identify_log, table
    from companion.steptest import main_and_bow_thrusters
    from companion.runlog import resolve_csv
    layout = _layout_file(args.vehicle)
    vehicle = layout if layout is not None else _physical_vehicle(args.vehicle, "identify")
    csv_path = resolve_csv(args.log)
    _check_log_csv(csv_path)
    with open(csv_path, newline="") as f:
        logged = [c[4:] for c in f.readline().strip().split(",") if c.startswith("pwm_")]
    mine = [a.name for a in vehicle.actuators]
    if logged and logged != mine:
        raise UsageError(f"{csv_path} was logged for actuators {', '.join(logged)} but --vehicle {args.vehicle} has "
                         f"{', '.join(mine)}: give the vehicle file the step tests ran with")
    results = identify_log(csv_path)
    if not results:
        print(f"companion identify: no step tests found in {args.log}", file=sys.stderr)
        return 2
    print(table(results))
    if layout is not None:
        from companion.identify import identified_from_layout
        try:
            doc = identified_from_layout(layout, results)
        except ValueError as exc:   # the log is not a whole step test: nothing written
            print(f"companion identify: {exc}", file=sys.stderr)
            return EXIT_USAGE
        return _write_doc(args, doc)
    acts = [{"name": a.name, "servo_function": a.servo_function} for a in vehicle.actuators]
    mains, bows = main_and_bow_thrusters(vehicle)
    names = [a.name for a in vehicle.actuators]
    doc = identified_vehicle(f"{vehicle.name}_identified", vehicle.frame, acts, [names[i] for i in mains],
                             names[bows[0]] if bows else None, results)
    return _write_doc(args, doc)


def _write_doc(args, doc) -> int:
    from companion.identify import write_identified
    if args.out:
        try:
            write_identified(Path(args.out), doc)
        except OSError as exc:
            raise UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc}): choose a writable path") \
                from None
        print(f"wrote {args.out}")
    return 0


def _cmd_init(args) -> int:
    from companion.initfile import InitRefused, LayoutError, run_init
    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"--out {args.out} exists: give another path, or --force to overwrite it")
    if not out.parent.is_dir():
        raise UsageError(f"--out {args.out}: no folder {out.parent}: create it first")
    try:
        text = run_init(args.connect, out, args.name, args.sysid, args.opener)
    except (InitRefused, LayoutError) as exc:
        print(f"companion init: refused: {exc}", file=sys.stderr)
        return EXIT_REFUSED
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc}): choose a writable path") from None
    layout = next(line.split(": ", 1)[1] for line in text.splitlines() if line.startswith("layout: "))
    checks = sum(1 for line in text.splitlines() if line.startswith("  - \""))
    print(f"wrote {out}: {layout} layout, {checks} field(s) to check (see its check: list)")
    return 0


def _cmd_demo(args) -> int:
    try:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot create the folder ({exc.strerror or exc}): choose a folder "
                         f"you can write to") from None
    run_demo = _tools("demo").run_demo
    return run_demo(args)


def _cmd_compare(args) -> int:
    try:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot create the folder ({exc.strerror or exc}): choose a folder "
                         f"you can write to") from None
    if not 0 <= args.instance <= 99:
        raise UsageError(f"--instance {args.instance}: allowed 0 .. 99 (the firmware's -I)")
    return _tools("compare").run_compare(args)


def _cmd_plot(args) -> int:
    from companion.runlog import resolve_csv
    csv_path = resolve_csv(args.log)
    _check_log_csv(csv_path)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError("plotting needs matplotlib: .venv/bin/pip install -e '.[plot]' "
                         "(or copy the log to a computer that has it)") from None
    from companion.plot import EmptyLogError, plot_log
    try:
        pngs = plot_log(csv_path, Path(args.out) if args.out else None)
    except EmptyLogError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot write the PNGs ({exc.strerror or exc}): choose a writable --out") \
            from None
    for p in pngs:
        print(p)
    return 0


def _check_log_csv(path: Path) -> None:
    """A companion.csv, not a report.json or a PNG: its header names t_s."""
    try:
        with open(path, "rb") as f:
            head = f.readline(65536)
    except OSError as exc:
        raise UsageError(f"{path}: cannot be read ({exc.strerror})") from None
    if b"t_s" not in head.split(b","):
        raise UsageError(f"{path} is not a companion log (no t_s column): give a run folder (--log) "
                         f"or its companion.csv")


def _cmd_bench(args) -> int:
    tools = _tools("bench")
    if args.pipeline:
        record = tools.pipeline_bench(seconds=args.seconds if args.seconds is not None else 60.0)
        print(json.dumps(record, indent=1) if args.json else str(record))
        return 0
    records = tools.bench(seconds=args.seconds if args.seconds is not None else 10.0)
    print(json.dumps(records, indent=1) if args.json else "\n".join(str(r) for r in records))
    return 0


def add_run_arguments(p) -> None:
    p.add_argument("--connect", required=True, type=usage.connect_url,
                   help="/dev/ttyACM0,115200 | serial:/dev/ttyAMA0:921600 | udpin:0.0.0.0:14550 | udpout:HOST:PORT | "
                        "tcp:HOST:PORT")
    p.add_argument("--vehicle", required=True, help="vehicle file (physical, or identified first-order)")
    p.add_argument("--controller", required=True, help="controller file or name in params/controllers")
    p.add_argument("--mission", help="mission file or name in params/missions, or 'autopilot': fly the mission "
                                     "uploaded to the autopilot (QGroundControl, MAVProxy 'wp load')")
    p.add_argument("--rate", type=usage.rate_hz, help="control rate, 10-200 Hz (default: the controller file's)")
    p.add_argument("--output", default="rc-override", choices=("rc-override", "rc-passthrough", "servo", "manual-control"))
    p.add_argument("--log", help="folder for the logs: each run writes DIR/<UTC time>/companion.csv and "
                                 "companion.tlog, and DIR/latest points at the newest")
    p.add_argument("--sysid", type=usage.sysid, default=255,
                   help="source system id (ArduPilot accepts overrides from MAV_GCS_SYSID / SYSID_MYGCS)")
    p.add_argument("--compid", type=usage.compid, default=191)
    p.add_argument("--clock", choices=("wall", "vehicle"), default="wall",
                   help="vehicle: run on the autopilot's time (a SITL at --speedup N)")
    p.add_argument("--speedup", type=usage.speedup, default=1.0,
                   help="with --clock vehicle: how much faster the SITL runs")
    p.add_argument("--arm", action="store_true", help="set MANUAL and arm before starting")
    p.add_argument("--disarm-at-end", action="store_true")
    p.add_argument("--duration", type=usage.positive_seconds, help="stop after this many (clock) seconds")
    p.add_argument("--resume", choices=("auto", "hold"), default="auto", help="after a fault clears")
    p.add_argument("--signing-key", type=usage.signing_key_file,
                   help="file holding the MAVLink 2 signing passphrase (key = its SHA-256)")
    p.add_argument("--joystick", help="manual-override file or name in params/joystick")
    p.add_argument("--gcs", type=usage.connect_url,
                   help="ground-station endpoint the companion serves and routes, e.g. udpin:0.0.0.0:14550")
    p.add_argument("--overrun-periods", type=_overrun_periods,
                   help="a tick later than this many periods releases and resumes (default: the controller "
                        "file's, times --speedup with --clock vehicle)")
    p.add_argument("--pilot-channel", type=usage.rc_channel,
                   help="RC channel whose switch (> 1700 us) means the pilot took over")
    add_override_argument(p)
    p.add_argument("--sea", help="a note on the conditions, e.g. '10 m/s wind from N, 0.3 m waves': kept in the "
                                 "run's run.json and the plots' titles")
    p.add_argument("--log-level", default="warning", choices=("debug", "info", "warning", "error"))


def add_override_argument(p) -> None:
    p.add_argument("--set-override-timeout", action="store_true",
                   help="if the autopilot's RC_OVERRIDE_TIME is longer than 1 s (ArduPilot ships 3 s), set it to "
                        "1 s (PARAM_SET, checked against the PARAM_VALUE echo; ArduPilot keeps it) instead of "
                        "refusing to start")


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the Python traceback of an error")
    parser = usage.OneLineParser(prog="companion", description="Sliding-mode companion autopilot for small boats",
                                 parents=[common])
    sub = parser.add_subparsers(dest="command", required=True, metavar="{init,run,steptest,identify,demo,compare,plot,bench}")
    p = sub.add_parser("init", help="read the autopilot's outputs and write a vehicle file skeleton", parents=[common])
    p.add_argument("--connect", required=True, type=usage.connect_url)
    p.add_argument("--out", required=True, help="the vehicle file to write (an identified-vehicle skeleton)")
    p.add_argument("--name", help="the vehicle's name (default: the file's stem)")
    p.add_argument("--sysid", type=usage.sysid, default=255)
    p.add_argument("--force", action="store_true", help="overwrite --out")
    p.set_defaults(func=_cmd_init)
    p = sub.add_parser("run", help="drive the vehicle", parents=[common])
    add_run_arguments(p)
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("steptest", help="bounded step tests for identification (seed 002)", parents=[common])
    p.add_argument("--connect", required=True, type=usage.connect_url)
    p.add_argument("--vehicle", required=True, help="the boat's vehicle file (actuator layout)")
    p.add_argument("--gains", default=usage.gains("0.1641,0.3320,0.5"), type=usage.gains,
                   help="physical vehicle files: input gains (seed 002: 42, 85, 128 / 256); init files sweep instead")
    p.add_argument("--surge-s", type=usage.positive_seconds, default=None,
                   help="each surge step (default 60 s; from an init file at least 20 s, then until steady, at most 90 s)")
    p.add_argument("--yaw-s", type=usage.positive_seconds, default=None,
                   help="each yaw step (default 15 s; 8 s from an init file)")
    p.add_argument("--speeds", type=usage.speeds, default=None,
                   help="init files: the speeds of interest, m/s (the sweep picks the gains that give them; "
                        "default 1,2,3 for a boat, 0.25,0.5,0.75 for a sub)")
    p.add_argument("--cruise-m-s", type=usage.positive_speed, default=None,
                   help="init files: the speed yaw (rudder or thrust difference) and a sub's roll are tested at "
                        "(default 2 for a boat, 0.5 for a sub)")
    p.add_argument("--max-gain", type=usage.gain, default=0.5, help="init files: the sweep's top input gain")
    p.add_argument("--roll-gains", type=usage.gains, default=None,
                   help="init files with a roll axis (a sub): the roll steps' input gains, each both ways at rest "
                        "and at cruise, large enough to roll past the righting moment (default 0.7,1.0)")
    p.add_argument("--roll-s", type=usage.positive_seconds, default=None, help="each roll step (default 6 s)")
    p.add_argument("--log", required=True, help="folder: each run writes DIR/<UTC time>/, DIR/latest the newest")
    p.add_argument("--rate", type=usage.rate_hz, default=None,
                   help="10-200 Hz (default 50, slower if the autopilot serves attitude slower)")
    p.add_argument("--sysid", type=usage.sysid, default=255)
    p.add_argument("--clock", choices=("wall", "vehicle"), default="wall")
    p.add_argument("--speedup", type=usage.speedup, default=1.0)
    p.add_argument("--arm", action="store_true")
    p.add_argument("--overrun-periods", type=_overrun_periods, default=None,
                   help="default: the controller's 3, times --speedup with --clock vehicle")
    add_override_argument(p)
    p.add_argument("--log-level", default="warning", choices=("debug", "info", "warning", "error"))
    p.set_defaults(func=_cmd_steptest)
    p = sub.add_parser("identify", help="fit seed 002 eqs. (7)-(8) to a step-test log, write a vehicle file",
                       parents=[common])
    p.add_argument("log", help="the step test's --log folder (its latest run), a run folder, or its companion.csv")
    p.add_argument("--vehicle", required=True, help="the boat's vehicle file (actuator names)")
    p.add_argument("--out", help="where to write the identified first-order vehicle file")
    p.set_defaults(func=_cmd_identify)
    p = sub.add_parser("demo", help="bundled SITL + companion + mission + report (what scripts/demo runs)",
                       parents=[common])
    p.add_argument("--vehicle", default="mu_asv")
    p.add_argument("--out", default="out/demo", help="where the log, report and PNG go")
    p.add_argument("--speedup", type=usage.speedup, default=10.0, help="times real time, 0.1 .. 100")
    p.set_defaults(func=_cmd_demo)
    p = sub.add_parser("compare", help="ArduPilot's own control vs the companion on the real firmware flying our "
                                       "hull (sitl bridge)", parents=[common])
    p.add_argument("--vehicle", default="mu_asv")
    p.add_argument("--sea", default="calm", help="calm or demo (5 m/s wind, 0.2 m waves)")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    p.add_argument("--out", default="out/compare", help="where the logs and compare.json go")
    p.add_argument("--speedup", type=usage.speedup, default=5.0, help="times real time, 0.1 .. 100")
    p.add_argument("--instance", type=int, default=0, help="the firmware's -I (TCP 5760 + 10 N, JSON UDP 9002 + 10 N)")
    p.add_argument("--ardupilot-gains", default="default", help="default, tuned (params/firmware/<vehicle>_tuned.parm "
                   "on top) or both; checked by smc_tools.compare")
    p.add_argument("--seeds", default="1", help="run seeds 0 .. N-1 (the bridge's --seed); the table shows medians")
    p.set_defaults(func=_cmd_compare)
    p = sub.add_parser("plot", help="response and track PNGs from a companion.csv", parents=[common])
    p.add_argument("log", help="a --log folder (its latest run), a run folder, or a companion.csv")
    p.add_argument("--out")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("bench", help="tick cost and period jitter over the real MAVLink path", parents=[common])
    p.add_argument("--json", action="store_true")
    p.add_argument("--seconds", type=usage.positive_seconds,
                   help="seconds at each rate (default 10); with --pipeline, of the recorded closed loop (default 60)")
    p.add_argument("--pipeline", action="store_true",
                   help="the pure pipeline alone, in one process: Pipeline.tick on a lockstep run's estimates, hot")
    p.set_defaults(func=_cmd_bench)
    return parser


def main(argv: list[str] | None = None, opener=None) -> int:
    """``opener``: what the commands open (``companion.runtime.opener``); the real clock and
    devices unless an in-process world passes its own."""
    args = build_parser().parse_args(argv)
    if opener is None:
        from companion.runtime.opener import REAL as opener
    args.opener = opener
    debug = getattr(args, "debug", False)
    hint = "" if debug else " (--debug shows the traceback)"
    try:
        return args.func(args)
    except (UsageError, ConfigError, RunDirError) as exc:
        if debug:
            raise
        print(f"companion {args.command}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("companion: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug or a failure we did not foresee: still one line, unless --debug
        if debug:
            raise
        print(f"companion {args.command}: aborted: {type(exc).__name__}: {exc}{hint}", file=sys.stderr)
        return EXIT_ABORTED


if __name__ == "__main__":
    sys.exit(main())
