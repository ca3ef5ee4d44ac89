"""The Ray driver of `uris sweep --backend ray`: one Ray task per episode.

`uris sweep FILE --backend ray` expands the sweep file, leaves out the episodes whose rows are
already in the output directory, writes the others as JSON (what `uris sweep --list-episodes`
prints) and runs this script (compiled into the binary) with a Python that has `ray`:

    python ray_sweep.py --uris BIN --fmu-dir DIR --episodes FILE --output OUT
                        [--address ADDR] [--num-cpus N] [--retries R] [--verbose]

The `uris` binary and the two .fmu archives go into Ray's object store once; a task fetches them
only when its node does not have them yet (a directory named by their digest in the node's
temporary space), runs `uris sweep-episode --fmu-dir THERE` with the episode on its standard
input and returns the row it prints. Nothing is assumed to be on a shared disk. A task that fails
(the episode's error, a worker that died) is retried R times by Ray, then recorded as a failed
row; the other episodes go on. Rows are written to OUT/episodes/<id>.json as they come back,
byte for byte as `uris sweep-episode` printed them, so they are the local backend's rows.
Timings go to OUT/ray_timing.json.
"""

import argparse
import hashlib
import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time

NAMES = ("uris", "uris_vehicle.fmu", "uris_controller.fmu")


def _node_dir(digest, refs):
    """The directory holding the binary and the FMUs on this node, written on first use."""
    import ray

    final = os.path.join(tempfile.gettempdir(), f"uris-sweep-{digest[:16]}")
    if os.path.isfile(os.path.join(final, "complete")):
        return final
    blobs = ray.get(list(refs))
    tmp = tempfile.mkdtemp(prefix="uris-sweep-part-")
    for name, blob in zip(NAMES, blobs):
        with open(os.path.join(tmp, name), "wb") as f:
            f.write(blob)
    os.chmod(os.path.join(tmp, "uris"), 0o755)
    open(os.path.join(tmp, "complete"), "w").close()
    try:
        os.rename(tmp, final)  # atomic: another worker of the node may have won the race
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def run_episode(digest, refs, episode_json):
    """A Ray task: one episode through `uris sweep-episode`; returns its row (one JSON line)."""
    d = _node_dir(digest, refs)
    p = subprocess.run(
        [os.path.join(d, "uris"), "sweep-episode", "--fmu-dir", d],
        input=episode_json,
        capture_output=True,
        text=True,
    )
    if p.returncode != 0:
        lines = [l for l in p.stderr.strip().splitlines() if l.strip()]
        last = lines[-1] if lines else f"uris sweep-episode exited with {p.returncode}"
        raise RuntimeError(last.removeprefix("uris: error: "))
    return p.stdout


def _error_text(e):
    cause = getattr(e, "cause", None)
    if isinstance(cause, BaseException):
        return str(cause)
    lines = [l for l in str(e).strip().splitlines() if l.strip()]
    return f"{type(e).__name__}: {lines[-1] if lines else ''}"


def _write(out_dir, row_id, text):
    path = os.path.join(out_dir, "episodes", f"{row_id}.json")
    part = path + ".part"
    with open(part, "w") as f:
        f.write(text if text.endswith("\n") else text + "\n")
    os.replace(part, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--uris", required=True, help="the uris binary to ship")
    ap.add_argument("--fmu-dir", required=True, help="holds uris_vehicle.fmu, uris_controller.fmu")
    ap.add_argument("--episodes", required=True, help="JSON list of the episodes to run")
    ap.add_argument("--output", required=True, help="the sweep's output directory")
    ap.add_argument("--address", help="a running Ray cluster (default: start a local instance)")
    ap.add_argument("--num-cpus", type=int, help="CPUs of the local instance (default: all)")
    ap.add_argument("--retries", type=int, default=2, help="retries of a failed task")
    ap.add_argument("--verbose", action="store_true", help="one line per finished episode")
    a = ap.parse_args(argv)
    try:
        import ray
    except ImportError as e:
        sys.exit(f"uris sweep --backend ray: cannot import ray ({e}): pip install ray (the version pinned in the repository's requirements.txt)")

    with open(a.episodes) as f:
        episodes = json.load(f)
    blobs = []
    for name, path in zip(NAMES, [a.uris] + [os.path.join(a.fmu_dir, n) for n in NAMES[1:]]):
        with open(path, "rb") as f:
            blobs.append(f.read())
    digest = hashlib.sha256(b"".join(hashlib.sha256(b).digest() for b in blobs)).hexdigest()

    t0 = time.perf_counter()
    if a.address:
        ray.init(address=a.address, log_to_driver=False, logging_level=logging.WARNING)
    else:
        ray.init(
            num_cpus=a.num_cpus or os.cpu_count(),
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
            object_store_memory=256 * 1024 * 1024,
        )
    t_init = time.perf_counter()
    try:
        refs = [ray.put(b) for b in blobs]
        t_ship = time.perf_counter()
        task = ray.remote(num_cpus=1, max_retries=a.retries, retry_exceptions=True)(run_episode)
        # the references travel inside a list, so a task fetches the files only when its node
        # does not have them yet
        futures = {task.remote(digest, refs, json.dumps(ep)): ep for ep in episodes}
        waiting = list(futures)
        done = failed = 0
        tty = sys.stderr.isatty()
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=min(len(waiting), 16), timeout=1.0)
            for r in ready:
                ep = futures.pop(r)
                try:
                    text = ray.get(r)
                    row = json.loads(text)
                    if row.get("id") != ep["id"] or row.get("status") != "ok":
                        raise RuntimeError(f"unexpected row for episode {ep['index']}: {text[:200]}")
                    _write(a.output, ep["id"], text)
                    what = "done"
                except Exception as e:  # the task's error after its retries, or a bad row
                    n = a.retries + 1
                    error = f"failed after {n} attempt{'' if n == 1 else 's'}: {_error_text(e)}"
                    row = {"id": ep["id"], "key": ep["key"], "status": "failed", "values": {},
                           "wall_time_s": "", "error": error.replace("\n", " ")}
                    _write(a.output, ep["id"], json.dumps(row))
                    failed += 1
                    what = row["error"]
                done += 1
                if tty:
                    print(f"\rsweep on Ray: {done}/{len(episodes)} episodes, {failed} failed ",
                          end="", file=sys.stderr, flush=True)
                elif a.verbose:
                    print(f"  sweep {done}/{len(episodes)}: episode {ep['index']} (seed {ep['seed']}) {what}",
                          file=sys.stderr, flush=True)
        if tty:
            print(file=sys.stderr)
        t_end = time.perf_counter()
        timing = {
            "episodes": len(episodes),
            "failed": failed,
            "init_s": t_init - t0,
            "ship_s": t_ship - t_init,
            "run_s": t_end - t_ship,
            "cluster_cpus": ray.cluster_resources().get("CPU"),
        }
    finally:
        t_shut = time.perf_counter()
        ray.shutdown()
    timing["shutdown_s"] = time.perf_counter() - t_shut
    with open(os.path.join(a.output, "ray_timing.json"), "w") as f:
        json.dump(timing, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
