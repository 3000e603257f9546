"""A co-simulation host on the Open Simulation Platform's libcosim (libcosimpy), run by tests/test_fmu.py in the
clean virtual environment .venv-osp (libcosimpy only: no numpy, no hydro, no PYTHONPATH).

    python osp_host.py CONFIG.json   -> one JSON object on stdout

CONFIG: {"mode": "slave", "fmu": path, "step": s, "steps": n, "reals": {vr: value}, "integers": {vr: value},
         "outputs": [vr, ...]}                  one instance added with add_local_slave, stepped n times; returns
                                                the outputs after every step ("rows") and whether each step succeeded
        {"mode": "osp", "config": OspSystemStructure.xml, "steps": n, "outputs": {"name": [vr, ...]}}
                                                an execution from an OSP system structure; returns the outputs of
                                                every named simulator after the run
The host checks what libcosimpy does not: a NULL local slave (add_local_slave would dereference it)."""

import json
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy._internal import get_last_error_message


def run_slave(cfg):
    ex = CosimExecution.from_step_size(int(round(cfg["step"] * 1e9)))
    slave = CosimLocalSlave(fmu_path=cfg["fmu"], instance_name="ship")
    if not slave.ptr():
        return {"instantiated": False, "error": get_last_error_message()}
    idx = ex.add_local_slave(slave)
    for vr, value in cfg.get("reals", {}).items():
        assert ex.real_initial_value(idx, int(vr), float(value))
    for vr, value in cfg.get("integers", {}).items():
        assert ex.integer_initial_value(idx, int(vr), int(value))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    rows, ok = [], []
    for _ in range(cfg["steps"]):
        ok.append(bool(ex.step(1)))
        if not ok[-1]:
            break
        rows.append(list(obs.last_real_values(idx, cfg["outputs"])))
    return {"instantiated": True, "ok": ok, "rows": rows, "time_ns": ex.status().current_time,
            "error": "" if all(ok) else get_last_error_message()}


def run_osp(cfg):
    try:
        ex = CosimExecution.from_osp_config_file(cfg["config"])
    except AssertionError as exc:
        return {"created": False, "error": str(exc)}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    ok = bool(ex.step(cfg["steps"]))
    out = {name: list(obs.last_real_values(ex.slave_index_from_instance_name(name), vrs))
           for name, vrs in cfg["outputs"].items()}
    return {"created": True, "ok": ok, "outputs": out, "error": "" if ok else get_last_error_message()}


if __name__ == "__main__":
    log_output_level(CosimLogLevel.WARNING)   # libcosim writes the FMU's error messages to stderr
    with open(sys.argv[1], encoding="utf-8") as fh:
        config = json.load(fh)
    result = run_slave(config) if config["mode"] == "slave" else run_osp(config)
    print(json.dumps(result))
