"""Benchmark of the offline commands: ``tactile fit`` (decode vs compute) and ``tactile report``.

``python -m benchmarks.offline [RECORDING] [--repeat N] [--short] [--save FILE]`` prints Markdown tables:

* fit of one recording (default ``recordings/ellipse.mcap``): decoding the MCAP
  (:func:`read_recording`) against computing (:func:`analysis.fit_recording`), the per-method
  comparison against truth, and the whole ``fit_file`` + JSON; totals and per iteration,
  median of ``--repeat`` runs (default 5). Target: the whole recording fitted in < 0.5 s.
* the baseline a user would otherwise write: the raw ``mcap`` library with ``mcap_ros2``'s
  decoder (a fresh decoder factory per file, as a script's one call) iterating every decoded
  message of the file, and only the joint states and tactile frames;
* report over the sample recordings: time, and the tracemalloc peak over the 4 files
  against the same 4 files listed 5 times (streaming: the peak must not grow).
* long recordings (:mod:`benchmarks.long`, skipped with ``--short``): ``tactile fit``
  of a one-hour driver recording (ROS 1 bag and rosbag2 + MCAP; joint states at 5 Hz,
  108,000 tactile frames at 30 frames/s; target < 30 s) against ten minutes of it (peak
  memory must not grow with the length), and ``replay --save`` / ``fit --rerun`` of a
  15,000-iteration run (target < 60 s and 1 GB): wall time and peak RSS of a fresh
  ``tactile`` process each.
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import time
import tracemalloc

TARGET_FIT_S = 0.5
SAMPLES = ("circle", "ellipse", "rounded-rectangle", "egg")


def _recordings_dir() -> pathlib.Path:
    for p in (pathlib.Path("recordings"), pathlib.Path(__file__).resolve().parents[2] / "recordings"):
        if p.is_dir():
            return p
    raise SystemExit("no recordings/ folder found (run from the repository root or pass a recording)")


def _median_time(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def peak_bytes(fn) -> int:
    """The tracemalloc peak (bytes) of ``fn()``."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def raw_mcap_decode(path, topics=None) -> int:
    """Every decoded message of ``path`` through the ``mcap`` library and ``mcap_ros2``'s decoder
    (the messages of ``topics`` only, when given): what a user's own script would do. Returns
    the message count."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return sum(1 for _ in reader.iter_decoded_messages(topics=topics))


def main(argv=None) -> int:
    from tactile_cli.offline import fit as analysis
    from tactile_cli.offline.fit import fit_file, refit
    from tactile_cli.estimation.fits import FIT_METHODS
    from tactile_cli.recording import decode, read_recording
    from tactile_cli.views.fit import FitOutput
    from tactile_cli.views.table1 import table_rows

    ap = argparse.ArgumentParser(prog="tactile-bench offline", description=__doc__.splitlines()[0])
    ap.add_argument("recording", nargs="?", default=None, help="recording to fit (default recordings/ellipse.mcap)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per measurement; the median is reported")
    ap.add_argument("--short", action="store_true", help="leave out the long recordings")
    ap.add_argument("--seconds", type=float, default=3600.0, help="length of the long driver recording (s)")
    ap.add_argument("--save", default=None, help="also write every figure as a JSON document to this file")
    args = ap.parse_args(argv)
    doc: dict = {"repeat": max(1, args.repeat)}
    folder = _recordings_dir() if args.recording is None else None
    path = pathlib.Path(args.recording) if args.recording else folder / "ellipse.mcap"
    r = max(1, args.repeat)

    rec = read_recording(path)
    meta = rec.metadata
    info = decode(meta, path)
    params, hand, layout = info.controller, info.hand, info.layout
    n = len(rec.measurements)

    t_all, _ = _median_time(lambda: read_recording(path, topics="all"), r)
    t_meas, _ = _median_time(lambda: read_recording(path, topics="measurements"), r)
    t_fit, result = _median_time(lambda: analysis.fit_recording(rec.measurements, params, hand, layout), r)
    others = [m for m in FIT_METHODS if m != result.method]
    t_cmp, _ = _median_time(lambda: [analysis.evaluate(refit(result, m), rec.truth) for m in others]
                            if rec.truth else None, r)
    def whole_json():
        parts: list[str] = []
        out = FitOutput("json", parts.append)
        out.finish(fit_file(path, on_iteration=out.iteration))
        return parts

    t_whole, _ = _median_time(lambda: fit_file(path), r)
    t_json, _ = _median_time(whole_json, r)
    t_raw_all, n_raw = _median_time(lambda: raw_mcap_decode(path), r)
    t_raw_meas, _ = _median_time(lambda: raw_mcap_decode(path, ["/joint_states", "/tactile_data"]), r)

    rows = [
        ("decode MCAP, all topics (read_recording)", t_all),
        ("decode MCAP, joints + texels only", t_meas),
        (f"compute: fit_recording ({result.method})", t_fit),
        (f"compute: {len(others)} other methods + evaluate (refit)", t_cmp),
        ("whole fit_file (decode + fit + truth + online check)", t_whole),
        ("the same, streamed as JSON", t_json),
        (f"baseline: raw mcap + mcap_ros2, every decoded message ({n_raw})", t_raw_all),
        ("baseline: raw mcap + mcap_ros2, joint states + tactile frames", t_raw_meas),
    ]
    doc["fit"] = {"recording": path.name, "iterations": n, "method": result.method,
                  "decode_all_s": t_all, "decode_measurements_s": t_meas, "fit_recording_s": t_fit,
                  "other_methods_s": t_cmp, "others": others, "fit_file_s": t_whole, "fit_json_s": t_json,
                  "raw_mcap_all_s": t_raw_all, "raw_mcap_messages": n_raw, "raw_mcap_measurements_s": t_raw_meas}
    print(f"## tactile fit {path} ({n} iterations, median of {r})\n")
    print("| step | total [ms] | per iteration [ms] |\n|---|---:|---:|")
    for label, t in rows:
        print(f"| {label} | {t * 1e3:.1f} | {t * 1e3 / max(n, 1):.3f} |")
    whole = t_json
    verdict = "ok" if whole < TARGET_FIT_S else "TOO SLOW"
    print(f"\nwhole recording fitted and formatted in {whole:.3f} s (target < {TARGET_FIT_S} s): {verdict}")

    folder = folder or _recordings_dir()
    files = [folder / f"{name}.mcap" for name in SAMPLES if (folder / f"{name}.mcap").is_file()]
    if files:
        quiet = lambda text: None  # noqa: E731
        t_rep, _ = _median_time(lambda: table_rows(files, quiet), max(1, r // 2))
        table_rows(files * 2, quiet)  # warm up: the first CI imports scipy.stats (~25 MiB, once)
        peak1 = peak_bytes(lambda: table_rows(files, quiet))
        peak5 = peak_bytes(lambda: table_rows(files * 5, quiet))
        print(f"\n## tactile report ({len(files)} recordings)\n")
        print("| measure | value |\n|---|---:|")
        print(f"| time, {len(files)} files | {t_rep * 1e3:.0f} ms ({t_rep * 1e3 / len(files):.0f} ms per file) |")
        print(f"| tracemalloc peak, {len(files)} files | {peak1 / 2**20:.2f} MiB |")
        print(f"| tracemalloc peak, same files x 5 ({5 * len(files)}) | {peak5 / 2**20:.2f} MiB |")
        grows = peak5 > 1.5 * peak1  # a few hundred KiB of cyclic garbage (decoder classes) wait for the GC
        t_raw, _ = _median_time(lambda: [raw_mcap_decode(p) for p in files], max(1, r // 2))
        print(f"| baseline: raw mcap + mcap_ros2, every message of the {len(files)} files | {t_raw * 1e3:.0f} ms |")
        print(f"\nstreaming: peak x5 / peak x1 = {peak5 / peak1:.2f} ({'GROWS' if grows else 'ok, does not grow'})")
        doc["report"] = {"files": [p.name for p in files], "report_s": t_rep, "peak_mib": peak1 / 2**20,
                         "peak_x5_mib": peak5 / 2**20, "raw_mcap_all_s": t_raw}
    if not args.short:
        from benchmarks.long import long_recordings

        doc["long"] = long_recordings(folder / "ellipse.mcap", args.seconds)
    if args.save:
        import json

        with open(args.save, "w", encoding="utf-8") as f:
            f.write(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
