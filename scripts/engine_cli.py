"""The command line shared by the peer-engine drivers (`libcosim_run.py`, `ecos_run.py`).

`engine_main` parses `uris | ssp PATH --steps --step --seed --out`, runs the URIS system or an SSP
system with the driver's `run` / `run_ssp`, writes the CSV and reports one line (errors too).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

import systems
from fmpy_master import REPO, write_csv


def engine_main(
    argv: Sequence[str] | None,
    *,
    description: str,
    engine: str,
    run: Callable,
    run_ssp: Callable,
    ssp_help: str,
    ssp_ok: Callable[[Path], bool],
    ssp_error: str,
) -> int:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("system", choices=["uris", "ssp"], help="the URIS system or an SSP system")
    p.add_argument("ssp", nargs="?", type=Path, help=ssp_help)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--step", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=Path, default=REPO / "results" / engine / "uris.csv")
    a = p.parse_args(argv)
    t = time.perf_counter()
    try:
        if a.system == "uris":
            system = systems.uris(a.seed)
            for c in system.components.values():
                if not c.fmu.is_file():
                    raise FileNotFoundError(f"{c.fmu} not found; run `cargo run --release -- pack` first")
            header, rows = run(system, a.step, a.steps)
        else:
            if a.ssp is None or not ssp_ok(a.ssp):
                p.error(ssp_error)
            system = systems.read_ssd(a.ssp)
            header, rows = run_ssp(a.ssp, a.step, a.steps, system.outputs(), system.variable_types())
    except Exception as e:  # noqa: BLE001 - one readable line at the CLI
        print(f"error: {e}", file=sys.stderr)
        return 1
    write_csv(a.out, header, rows)
    print(f"{a.steps} steps in {time.perf_counter() - t:.2f} s -> {a.out}")
    return 0
